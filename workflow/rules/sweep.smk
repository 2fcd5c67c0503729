# One robustness sweep per algorithm x environment x seed x scenario (all levels, selections and
# evaluation episodes of a job batched into one vector environment).


def sweep_parameters(wildcards, input, output):
    job = hc.sweep_job(CFG, wildcards.env, wildcards.algo, int(wildcards.seed), wildcards.scenario)
    return parameters(job=job, model=input.model, output=output[0])


rule sweep:
    input:
        notebook=ancient("notebooks/sweep.ipynb"),
        model=f"{R}/train/{{env}}/{{algo}}/seed{{seed}}.pt",
    output:
        f"{R}/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.nc",
    log:
        notebook=f"{R}/logs/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.ipynb",
        text=f"{R}/logs/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.log",
    benchmark:
        f"{R}/benchmarks/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.tsv"
    params:
        papermill=sweep_parameters,
        code=code_hash("notebooks/sweep.ipynb"),
    threads: 1
    retries: 1
    shell:
        PAPERMILL


rule merge_robustness:
    input:
        expand(f"{R}/sweep/{{env}}/{{algo}}/seed{{seed}}_{{scenario}}.nc",
               env=ENVS, algo=ALGOS, seed=SEEDS, scenario=SCENARIOS),
    output:
        f"{R}/cubes/robustness.nc",
    run:
        from hypember import cube

        cube.write(cube.merge(input), output[0], config=CFG, title="hypember robustness sweeps")
