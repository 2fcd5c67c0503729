"""The Snakemake pipeline: DAG sizes, the whole smoke pipeline end to end, rerun behaviour.

The smoke run writes results/smoke/ in the project (cases.ipynb's nbval defaults read its models;
the figure notebooks' read the committed reference/quick), so these tests run before the notebooks
are validated (pytest's testpaths order: tests, notebooks).
"""
import copy
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr
import yaml
from conftest import ROOT, copy_project, copy_with_results, job_counts, run_snakemake

from hypember import config as hc
from hypember import evidence


def snakemake(*args, check=True):
    done = run_snakemake(ROOT, *args, check=check)
    return done.stdout + done.stderr


def test_paper_scale_dag_has_the_expected_jobs():
    counts = job_counts(snakemake("-n", "--forceall", "--config", "scale=paper"))
    assert counts["train"] == 5 * 2 * 5        # algorithms x environments x seeds
    assert counts["sweep"] == 5 * 2 * 5 * 3    # ... x scenarios
    assert counts["cases"] == 2 * 3 and counts["merge_cases"] == 2


def test_quick_scale_dry_run_is_clean():
    counts = job_counts(snakemake("-n", "--forceall", "--config", "scale=quick"))
    assert counts["train"] == 5 * 2 * 3


def test_a_fresh_clone_runs_every_job_beside_the_committed_evidence(tmp_path):
    """The committed quick run is evidence in reference/quick, apart from what a run writes:
    `snakemake` on a fresh clone runs the whole experiment into results/quick."""
    project = copy_project(tmp_path / "clone")
    shutil.copytree(ROOT / "reference" / "quick", project / "reference" / "quick")
    counts = job_counts(run_snakemake(project, "-n").stdout)
    assert counts == job_counts(snakemake("-n", "--forceall"))
    assert counts["train"] == 5 * 2 * 3 and counts["sweep"] == 5 * 2 * 3 * 3


def test_the_report_page_is_a_rule_asked_for_by_name_never_by_a_run():
    assert job_counts(snakemake("-n", "reproduction", "--forcerun", "reproduction")) == {"reproduction": 1}
    assert "reproduction" not in job_counts(snakemake("-n", "--forceall", "--config", "scale=smoke"))


def test_bad_config_fails_before_any_job(tmp_path):
    raw = yaml.safe_load((ROOT / "config.yaml").read_text())
    raw["robustness"]["levels"] = [0.0, -0.2]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    out = snakemake("-n", "--configfile", str(bad), check=False)
    assert "robustness.levels.1" in out
    assert "Job stats" not in out


def test_a_broken_scale_this_run_does_not_use_is_a_warning(tmp_path):
    raw = yaml.safe_load((ROOT / "config.yaml").read_text())
    raw["scales"]["paper"]["trainin"] = {}
    other = tmp_path / "other.yaml"
    other.write_text(yaml.safe_dump(raw))
    out = snakemake("-n", "--configfile", str(other), "--config", "scale=smoke")  # succeeds
    assert "WARNING (a scale this run does not use)" in out and "'scales.paper.trainin'" in out


def test_a_job_whose_config_changed_after_the_check_is_checked_again(tmp_path):
    """Jobs skip the checks only for the config the main snakemake checked (its digest in the
    environment): a config.yaml edited between submission and a job's start is validated."""
    raw = yaml.safe_load((ROOT / "config.yaml").read_text())
    checked = {**os.environ, "HYPEMBER_CHECKED_CONFIG": hc.digest(raw)}
    raw["robustness"]["levels"] = [0.0, -0.2]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(raw))
    done = run_snakemake(ROOT, "-n", "--configfile", str(bad), check=False, env=checked)
    assert done.returncode != 0 and "robustness.levels.1" in done.stdout + done.stderr


@pytest.fixture(scope="module")
def smoke(local_smoke):
    """The whole smoke pipeline, run once for the session (conftest.local_smoke) in the project."""
    return local_smoke.results


