# The paper's fixed cases: trajectories (Figs. 6-8, 13) and ensemble Q mean / std (Figs. 9, 14).


def case_model(wildcards):
    return f"{R}/train/{wildcards.env}/{wildcards.algo}/seed{SEEDS[0]}.pt"


CASE = f"{R}/cases/{{env}}/{{algo}}.nc"


def case_parameters(wildcards):
    job = hc.case_job(CFG, wildcards.env, wildcards.algo)
    return parameters(job=job, model=case_model(wildcards), output=CASE.format(**wildcards))


rule cases:
    input:
        notebook=ancient("notebooks/cases.ipynb"),
        model=case_model,
    output:
        CASE,
    log:
        notebook=f"{R}/logs/cases/{{env}}/{{algo}}.ipynb",
        text=f"{R}/logs/cases/{{env}}/{{algo}}.log",
    benchmark:
        f"{R}/benchmarks/cases/{{env}}/{{algo}}.tsv"
    params:
        papermill=case_parameters,
        code=code_hash("notebooks/cases.ipynb"),
    threads: 1
    shell:
        PAPERMILL


def reference_case_parameters(wildcards):
    job = hc.case_job(CFG, wildcards.env, wildcards.ref)
    return parameters(job=job, model=None, output=REFERENCE_CASE.format(**wildcards))


REFERENCE_CASE = f"{R}/cases/{{env}}/{{ref}}.nc"


rule case_reference:
    # a reference controller on the fixed case: the reference rows of Tables 2 and 4
    input:
        notebook=ancient("notebooks/cases.ipynb"),
    output:
        REFERENCE_CASE,
    log:
        notebook=f"{R}/logs/cases/{{env}}/{{ref}}.ipynb",
        text=f"{R}/logs/cases/{{env}}/{{ref}}.log",
    params:
        papermill=reference_case_parameters,
        code=code_hash("notebooks/cases.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule merge_cases:
    input:
        lambda w: expand(f"{R}/cases/{w.env}/{{algo}}.nc", algo=CFG["cases"][w.env]["algos"] + REFS),
    output:
        f"{R}/cubes/cases_{{env}}.nc"  # CUBES["cases_<env>"],
    run:
        from hypember import cube

        cube.write(cube.merge(input), output[0], config=CFG, title=f"hypember fixed cases ({wildcards.env})")
