"""Shared fixtures: a throw-away copy of the project, so pipeline experiments never touch results/.

`hypember.config.project_root()` finds the folder holding config.yaml + Snakefile, so a copy of
Snakefile, config.yaml, workflow/ and notebooks/ is a complete project (the package itself is the
installed one); its results land under <copy>/results/<scale>.
"""
from __future__ import annotations

import os

if "PYTEST_XDIST_WORKER" in os.environ:  # before numpy and torch load: two workers share two cores,
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # and a second BLAS thread each only spins

import fcntl
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
import xarray as xr

from hypember import config as hc

ROOT = hc.project_root(Path(__file__).parent)
PROJECT_FILES = ("Snakefile", "config.yaml")
PROJECT_DIRS = ("workflow", "notebooks")


def copy_project(dest: Path) -> Path:
    """Copy the pipeline's sources (not results/, not .snakemake/) into `dest`; return it."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in PROJECT_FILES:
        shutil.copy2(ROOT / name, dest / name)
    for name in PROJECT_DIRS:
        shutil.copytree(ROOT / name, dest / name, ignore=shutil.ignore_patterns(".ipynb_checkpoints", "__pycache__"))
    return dest


def snakemake_cmd(*args: str, cores: int = 2) -> list[str]:
    return [sys.executable, "-m", "snakemake", "--cores", str(cores), *args]


def run_snakemake(project: Path, *args: str, cores: int = 2, check: bool = True, env=None,
                  timeout: float = 900) -> subprocess.CompletedProcess:
    """Run snakemake in `project`; on failure (check) the assertion shows the tail of its output."""
    done = subprocess.run(snakemake_cmd(*args, cores=cores), cwd=project, capture_output=True, text=True,
                          env=env, timeout=timeout)
    if check and done.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed ({done.returncode}):\n"
                             f"{done.stdout[-4000:]}\n{done.stderr[-6000:]}")
    return done


def run_with_config(dest: Path, config: dict) -> Path:
    """The pipeline, in a copy of the project at `dest` whose config.yaml is `config`, with this
    folder on PYTHONPATH (a test module's environment class or agent plugin is importable by the
    jobs); returns the scale's results folder."""
    import yaml

    project = copy_project(dest)
    (project / "config.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    here = os.path.dirname(__file__)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [here, os.environ.get("PYTHONPATH")]))}
    run_snakemake(project, env=env)
    return project / "results" / config["scale"]


def cube_schema(path: Path) -> dict:
    """What must agree between two runs of the same config: dims, coords (with values), variables
    (with their dims, dtype kind and CF attributes) and the global attribute names."""
    ds = xr.load_dataset(path, engine="h5netcdf")
    return {
        "dims": dict(ds.sizes),
        "coords": {k: (v.dims, [str(x) for x in v.values.ravel()]) for k, v in ds.coords.items()},
        "vars": {k: (v.dims, v.dtype.kind, sorted(set(v.attrs) & {"long_name", "units"}))
                 for k, v in ds.data_vars.items()},
        "attrs": sorted(ds.attrs),
    }


def copy_with_results(source: Path, dest: Path, scale: str = "smoke") -> Path:
    """`copy_project` plus source's results/<scale> and Snakemake metadata (mtimes kept), so the
    copy is exactly as up to date as `source`."""
    copy_project(dest)
    shutil.copytree(source / "results" / scale, dest / "results" / scale, symlinks=True)
    meta = source / ".snakemake" / "metadata"
    if meta.is_dir():
        shutil.copytree(meta, dest / ".snakemake" / "metadata")
    return dest


def job_counts(output: str) -> dict:
    """{rule: count} from Snakemake's 'Job stats' table (empty when nothing is to be done)."""
    table = output.split("Job stats:")[-1] if "Job stats:" in output else ""
    table = table.split("\n\n")[0] if table else ""
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M) if m[1] != "total"}


