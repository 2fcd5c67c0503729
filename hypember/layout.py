"""Every path of a run, once: a run of scale S writes only results/S/ (git ignores it), and its
committed evidence in reference/S/ has the same layout. A job's stem gives its result (.nc; a
trained model .pt beside it), its executed notebook and text log under logs/ and its benchmark
under benchmarks/. The workflow's rules, the job notebooks and the evidence all read it here.
"""
RESULTS, EVIDENCE = "results", "reference"  # what a run writes; what is committed of it
STEMS = {
    "train": "train/{env}/{algo}/seed{seed}",
    "eval_reference": "train/{env}/{ref}/eval",
    "sweep": "sweep/{env}/{algo}/seed{seed}_{scenario}",
    "sweep_reference": "sweep/{env}/{ref}/{scenario}",
    "cases": "cases/{env}/{algo}",
    "case_reference": "cases/{env}/{ref}",
}


def run_dir(scale: str) -> str:
    """The folder a run of `scale` writes, relative to the project."""
    return f"{RESULTS}/{scale}"


def evidence_dir(scale: str) -> str:
    """The folder of `scale`'s committed evidence, relative to the project."""
    return f"{EVIDENCE}/{scale}"


def result(scale: str, kind: str, ext: str = "nc", **wildcards) -> str:
    """The result of a job of `kind` in a run of `scale`: a pattern, or with `wildcards` given,
    one file."""
    path = f"{run_dir(scale)}/{STEMS[kind]}.{ext}"
    return path.format(**wildcards) if wildcards else path
