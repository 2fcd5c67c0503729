# Helpers shared by the rules: wildcard constraints, job lists and the papermill call.
import yaml

from hypember import envs as hypember_envs
from hypember import layout
from hypember.envs import vec_class

ENVS = list(CFG["envs"])
CASE_ENVS = [env for env in ENVS if env in CFG["cases"]]  # the environments with a fixed case
for _env in ENVS:  # each environment's class (its spec) by name, as the jobs register it
    hypember_envs.register(_env, CFG["envs"][_env]["class"])
ALGOS = list(CFG["algorithms"])
REFS = hc.references(CFG)  # reference controllers: evaluated like the agents, never trained
SEEDS = CFG["training"]["seeds"]
SCENARIOS = CFG["robustness"]["scenarios"]
# A failed job is retried at least once (parallel kernel start-ups can race), or as often as
# --retries (or a profile) says, so that a training job can chain time-limited allocations: set
# when the run starts, since the command line's value is unknown while the rules are parsed, and
# by the main snakemake only, as the snakemakes a cluster job runs inside (the job step and its
# task) would each retry it again within the same allocation.
onstart:
    if workflow.is_main_process:
        for rule in workflow.rules:
            rule.restart_times = max(1, workflow.execution_settings.retries)


STEMS = layout.STEMS  # every path of a run, once (hypember/layout.py)
# A training job's checkpoint lives outside its declared outputs (Snakemake deletes those on a
# failure) and is named by the job's config hash, so a changed config never resumes a stale run.
CHECKPOINT = R + "/checkpoints/{env}/{algo}/seed{seed}-{digest}.pt"
CUBES = {name: f"{R}/cubes/{name}.nc" for name in ("training", "robustness", *(f"cases_{e}" for e in CASE_ENVS))}
FIG, TAB = f"{R}/figures", f"{R}/tables"


def result(kind, ext="nc", **wildcards):
    """The result of a job of `kind` (a pattern, or with `wildcards` given, one file)."""
    return layout.result(CFG["scale"], kind, ext, **wildcards)


def job_log(kind, what):
    """A job's executed notebook (`what` "notebook") or its text log ("text")."""
    ext = "ipynb" if what == "notebook" else "log"
    return f"{R}/logs/{STEMS[kind]}.{ext}"


def job_benchmark(kind):
    return f"{R}/benchmarks/{STEMS[kind]}.tsv"


def figure_log(name, what):
    """A figure notebook's executed copy (`what` "notebook") or its text log ("text")."""
    if what == "notebook":
        return f"{R}/notebooks/{name}.ipynb"
    return f"{R}/logs/figures/{name}.log"

wildcard_constraints:
    env="|".join(ENVS),
    algo="|".join(ALGOS),
    ref="|".join(REFS) or "no-references",
    seed=r"\d+",
    scenario="|".join(SCENARIOS),


def code_hash(notebook):
    """Hash of a notebook's code cells: with ancient() inputs, re-saving reruns nothing."""
    return hc.notebook_code_hash(Path(workflow.basedir) / notebook)


def parameters(**values):
    """Papermill parameters as one line of YAML, shell-quoted by `:q` in the rule.

    PyYAML writes floats so that it reads them back as floats (JSON's 1e-06 would be a string).
    """
    return yaml.safe_dump(values, default_flow_style=True, width=float("inf")).strip()


# papermill (hypember/run_notebook.py: its command line, with the kernel stopped at once after the
# last cell): the executed notebook is a log (it survives a failure with its traceback), the
# cell output streams to a text log you can `tail -f`, numpy and torch get the job's threads.
PAPERMILL = (
    "export OMP_NUM_THREADS={threads} MKL_NUM_THREADS={threads} OPENBLAS_NUM_THREADS={threads}; "
    "python -m hypember.run_notebook {input.notebook:q} {log.notebook:q} {params.papermill:q} "
    "> {log.text:q} 2>&1"
)
