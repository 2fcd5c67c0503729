"""The smoke pipeline through a real Slurm: the project's Slurm profile, every job an sbatch.

The cluster is the private single-node one of tests/slurm_cluster.py (munged, slurmctld and
slurmd started for this session from a generated slurm.conf, stopped by PID at the end). The
profile under test is workflow/profiles/slurm itself, with only its resource sizes scaled down to
fit a 2-CPU node (no GPU request, 1 CPU and a share of the memory per job) and the settings a
cluster without accounting needs (--slurm-no-account, --slurm-status-command squeue). It runs one
job of each job rule, whose outputs must match the local smoke run's in schema (dims, coordinates,
variables, attributes) and, the runs being seeded and single-threaded, in the training returns.

Skips where Slurm is not installed (a laptop); under CI (CI=true) it must run.
"""
from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from conftest import ROOT, TIMINGS, copy_project, cube_schema, run_snakemake, steps_done

pytestmark = pytest.mark.slow

PROFILE = ROOT / "workflow" / "profiles" / "slurm" / "config.yaml"
SIZED = ("mem_mb", "mem_mb_per_cpu", "cpus_per_task", "cpus_per_gpu", "gpu", "gpu_model", "gres")


def smoke_profile(cluster, folder: Path) -> Path:
    """workflow/profiles/slurm, its resources scaled to the test node; returns the profile folder."""
    profile = yaml.safe_load(PROFILE.read_text())
    mem = max(256, cluster.memory_mb // cluster.cpus)

    def fit(resources: dict) -> dict:
        return {**{k: v for k, v in resources.items() if k not in SIZED}, "mem_mb": mem, "cpus_per_task": 1}

    profile["default-resources"] = fit(profile.get("default-resources", {}))
    profile["set-resources"] = {rule: fit(res) for rule, res in profile.get("set-resources", {}).items()}
    profile.update({
        "jobs": 4 * cluster.cpus,                     # a queue: the node never waits for a status poll
        "slurm-no-account": True,                     # no accounting on the test cluster
        "slurm-status-command": "squeue",             # no slurmdbd, so no sacct
        "slurm-init-seconds-before-status-checks": 2,  # short jobs: poll soon
        "latency-wait": 5,                            # one local file system
    })
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.yaml").write_text(yaml.safe_dump(profile, sort_keys=False))
    return folder


def slurm_args(cluster, tmp_path: Path) -> list[str]:
    return ["--profile", str(smoke_profile(cluster, tmp_path / "slurm-profile"))]


def failures(log: str) -> list[str]:
    """The lines snakemake prints about each failed job: its rule, message and Slurm log."""
    return re.findall(r"(?m)^(?:Error in rule .*|\s+(?:message|log|external_jobid|jobid): .*)$", log)


def test_profile_asks_for_paper_scale_resources_and_a_gpu_for_training():
    profile = yaml.safe_load(PROFILE.read_text())
    assert profile["executor"] == "slurm"
    defaults, train = profile["default-resources"], profile["set-resources"]["train"]
    assert {"runtime", "mem_mb", "cpus_per_task"} <= set(defaults)
    assert train["gpu"] == 1 and train["runtime"] >= 600 and train["mem_mb"] >= 8000
    assert {"sweep", "cases"} <= set(profile["set-resources"])
    for rules in (ROOT / "workflow" / "rules").glob("*.smk"):  # nothing cluster-specific in the rules
        text = rules.read_text()
        assert not re.search(r"slurm|partition|account|sbatch|gpu", text, re.I), rules.name


def one_job_per_rule(env: str = "gyre", algo: str = "hyperl", ref: str = "zero") -> list[str]:
    """One job of every job rule on one environment at the smoke scale: an agent's training, its
    sweeps and fixed case, and a reference controller's evaluation, sweeps and case (the merges and
    figures run the same papermill command)."""
    from hypember import config as hc

    cfg, r = hc.load(scale="smoke"), "results/smoke"
    seeds, scenarios = cfg["training"]["seeds"], cfg["robustness"]["scenarios"]
    assert algo in cfg["cases"][env]["algos"]
    return ([f"{r}/sweep/{env}/{algo}/seed{s}_{sc}.nc" for s in seeds for sc in scenarios]
            + [f"{r}/sweep/{env}/{ref}/{sc}.nc" for sc in scenarios]
            + [f"{r}/train/{env}/{ref}/eval.nc", f"{r}/cases/{env}/{algo}.nc", f"{r}/cases/{env}/{ref}.nc"])


def test_smoke_pipeline_through_slurm_matches_a_local_run(slurm, request, tmp_path):
    """One job of each job rule (8 jobs) through sbatch, against the local smoke run's files (asked
    for once the Slurm run is done: under pytest-xdist another worker builds it meanwhile)."""
    project = copy_project(tmp_path / "project")
    targets = one_job_per_rule()
    started = time.perf_counter()
    done = run_snakemake(project, *targets, *slurm_args(slurm, tmp_path), "--config", "scale=smoke",
                         env=slurm.env, timeout=1500)
    wall = time.perf_counter() - started
    out = done.stdout + done.stderr
    jobs = steps_done(out)
    TIMINGS["smoke pipeline, local Slurm (1 node, 2 CPUs)"] = f"{wall:.0f} s for {jobs} jobs"
    local_smoke = request.getfixturevalue("local_smoke")

    # every job went through sbatch, and Slurm saw all of them finish
    run_id = re.search(r"SLURM run ID: (\S+)", out)[1]
    submitted = re.findall(r"has been submitted with SLURM jobid (\d+)", out)
    assert len(submitted) == jobs == len(targets) + 1, (
        f"{len(submitted)} sbatch submissions for {jobs} jobs; a resubmission follows a failure:\n"
        + "\n".join(failures(out)))
    states = slurm.run(["squeue", "-h", "--states=all", "--name", run_id, "-o", "%i|%T"]).stdout.split()
    assert sorted(states) == sorted(f"{j}|COMPLETED" for j in submitted), states

    # the local run's files of this environment, every result with the same schema, the same returns
    ours, theirs = project / "results" / "smoke", local_smoke.results
    results = sorted(p.relative_to(ours) for folder in ("train", "sweep", "cases")
                     for p in (ours / folder).rglob("*") if p.is_file())
    assert {str(p) for p in results} >= {t.removeprefix("results/smoke/") for t in targets}
    for path in results:
        assert (theirs / path).exists(), path
        if path.suffix == ".nc":
            assert cube_schema(ours / path) == cube_schema(theirs / path), path
    for curve in (ours / "train").rglob("seed*.nc"):
        slurm_returns = xr.load_dataset(curve, engine="h5netcdf")["return"]
        local_returns = xr.load_dataset(theirs / curve.relative_to(ours), engine="h5netcdf")["return"]
        np.testing.assert_array_equal(slurm_returns.values, local_returns.values)
