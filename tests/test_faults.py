"""Faults the pipeline must survive, on the smoke scale, each in a throw-away copy of the project
(tests/conftest.py), so results/smoke is never touched:

- a training job killed with SIGKILL mid-run resumes from its checkpoint and ends with the same
  curve as an uninterrupted run;
- a corrupted checkpoint or result file stops with an error naming the file and the rule, and is
  never silently replaced by a fresh run;
- snakemake interrupted (SIGINT, Ctrl-C) during the sweeps leaves no half-written file, and the
  next run finishes the DAG without redoing what was finished;
- a job failing on Slurm is retried once and reported with its log path.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
import torch
import xarray as xr
import yaml
from conftest import copy_project, copy_with_results, job_counts, kill_tree, run_snakemake, snakemake_cmd, wait_for

from hypember import config as hc

SMOKE = ("--config", "scale=smoke")
ENV, ALGO = "gyre", "td3"
RUN = f"{ENV}/{ALGO}/seed0"
CURVE = f"results/smoke/train/{RUN}.nc"
MODEL = f"results/smoke/train/{RUN}.pt"
TRAIN_LOG = f"results/smoke/logs/train/{RUN}.log"
SCENARIOS = hc.load(scale="smoke")["robustness"]["scenarios"]
SWEEPS = [f"results/smoke/sweep/{RUN}_{s}.nc" for s in SCENARIOS]
SWEEP_LOG = f"results/smoke/logs/sweep/{RUN}_{SCENARIOS[0]}.log"
CHECKPOINTS = f"results/smoke/checkpoints/{ENV}/{ALGO}"


def long_training(folder: Path) -> Path:
    """A --configfile making the smoke training of gyre long enough (seconds) to be killed in the
    middle; checkpoints every episode (the smoke default)."""
    path = folder / "long-training.yaml"
    path.write_text(yaml.safe_dump({"scales": {"smoke": {"training": {
        "episodes": {"ks": 3, "gyre": 120}, "updates_per_episode": {"ks": 4, "gyre": 16}}}}}))
    return path


def _default_sigint():
    # a test suite started in the background (`pytest &`, nohup) inherits SIGINT ignored, and so
    # would snakemake and its jobs: Ctrl-C must reach them as from a terminal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(project: Path, *args: str, cores: int = 1) -> subprocess.Popen:
    """snakemake in the background, in a session of its own (as a shell would start it)."""
    return subprocess.Popen(snakemake_cmd(*args, cores=cores), cwd=project, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)


def episodes_logged(project: Path) -> list[int]:
    log = project / TRAIN_LOG
    text = log.read_text(errors="replace") if log.exists() else ""
    return [int(m) for m in re.findall(r"^episode (\d+)/", text, re.M)]


def checkpoint(project: Path) -> Path | None:
    found = sorted((project / CHECKPOINTS).glob("seed0-*.pt"))
    return found[0] if found else None


def kill_mid_training(project: Path, configfile: Path, min_episodes: int = 1) -> Path:
    """Start the gyre/td3 training, SIGKILL snakemake, papermill and the kernel once a checkpoint
    exists and `min_episodes` are logged; return the checkpoint left behind."""
    proc = start(project, CURVE, *SMOKE, "--configfile", str(configfile))
    try:
        wait_for(lambda: checkpoint(project) and len(episodes_logged(project)) >= min_episodes,
                 240, "the first checkpoint", proc)
    finally:
        kill_tree(proc, signal.SIGKILL)
    assert not (project / CURVE).exists(), "the run finished before it could be killed; lengthen it"
    left = checkpoint(project)
    assert left is not None
    return left


def last_error(log: Path) -> str:
    """The exception line that ends a failed job's text log (papermill's traceback)."""
    lines = [ln for ln in log.read_text(errors="replace").splitlines() if re.match(r"^\w*(Error|Exception)\b.*: ", ln)]
    assert lines, f"no error in {log}"
    return lines[-1]


def unlock(project: Path, *args: str) -> None:
    """What a user does after a crashed snakemake: `snakemake --unlock`."""
    run_snakemake(project, "--unlock", *args)


def curve_values(path: Path) -> dict:
    """Every per-episode variable of a training curve except the timings."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    return {k: v.values for k, v in ds.data_vars.items() if "wall_time" not in k}


def tensors(obj, prefix=""):
    """{path: tensor} of every tensor leaf of a (nested) state dict."""
    if isinstance(obj, torch.Tensor):
        return {prefix: obj}
    if isinstance(obj, dict):
        return {k: v for key, val in obj.items() for k, v in tensors(val, f"{prefix}/{key}").items()}
    if isinstance(obj, (list, tuple)):
        return {k: v for i, val in enumerate(obj) for k, v in tensors(val, f"{prefix}/{i}").items()}
    return {}


