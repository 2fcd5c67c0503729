# One robustness sweep per algorithm x environment x seed x scenario (all levels, selections and
# evaluation episodes of a job batched into one vector environment).


def sweep_parameters(wildcards):
    job = hc.sweep_job(CFG, wildcards.env, wildcards.algo, int(wildcards.seed), wildcards.scenario)
    return parameters(job=job, model=result("train", "pt", **wildcards), output=result("sweep", **wildcards))


rule sweep:
    input:
        notebook=ancient("notebooks/sweep.ipynb"),
        model=result("train", "pt"),
    output:
        result("sweep"),
    log:
        notebook=job_log("sweep", "notebook"),
        text=job_log("sweep", "text"),
    benchmark:
        job_benchmark("sweep")
    params:
        papermill=sweep_parameters,
        code=code_hash("notebooks/sweep.ipynb"),
    threads: 1
    shell:
        PAPERMILL


def reference_sweep_parameters(wildcards):
    job = hc.sweep_job(CFG, wildcards.env, wildcards.ref, SEEDS, wildcards.scenario)
    return parameters(job=job, model=None, output=result("sweep_reference", **wildcards))


rule sweep_reference:
    # a reference controller: no model; one evaluation stands for every training seed
    input:
        notebook=ancient("notebooks/sweep.ipynb"),
    output:
        result("sweep_reference"),
    log:
        notebook=job_log("sweep_reference", "notebook"),
        text=job_log("sweep_reference", "text"),
    benchmark:
        job_benchmark("sweep_reference")
    params:
        papermill=reference_sweep_parameters,
        code=code_hash("notebooks/sweep.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule merge_robustness:
    input:
        expand(result("sweep"), env=ENVS, algo=ALGOS, seed=SEEDS, scenario=SCENARIOS),
        expand(result("sweep_reference"), env=ENVS, ref=REFS, scenario=SCENARIOS),
    output:
        CUBES["robustness"],
    run:
        from hypember import cube

        cube.write(cube.merge(input), output[0], config=CFG, title="hypember robustness sweeps")
