# One training run per algorithm x environment x seed.


def train_parameters(wildcards):
    # a function of the wildcards only: Snakemake records such params and reruns when they change
    job = hc.train_job(CFG, wildcards.env, wildcards.algo, int(wildcards.seed))
    resume_from = CHECKPOINT.format(**wildcards, digest=hc.digest(job))
    files = {"curve": result("train", **wildcards), "model": result("train", "pt", **wildcards)}
    return parameters(job=job, **files, checkpoint=resume_from)  # (a line may not start "checkpoint")


rule train:
    input:
        notebook=ancient("notebooks/train.ipynb"),
    output:
        curve=result("train"),
        model=result("train", "pt"),
    log:
        notebook=job_log("train", "notebook"),
        text=job_log("train", "text"),
    benchmark:
        job_benchmark("train")
    params:
        papermill=train_parameters,
        code=code_hash("notebooks/train.ipynb"),
    threads: 1
    shell:
        PAPERMILL


rule eval_reference:
    # a reference controller on the training evaluation episodes: the training figure's lines
    output:
        result("eval_reference"),
    params:
        # as sorted YAML, like the notebooks' parameters: a dict's key order is no change
        job=lambda w: parameters(job=hc.reference_eval_job(CFG, w.env, w.ref)),
    threads: 1
    run:
        from hypember import jobs

        jobs.reference_eval(yaml.safe_load(params.job)["job"], output[0])


rule merge_training:
    input:
        expand(result("train"), env=ENVS, algo=ALGOS, seed=SEEDS),
        expand(result("eval_reference"), env=ENVS, ref=REFS),
    output:
        CUBES["training"],
    run:
        from hypember import cube

        ds = cube.merge(input)
        ds = ds.set_coords([c for c in ("eval_episode", "eval_updates") if c in ds])
        cube.write(ds, output[0], config=CFG, title="hypember training curves")