def corrupt(path: Path, keep_mtime: bool = True) -> bytes:
    """Overwrite the second half of `path` with garbage (a torn write, a bad disk block); keep its
    mtime so Snakemake does not see a change. Returns the corrupted bytes."""
    data = bytearray(path.read_bytes())
    stat = path.stat()
    half = len(data) // 2
    data[half:] = os.urandom(len(data) - half)
    path.write_bytes(bytes(data))
    if keep_mtime:
        os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    return bytes(data)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A project copy in which gyre/td3 (seed 0) is trained, nothing else."""
    project = copy_project(tmp_path_factory.mktemp("trained") / "project")
    run_snakemake(project, CURVE, *SMOKE, cores=1)
    return project


# ------------------------------------------------------------------ SIGKILL mid-training
@pytest.mark.slow
def test_sigkilled_training_resumes_from_checkpoint_and_matches_an_uninterrupted_run(tmp_path):
    configfile = long_training(tmp_path)
    clean = copy_project(tmp_path / "clean")
    killed = copy_project(tmp_path / "killed")
    reference = start(clean, CURVE, *SMOKE, "--configfile", str(configfile))  # meanwhile, on the other core
    try:
        left = kill_mid_training(killed, configfile, min_episodes=10)
        state = torch.load(left, map_location="cpu", weights_only=False)
        done_before = int(state["episode"])
        assert 0 < done_before < 120

        unlock(killed, *SMOKE, "--configfile", str(configfile))
        out = run_snakemake(killed, CURVE, *SMOKE, "--configfile", str(configfile), cores=1)
        assert "train" in job_counts(out.stdout + out.stderr)
        resumed = episodes_logged(killed)
        assert resumed[0] == done_before + 1, f"did not resume after episode {done_before}: {resumed[:3]}"
        assert resumed[-1] == 120
        assert checkpoint(killed) is None, "a finished run must drop its checkpoint"
    finally:
        assert reference.wait(timeout=600) == 0, reference.stdout.read()[-4000:]

    ours, theirs = curve_values(killed / CURVE), curve_values(clean / CURVE)
    assert ours.keys() == theirs.keys() and "return" in ours
    for name in ours:
        np.testing.assert_array_equal(ours[name], theirs[name], err_msg=f"curve variable {name!r}")
    ours = tensors(torch.load(killed / MODEL, map_location="cpu", weights_only=False))
    theirs = tensors(torch.load(clean / MODEL, map_location="cpu", weights_only=False))
    assert ours.keys() == theirs.keys() and ours
    for name in ours:
        assert torch.equal(ours[name], theirs[name]), f"model tensor {name}"


# ------------------------------------------------------------------ corrupted files
@pytest.mark.slow
def test_corrupted_checkpoint_stops_with_the_file_and_rule_never_restarts(tmp_path):
    configfile = long_training(tmp_path)
    project = copy_project(tmp_path / "project")
    left = kill_mid_training(project, configfile)
    unlock(project, *SMOKE, "--configfile", str(configfile))
    bad = corrupt(left)

    done = run_snakemake(project, CURVE, *SMOKE, "--configfile", str(configfile), cores=1, check=False)
    out = done.stdout + done.stderr
    assert done.returncode != 0
    # snakemake names the rule and the job's log; the log ends with the error naming the file
    assert "Error in rule train" in out and TRAIN_LOG in out
    error = last_error(project / TRAIN_LOG)
    assert str(left.relative_to(project)) in error and "checkpoint" in error, error
    # never a silent restart: the checkpoint is left as it was, no curve from a mixed run appears
    assert left.read_bytes() == bad
    assert not (project / CURVE).exists() and not (project / MODEL).exists()


@pytest.mark.slow
def test_corrupted_model_stops_its_sweep_naming_the_file_and_the_train_job(trained, tmp_path):
    project = shutil.copytree(trained, tmp_path / "project", symlinks=True)
    bad = corrupt(project / MODEL)
    curve_before = (project / CURVE).stat().st_mtime_ns
    assert job_counts(run_snakemake(project, "-n", SWEEPS[0], *SMOKE).stdout) == {"sweep": 1}

    done = run_snakemake(project, SWEEPS[0], *SMOKE, cores=1, check=False)
    out = done.stdout + done.stderr
    assert done.returncode != 0
    assert "Error in rule sweep" in out and SWEEP_LOG in out
    error = last_error(project / SWEEP_LOG)
    assert MODEL in error, f"the error must name the corrupted file: {error}"
    assert re.search(r"\btrain\b", error), f"the error must name the rule to rerun: {error}"
    assert (project / MODEL).read_bytes() == bad, "the corrupted model must not be silently retrained"
    assert (project / CURVE).stat().st_mtime_ns == curve_before
    assert not (project / SWEEPS[0]).exists()


@pytest.mark.slow
def test_retries_on_the_command_line_are_not_capped_by_the_rules(trained, tmp_path):
    """--retries N (a training job chaining time-limited cluster allocations) is not capped by
    the rules' own retry (one by default: the Slurm fault test counts its two submissions)."""
    project = shutil.copytree(trained, tmp_path / "project", symlinks=True)
    corrupt(project / MODEL)
    done = run_snakemake(project, SWEEPS[0], *SMOKE, "--retries", "2", cores=1, check=False)
    out = done.stdout + done.stderr
    assert done.returncode != 0 and out.count("Trying to restart job") == 2, out[-3000:]