def test_smoke_pipeline_builds_every_cube_figure_and_table(smoke):
    training = xr.load_dataset(smoke / "cubes" / "training.nc", engine="h5netcdf")
    agents = ["td3", "hyperl", "polyl0_td3", "sunrise", "hypember"]
    assert set(training["algo"].values) == {*agents, "zero", "classical"}
    assert set(training["env"].values) == {"ks", "gyre"}
    assert training["return"].sel(algo=agents).notnull().all()
    # evaluation curves: every trained run at every evaluation point; the references' one line
    assert training["eval_return"].sel(algo=agents, selection="mean").notnull().all()
    assert training["eval_return"].sel(algo=["zero", "classical"], selection="mean", eval_point=0).notnull().all()
    assert training["eval_updates"].sel(algo=agents).notnull().all()
    robustness = xr.load_dataset(smoke / "cubes" / "robustness.nc", engine="h5netcdf")
    for dim in ("env", "algo", "seed", "scenario", "level", "selection", "episode"):
        assert dim in robustness.dims
    for cube in (training, robustness):
        assert cube.attrs["Conventions"].startswith("CF")
        assert json.loads(cube.attrs["config"])["scale"] == "smoke"
        assert "git" in cube.attrs["source"]
    # every deterministic agent has exactly one selection, the ensembles all of them
    td3 = robustness["return"].sel(algo="td3")
    assert td3.sel(selection="mean").notnull().all()
    assert td3.sel(selection="ua_0.25").isnull().all()
    assert robustness["return"].sel(algo="hypember").notnull().all()
    # the reference controllers at every scenario, level and seed, with the mean selection only
    refs = robustness["return"].sel(algo=["zero", "classical"])
    assert refs.sel(selection="mean").notnull().all() and refs.sel(selection="ua_0.25").isnull().all()
    # ... and in every figure's data: the tables the figures are drawn from
    import pandas as pd

    table = pd.read_csv(smoke / "tables" / "robustness.csv")
    assert {"zero action", "classical"} <= set(table["agent"])
    for env in ("ks", "gyre"):
        assert {"zero action", "classical"} <= set(pd.read_csv(smoke / "tables" / f"cases_{env}.csv").columns)
        cases = xr.load_dataset(smoke / "cubes" / f"cases_{env}.nc", engine="h5netcdf")
        assert {"zero", "classical"} <= set(cases["algo"].values)
    for name in ("training_ks.png", "robustness_gyre_combined.png", "ks_case_hypember.png",
                 "gyre_cases.png", "gyre_q.png", "ks_q.png", "lambda_ablation_ks.png"):
        assert (smoke / "figures" / name).stat().st_size > 1000, name
    for name in ("training_ks.md", "training_gyre.md", "cases_ks.md", "cases_gyre.md",
                 "hyperparameters.md", "robustness.csv", "lambda_ablation.csv"):
        assert (smoke / "tables" / name).stat().st_size > 0, name
    assert not list(smoke.rglob("*.tmp*")), "a temporary file was left behind"
    assert not list((smoke / "checkpoints").rglob("*.pt")), "finished runs must drop their checkpoints"


def git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True, text=True).stdout


def commit(repo: Path, message: str) -> None:
    git(repo, "add", "--all")
    git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "--quiet", "-m", message)


def project_repo(path: Path) -> Path:
    """A git repository of the pipeline's sources, with the project's .gitignore."""
    repo = copy_project(path)
    shutil.copy2(ROOT / ".gitignore", repo / ".gitignore")
    git(repo, "init", "--quiet")
    commit(repo, "the sources")
    return repo


def clone(repo: Path, path: Path) -> Path:
    git(path.parent, "clone", "--quiet", str(repo), str(path))
    return path


