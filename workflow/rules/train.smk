# One training run per algorithm x environment x seed.


TRAIN = f"{R}/train/{{env}}/{{algo}}/seed{{seed}}"


def train_parameters(wildcards):
    # a function of the wildcards only: Snakemake records such params and reruns when they change
    job = hc.train_job(CFG, wildcards.env, wildcards.algo, int(wildcards.seed))
    run = TRAIN.format(**wildcards)
    # The checkpoint lives outside the declared outputs (Snakemake deletes those on failure) and
    # is named by the job's config hash, so a changed config never resumes a stale run.
    resume_from = f"{R}/checkpoints/{wildcards.env}/{wildcards.algo}/seed{wildcards.seed}-{hc.digest(job)}.pt"
    return parameters(job=job, curve=f"{run}.nc", model=f"{run}.pt", checkpoint=resume_from)


rule train:
    input:
        notebook=ancient("notebooks/train.ipynb"),
    output:
        curve=f"{TRAIN}.nc",
        model=f"{TRAIN}.pt",
    log:
        notebook=f"{R}/logs/train/{{env}}/{{algo}}/seed{{seed}}.ipynb",
        text=f"{R}/logs/train/{{env}}/{{algo}}/seed{{seed}}.log",
    benchmark:
        f"{R}/benchmarks/train/{{env}}/{{algo}}/seed{{seed}}.tsv"
    params:
        papermill=train_parameters,
        code=code_hash("notebooks/train.ipynb"),
    threads: 1
    shell:
        PAPERMILL


REFERENCE_EVAL = f"{R}/train/{{env}}/{{ref}}/eval.nc"


rule eval_reference:
    # a reference controller on the training evaluation episodes: the training figure's lines
    output:
        REFERENCE_EVAL,
    params:
        # as sorted YAML, like the notebooks' parameters: a dict's key order is no change
        job=lambda w: parameters(job=hc.reference_eval_job(CFG, w.env, w.ref)),
    threads: 1
    run:
        from hypember import jobs

        jobs.reference_eval(yaml.safe_load(params.job)["job"], output[0])


rule merge_training:
    input:
        expand(f"{R}/train/{{env}}/{{algo}}/seed{{seed}}.nc", env=ENVS, algo=ALGOS, seed=SEEDS),
        expand(REFERENCE_EVAL, env=ENVS, ref=REFS),
    output:
        CUBES["training"],
    run:
        from hypember import cube

        ds = cube.merge(input)
        ds = ds.set_coords([c for c in ("eval_episode", "eval_updates") if c in ds])
        cube.write(ds, output[0], config=CFG, title="hypember training curves")