@pytest.mark.slow
def test_corrupted_result_cube_stops_the_merge_naming_the_file(local_smoke, tmp_path):
    project = copy_with_results(local_smoke.project, tmp_path / "project")
    bad = corrupt(project / CURVE)  # same mtime: to Snakemake the file is up to date
    merge = ("results/smoke/cubes/training.nc", "--forcerun", "merge_training", "--rerun-triggers", "mtime")
    assert job_counts(run_snakemake(project, "-n", *merge, *SMOKE).stdout) == {"merge_training": 1}

    done = run_snakemake(project, *merge, *SMOKE, check=False)
    out = done.stdout + done.stderr
    assert done.returncode != 0
    assert CURVE in out and "corrupt" in out, f"the error must name the corrupted file:\n{out[-3000:]}"
    assert "Error in rule merge_training" in out
    assert (project / CURVE).read_bytes() == bad, "the corrupted curve must not be silently rebuilt"


# ------------------------------------------------------------------ SIGINT during the sweeps
@pytest.mark.slow
def test_sigint_during_sweeps_leaves_no_partial_file_and_the_rerun_only_finishes(trained, tmp_path):
    project = shutil.copytree(trained, tmp_path / "project", symlinks=True)
    train_mtime = (project / CURVE).stat().st_mtime_ns
    sweep_logs = [Path(s.replace("/sweep/", "/logs/sweep/")).with_suffix(".log") for s in SWEEPS]

    def one_done_one_running():
        done = [s for s in SWEEPS if (project / s).exists()]
        running = [s for s, log in zip(SWEEPS, sweep_logs) if (project / log).exists() and not (project / s).exists()]
        return done and running

    proc = start(project, *SWEEPS, *SMOKE)
    try:
        wait_for(one_done_one_running, 300, "one finished and one running sweep", proc)
    except BaseException:
        kill_tree(proc)
        raise
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C in the terminal: the whole foreground group
    try:
        proc.wait(timeout=120)
    except subprocess.TimeoutExpired:
        kill_tree(proc)
        raise AssertionError("snakemake did not stop within 120 s of SIGINT") from None
    finished = {s: (project / s).stat().st_mtime_ns for s in SWEEPS if (project / s).exists()}
    assert finished and len(finished) < len(SWEEPS)

    results = project / "results" / "smoke"
    leftovers = [p for p in results.rglob("*") if p.is_file() and (".tmp" in p.name or p.name.startswith("."))]
    assert not leftovers, f"temporary files left behind: {leftovers}"
    for path in results.rglob("*.nc"):
        xr.load_dataset(path, engine="h5netcdf")  # every .nc there is whole

    plan = job_counts(run_snakemake(project, "-n", *SWEEPS, *SMOKE).stdout)
    assert plan == {"sweep": len(SWEEPS) - len(finished)}, plan
    run_snakemake(project, *SWEEPS, *SMOKE)
    for sweep in SWEEPS:
        xr.load_dataset(project / sweep, engine="h5netcdf")
    assert {s: (project / s).stat().st_mtime_ns for s in finished} == finished, "a finished sweep reran"
    assert (project / CURVE).stat().st_mtime_ns == train_mtime, "the training reran"


# ------------------------------------------------------------------ a failing job on Slurm
@pytest.mark.slow
def test_failing_slurm_job_is_retried_once_and_reported_with_its_log(slurm, trained, tmp_path):
    from test_slurm import slurm_args

    project = shutil.copytree(trained, tmp_path / "project", symlinks=True)
    corrupt(project / MODEL)
    done = run_snakemake(project, *slurm_args(slurm, tmp_path), SWEEPS[0], *SMOKE, check=False,
                         env=slurm.env)
    out = done.stdout + done.stderr
    assert done.returncode != 0
    submitted = re.findall(r"has been submitted with SLURM jobid (\d+) \(log: (\S+?)\)\.?$", out, re.M)
    assert len(submitted) == 2, f"expected the first try and one retry:\n{out[-4000:]}"
    assert "Trying to restart job" in out
    assert "Error in rule sweep" in out
    reported = " ".join(re.findall(r"^\s*log: (.*)$", out, re.M))
    for jobid, log in submitted:
        assert Path(log).is_file(), f"the Slurm log {log} of failed job {jobid} must be kept"
        # one try per Slurm job: the snakemakes nested inside it do not retry on their own
        assert "Trying to restart" not in Path(log).read_text(), log
        assert log in reported, f"the error report must name the Slurm log {log}:\n{out[-4000:]}"
    assert "results/smoke/logs/sweep/" in reported, "and the job's own log"
    states = slurm.run(["squeue", "-h", "--states=all", "-o", "%i|%T"]).stdout
    for jobid, _ in submitted:
        assert f"{jobid}|FAILED" in states, states
    assert MODEL in last_error(project / SWEEP_LOG)