@pytest.mark.slow
def test_a_run_in_parts_resumes_on_a_fresh_clone_from_the_evidence(smoke, tmp_path):
    """A sitting finished every job but the gyre's TD3 and added them to the evidence
    (`hypember.evidence add`: per-job results with Snakemake's records, not the models). On a fresh
    clone (every mtime new, in no order; no .snakemake) `hypember.evidence resume` and `snakemake`
    run the gyre's TD3 jobs and none of the others, and leave the evidence untouched; a clone of
    the finished evidence has nothing to do, and an edited config reruns only what it touches."""
    origin = project_repo(tmp_path / "origin")
    sitting = copy_with_results(smoke.parents[1], tmp_path / "sitting")
    for folder in ("cubes", "tables", "figures", "logs/figures"):  # the sitting ended before the merges
        shutil.rmtree(sitting / "results" / "smoke" / folder)
    for path in list((sitting / "results" / "smoke").rglob("*")):
        if "/gyre/td3/" in path.as_posix():
            path.unlink()
    counts = evidence.add("smoke", root=sitting, project=origin)
    assert counts["new"] > 30 and not counts["changed"]
    kept = evidence.reference_dir("smoke", origin)
    assert not list(kept.rglob("*.pt")) and not list(kept.rglob("*.ipynb")) and list((kept / "records").iterdir())
    commit(origin, "a sitting")

    fresh = clone(origin, tmp_path / "clone")
    note = run_snakemake(fresh, "-n", "--config", "scale=smoke")
    assert "python -m hypember.evidence resume smoke" in note.stderr  # a clone is told how to go on
    evidence.resume("smoke", fresh)
    counts = job_counts(run_snakemake(fresh, "-n", "--config", "scale=smoke").stdout)
    cfg = hc.load(scale="smoke")
    seeds, scenarios = len(cfg["training"]["seeds"]), len(cfg["robustness"]["scenarios"])
    jobs = {rule: counts.get(rule, 0) for rule in ("train", "sweep", "cases", "eval_reference",
                                                   "sweep_reference", "case_reference")}
    assert jobs == {**dict.fromkeys(jobs, 0), "train": seeds, "sweep": seeds * scenarios}  # TD3's alone

    committed = [p for p in (fresh / "reference").rglob("*") if p.is_file()]

    def snapshot():  # every committed file's and every resumed result's mtime and bytes
        files = committed + [fresh / "results" / "smoke" / p for p in evidence.kept_files(kept)]
        return {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in files}

    before = snapshot()
    run_snakemake(fresh, "--config", "scale=smoke")
    assert snapshot() == before
    assert job_counts(run_snakemake(fresh, "-n", "--config", "scale=smoke").stdout) == {}
    assert not git(fresh, "status", "--porcelain"), "a run writes only what git ignores"

    evidence.add("smoke", project=fresh)  # the finished run, cubes and figures included
    commit(fresh, "the last sitting")
    finished = clone(fresh, tmp_path / "finished")
    evidence.resume("smoke", finished)
    assert job_counts(run_snakemake(finished, "-n", "--config", "scale=smoke").stdout) == {}
    config = finished / "config.yaml"
    edited = config.read_text().replace("training_reward_last: 0.1", "training_reward_last: 0.2")
    assert edited != config.read_text()
    config.write_text(edited)  # the records hold each job's params: only the training figure reruns
    assert job_counts(run_snakemake(finished, "-n", "--config", "scale=smoke").stdout) == {"fig_training": 1, "all": 1}


@pytest.mark.parametrize("scale, finished", [("long", True), ("explore", True), ("wide", False)])
def test_a_committed_run_resumed_on_a_fresh_clone_reruns_none_of_its_jobs(scale, finished, tmp_path):
    """The evidence of a run made in parts holds each finished job's result and Snakemake's record
    of it (its params and code): resumed on a clone, the run plans only the jobs the evidence
    lacks, and a finished run nothing at all. A job's code changed without its records carried
    over (docs/pipeline.md#a-run-in-parts) would rerun here."""
    project = copy_project(tmp_path / "clone")
    shutil.copytree(ROOT / "reference" / scale, project / "reference" / scale)
    evidence.resume(scale, project)
    planned = job_counts(run_snakemake(project, "-n", "--config", f"scale={scale}").stdout)
    every = job_counts(run_snakemake(project, "-n", "--forceall", "--config", f"scale={scale}").stdout)
    for folder, rules in {"train": ("train", "eval_reference"), "sweep": ("sweep", "sweep_reference"),
                          "cases": ("cases", "case_reference")}.items():
        done = len(list((project / "reference" / scale / folder).rglob("*.nc")))
        assert sum(planned.get(r, 0) for r in rules) == sum(every.get(r, 0) for r in rules) - done, folder
    if finished:
        assert planned == {}


