# One robustness sweep per algorithm x environment x seed x scenario (all levels, selections and
# evaluation episodes of a job batched into one vector environment).


def sweep_parameters(wildcards):
    job = hc.sweep_job(CFG, wildcards.env, wildcards.algo, int(wildcards.seed), wildcards.scenario)
    return parameters(job=job, model=TRAIN.format(**wildcards) + ".pt",
                      output=SWEEP.format(**wildcards))


SWEEP = f"{R}/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.nc"


rule sweep:
    input:
        notebook=ancient("notebooks/sweep.ipynb"),
        model=f"{TRAIN}.pt",
    output:
        SWEEP,
    log:
        notebook=f"{R}/logs/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.ipynb",
        text=f"{R}/logs/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.log",
    benchmark:
        f"{R}/benchmarks/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.tsv"
    params:
        papermill=sweep_parameters,
        code=code_hash("notebooks/sweep.ipynb"),
    threads: 1
    shell:
        PAPERMILL


REFERENCE_SWEEP = f"{R}/sweep/{{env}}/{{ref}}/{{scenario}}.nc"


def reference_sweep_parameters(wildcards):
    job = hc.sweep_job(CFG, wildcards.env, wildcards.ref, SEEDS, wildcards.scenario)
    return parameters(job=job, model=None, output=REFERENCE_SWEEP.format(**wildcards))


rule sweep_reference:
    # a reference controller: no model; one evaluation stands for every training seed
    input:
        notebook=ancient("notebooks/sweep.ipynb"),
    output:
        REFERENCE_SWEEP,
    log:
        notebook=f"{R}/logs/sweep/{{env}}/{{ref}}/{{scenario}}.ipynb",
        text=f"{R}/logs/sweep/{{env}}/{{ref}}/{{scenario}}.log",
    benchmark:
        f"{R}/benchmarks/sweep/{{env}}/{{ref}}/{{scenario}}.tsv"
    params:
        papermill=reference_sweep_parameters,
        code=code_hash("notebooks/sweep.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule merge_robustness:
    input:
        expand(f"{R}/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.nc",
               env=ENVS, algo=ALGOS, seed=SEEDS, scenario=SCENARIOS),
        expand(REFERENCE_SWEEP, env=ENVS, ref=REFS, scenario=SCENARIOS),
    output:
        CUBES["robustness"],
    run:
        from hypember import cube

        cube.write(cube.merge(input), output[0], config=CFG, title="hypember robustness sweeps")
