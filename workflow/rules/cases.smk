# The paper's fixed cases: trajectories (Figs. 6-8, 13) and ensemble Q mean / std (Figs. 9, 14).


def case_model(wildcards):
    return result("train", "pt", env=wildcards.env, algo=wildcards.algo, seed=SEEDS[0])


def case_parameters(wildcards):
    job = hc.case_job(CFG, wildcards.env, wildcards.algo)
    return parameters(job=job, model=case_model(wildcards), output=result("cases", **wildcards))


rule cases:
    input:
        notebook=ancient("notebooks/cases.ipynb"),
        model=case_model,
    output:
        result("cases"),
    log:
        notebook=job_log("cases", "notebook"),
        text=job_log("cases", "text"),
    benchmark:
        job_benchmark("cases")
    params:
        papermill=case_parameters,
        code=code_hash("notebooks/cases.ipynb"),
    threads: 1
    shell:
        PAPERMILL


def reference_case_parameters(wildcards):
    job = hc.case_job(CFG, wildcards.env, wildcards.ref)
    return parameters(job=job, model=None, output=result("case_reference", **wildcards))


rule case_reference:
    # a reference controller on the fixed case: the reference rows of Tables 2 and 4
    input:
        notebook=ancient("notebooks/cases.ipynb"),
    output:
        result("case_reference"),
    log:
        notebook=job_log("case_reference", "notebook"),
        text=job_log("case_reference", "text"),
    params:
        papermill=reference_case_parameters,
        code=code_hash("notebooks/cases.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule merge_cases:
    input:
        lambda w: [result("cases", env=w.env, algo=a) for a in CFG["cases"][w.env]["algos"] + REFS],
    output:
        f"{R}/cubes/cases_{{env}}.nc"  # CUBES["cases_<env>"]
    run:
        from hypember import cube

        cube.write(cube.merge(input), output[0], config=CFG, title=f"hypember fixed cases ({wildcards.env})")