def test_git_keeps_the_evidence_and_ignores_what_a_run_writes():
    kept = ["reference/long/train/gyre/td3/seed0.nc", "reference/long/sweep/ks/hypember/seed4_combined.nc",
            "reference/long/cases/gyre/zero.nc", "reference/long/benchmarks/train/ks/td3/seed0.tsv",
            "reference/long/logs/train/ks/td3/seed0.log", "reference/quick/cubes/training.nc",
            "reference/long/records/" + str(evidence.record_name("long", Path("train/gyre/td3/seed0.nc")))]
    ignored = ["results/quick/cubes/training.nc", "results/long/train/gyre/td3/seed0.nc",
               "reference/long/train/gyre/td3/seed0.pt", "reference/long/logs/train/ks/td3/seed0.ipynb",
               ".snakemake/metadata/x", ".snakemake/log/run.log"]
    check = subprocess.run(["git", "check-ignore", "--no-index", *kept, *ignored], cwd=ROOT,
                           capture_output=True, text=True)
    assert check.stdout.split() == ignored


def test_the_smoke_run_writes_only_what_git_ignores_and_the_report_still_checks(smoke):
    """README's two commands never collide: a run leaves the committed evidence and the document
    as they were (in CI, a fresh clone: `git status` is empty after the run)."""
    status = git(ROOT, "status", "--porcelain", "--untracked-files=all")
    run_paths = [line for line in status.splitlines()
                 if line[3:].split(" -> ")[-1].startswith(("results/", ".snakemake/"))]
    assert not run_paths, run_paths
    if os.environ.get("CI"):
        assert not status, status
    done = subprocess.run([sys.executable, "workflow/scripts/reproduction.py", "--check"], cwd=ROOT,
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]


def test_the_report_lists_every_figure_and_table(smoke, tmp_path):
    """`snakemake --report` (README): every figure and table the smoke run wrote is a result of
    the self-contained HTML page, with its caption."""
    report = tmp_path / "report.html"
    snakemake("--report", str(report), "--config", "scale=smoke")
    html = report.read_text()
    files = sorted((smoke / "figures").glob("*.png")) + sorted((smoke / "tables").glob("*"))
    assert len(files) > 20
    missing = [f.name for f in files if not re.search(rf'"filename":\s*"{re.escape(f.name)}"', html)]
    assert not missing, f"not in the report: {missing}"
    assert "stratified bootstrap" in html  # a caption (workflow/report/robustness.rst)
    assert "hypember regenerates every table and figure" in html  # the workflow description


def rerun_counts(tmp_path, change):
    """Jobs a dry run would redo after `change` to the smoke config (nothing is executed)."""
    raw = yaml.safe_load((ROOT / "config.yaml").read_text())
    changed = copy.deepcopy(raw)
    change(changed)
    path = tmp_path / "changed.yaml"
    path.write_text(yaml.safe_dump(changed))
    return job_counts(snakemake("-n", "--configfile", str(path), "--config", "scale=smoke"))


def test_up_to_date_pipeline_reruns_nothing(smoke):
    assert job_counts(snakemake("-n", "--config", "scale=smoke")) == {}


SMOKE_SCENARIOS = len(hc.load(scale="smoke")["robustness"]["scenarios"])