# ------------------------------------------------------------------ processes
def descendants(pid: int) -> list[int]:
    """All processes below `pid` (children first), read from /proc."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        kids = children.get(todo.pop(), [])
        found += kids
        todo += kids
    return found


def kill_tree(proc: subprocess.Popen, sig=signal.SIGKILL) -> None:
    """Send `sig` to `proc` and every process below it (the papermill kernel runs in a session of
    its own, so a process-group kill would miss it)."""
    for pid in [proc.pid, *descendants(proc.pid)]:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass
    proc.wait(timeout=60)


def wait_for(condition, timeout: float, what: str, proc: subprocess.Popen | None = None, poll: float = 0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            out = proc.stdout.read() if proc.stdout else ""
            raise AssertionError(f"snakemake ended ({proc.returncode}) before {what}:\n{out[-4000:]}")
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")


# ------------------------------------------------------------------ parallel runs (pytest-xdist)
# --dist loadgroup runs a group's tests on one worker, in collection order. "project": the tests
# that run snakemake in the project itself or read its results/smoke (the notebooks' defaults), so
# the notebooks come after the smoke run. "slurm": the tests that share the private Slurm cluster,
# so one cluster starts. Every other test goes to whichever worker is free.
def xdist_group(item) -> str | None:
    fixtures = set(getattr(item, "fixturenames", ()))
    if "slurm" in fixtures:
        return "slurm"
    if item.path.suffix == ".ipynb" or item.path.name == "test_pipeline.py" or "local_smoke" in fixtures:
        return "project"
    return None


# Each test's kind, by its module (pyproject.toml's markers): `pytest -m unit` is the fast loop.
KINDS = {"physics": ("test_ks.py", "test_gyre.py"),
         "learning": ("test_learning.py", "test_ks_learning.py"),
         "pipeline": ("test_pipeline.py", "test_faults.py", "test_slurm.py", "test_new_env.py",
                      "test_new_agent.py")}


def kind(item) -> str:
    if item.path.suffix == ".ipynb":
        return "notebook"
    return next((k for k, files in KINDS.items() if item.path.name in files), "unit")


@pytest.hookimpl(tryfirst=True)  # before the other plugins see the order (xdist reads the groups after)
def pytest_collection_modifyitems(items):
    for item in items:
        item.add_marker(getattr(pytest.mark, kind(item)))
        if group := xdist_group(item):
            item.add_marker(pytest.mark.xdist_group(group))
    # the slow tests (a minute or more each) first, so that no worker is left with one at the end;
    # a stable sort, so the notebooks stay after the tests of their group
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


# ------------------------------------------------------------------ shared fixtures
TIMINGS: dict[str, str] = {}


def pytest_sessionfinish(session):
    if hasattr(session.config, "workeroutput"):  # an xdist worker: hand the timings to the controller
        session.config.workeroutput["hypember_timings"] = TIMINGS


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error):
    TIMINGS.update(getattr(node, "workeroutput", {}).get("hypember_timings", {}))


def pytest_terminal_summary(terminalreporter):
    if TIMINGS:
        terminalreporter.section("hypember pipeline timings")
        for name, value in TIMINGS.items():
            terminalreporter.write_line(f"{name}: {value}")


@pytest.fixture
def project(tmp_path):
    """A fresh copy of the project in tmp_path/project."""
    return copy_project(tmp_path / "project")


def steps_done(output: str) -> int:
    """N of Snakemake's final 'N of N steps (100%) done' line (0 when nothing ran)."""
    found = re.findall(r"(\d+) of (\d+) steps \(100%\) done", output)
    return int(found[-1][1]) if found else 0


@pytest.fixture(scope="session")
def local_smoke(tmp_path_factory):
    """The whole smoke pipeline, run locally in the project itself, exactly as
    tests/test_pipeline.py's fixture runs it (`snakemake --cores 2 --config scale=smoke`), so the
    two share one run: results/smoke is only ever built here, never altered. Built once per pytest
    run: the first worker to need it builds it under a lock, the others wait for it and take it
    as built. Timed when it had work to do (in CI: a run from scratch).
    HYPEMBER_LOCAL_SMOKE=<project folder> reuses a finished run elsewhere instead."""
    reuse = os.environ.get("HYPEMBER_LOCAL_SMOKE")  # a finished local smoke run elsewhere (development)
    project = Path(reuse) if reuse else ROOT
    if not reuse:
        shared = tmp_path_factory.getbasetemp()
        shared = shared.parent if "PYTEST_XDIST_WORKER" in os.environ else shared  # the run's, not the worker's
        built = shared / "local_smoke.built"
        with open(shared / "local_smoke.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            if not built.exists():
                started = time.perf_counter()
                done = run_snakemake(ROOT, "--config", "scale=smoke")
                wall = time.perf_counter() - started
                if jobs := steps_done(done.stdout + done.stderr):
                    TIMINGS["smoke pipeline, local (--cores 2)"] = f"{wall:.0f} s for {jobs} jobs"
                built.touch()
    return SimpleNamespace(project=project, results=project / "results" / "smoke")


@pytest.fixture(scope="session")
def slurm():
    """A private single-node Slurm (tests/slurm_cluster.py), stopped by PID at the end.

    Skips where Slurm is not installed or cannot start (a laptop); under CI (CI=true) it fails
    instead, since there it must run.
    """
    from slurm_cluster import SlurmCluster, SlurmUnavailable, in_ci

    try:
        cluster = SlurmCluster.start()
    except SlurmUnavailable as err:
        if in_ci():
            pytest.fail(f"local Slurm cluster unavailable under CI: {err}")
        pytest.skip(f"no local Slurm cluster: {err}")
    try:
        yield cluster
    finally:
        cluster.stop()


def pytest_report_header(config):
    return f"hypember project root: {ROOT}; CI={os.environ.get('CI', '')}"