def test_one_learning_rate_reruns_only_that_algorithm(smoke, tmp_path):
    counts = rerun_counts(tmp_path, lambda c: c["algorithms"]["td3"].update(actor_lr=1e-3))
    assert counts.pop("train") == 2                     # td3 x envs
    assert counts.pop("sweep") == 2 * SMOKE_SCENARIOS   # ... x scenarios
    assert "cases" not in counts                                        # td3 has no fixed case
    assert set(counts) <= {"merge_training", "merge_robustness", "fig_training", "fig_robustness",
                           "hyperparameters", "fig_claims", "all"}  # the claims figure reads every cube


def test_a_noise_level_reruns_only_sweeps_and_their_figures(smoke, tmp_path):
    counts = rerun_counts(tmp_path, lambda c: c["scales"]["smoke"]["robustness"].update(levels=[0.0, 0.3]))
    assert counts.pop("sweep") == 5 * 2 * SMOKE_SCENARIOS
    assert counts.pop("sweep_reference") == 2 * 2 * SMOKE_SCENARIOS  # zero, classical x envs
    assert set(counts) <= {"merge_robustness", "fig_robustness", "fig_claims", "all"}


def test_the_training_reward_window_reruns_only_the_training_figure(smoke, tmp_path):
    counts = rerun_counts(tmp_path, lambda c: c["report"].update(training_reward_last=0.2))
    assert counts == {"fig_training": 1, "all": 1}


def test_resaving_a_notebook_reruns_nothing(smoke, tmp_path):
    notebook = ROOT / "notebooks" / "train.ipynb"
    original = notebook.read_text()
    nb = json.loads(original)
    nb["metadata"]["saved_by"] = "JupyterLab"
    try:
        notebook.write_text(json.dumps(nb, indent=1))  # newer mtime, other bytes, same code
        assert job_counts(snakemake("-n", "--config", "scale=smoke")) == {}
    finally:
        notebook.write_text(original)


def test_one_target_builds_only_what_it_needs(smoke):
    figure = "results/smoke/figures/training_gyre.png"
    out = snakemake("-n", figure, "--config", "scale=smoke", "--forcerun", "fig_training")
    assert set(job_counts(out)) == {"fig_training"}


def test_run_notebook_injects_the_parameters_and_stops_the_kernel(tmp_path):
    """The rules' papermill call: YAML parameters injected, outputs kept, no kernel left behind;
    a failing cell exits 1 with its traceback and leaves the executed notebook with the error."""
    import nbformat

    def notebook(name, code):
        nb = nbformat.v4.new_notebook()
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        nb.cells = [nbformat.v4.new_code_cell("x = None", metadata={"tags": ["parameters"]}),
                    nbformat.v4.new_code_cell(code)]
        nbformat.write(nb, tmp_path / name)

    def run(*args):
        return subprocess.run([sys.executable, "-m", "hypember.run_notebook", *args], cwd=tmp_path,
                              capture_output=True, text=True, timeout=120)

    notebook("ok.ipynb", "import os\nprint(os.getpid(), x['level'] * 2)")
    done = run("ok.ipynb", "out.ipynb", "{x: {level: 0.2}}")
    assert done.returncode == 0, done.stderr[-3000:]
    printed = nbformat.read(tmp_path / "out.ipynb", as_version=4).cells[-1].outputs[0]["text"]
    pid, doubled = printed.split()
    assert float(doubled) == 0.4
    assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text().lower()

    notebook("bad.ipynb", "raise OSError(f'results/model.pt: unreadable ({x})')")
    failed = run("bad.ipynb", "bad_out.ipynb", "{x: 3}")
    assert failed.returncode == 1
    assert "OSError: results/model.pt: unreadable (3)" in failed.stderr
    errors = [o for o in nbformat.read(tmp_path / "bad_out.ipynb", as_version=4).cells[-1].outputs
              if o["output_type"] == "error"]
    assert errors and errors[0]["ename"] == "OSError"

    wrong = run("ok.ipynb")
    assert wrong.returncode == 2 and "NOTEBOOK EXECUTED PARAMETERS_YAML" in wrong.stderr
