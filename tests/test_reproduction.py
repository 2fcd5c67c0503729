"""REPRODUCTION.md against the committed cubes: every generated block as reproduction.py would write
it now, a changed number caught, the verdict words never stronger than their intervals, and one
table's numbers recomputed here directly from the robustness cube."""
import re
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from hypember import config as hc

ROOT = hc.project_root()
SCRIPT = ROOT / "workflow" / "scripts" / "reproduction.py"
AGENTS = ["td3", "hyperl", "polyl0_td3", "sunrise", "hypember"]


def check(doc) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), "--check", "--doc", str(doc)], cwd=ROOT,
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def reproduction():
    sys.path.insert(0, str(SCRIPT.parent))
    import reproduction

    yield reproduction
    sys.path.remove(str(SCRIPT.parent))


def test_the_committed_document_is_what_the_committed_cubes_give():
    done = check(ROOT / "REPRODUCTION.md")
    assert done.returncode == 0, done.stdout + done.stderr


def test_a_changed_number_in_a_generated_block_fails_the_check(tmp_path):
    text = (ROOT / "REPRODUCTION.md").read_text()
    start = text.index("cog.out(r.verdicts())")
    number = re.compile(r"-?\d+\.\d")
    found = number.search(text, start)
    assert found and found.start() < text.index("[[[end]]]", start)
    changed = text[:found.start()] + "-999.9" + text[found.end():]
    doc = tmp_path / "REPRODUCTION.md"
    doc.write_text(changed)
    done = check(doc)
    assert done.returncode == 1
    assert "-999.9" in done.stdout + done.stderr  # --diff shows the line that differs


def test_one_scales_blocks_print_with_its_competence_per_seed():
    done = subprocess.run([sys.executable, str(SCRIPT), "--scale", "quick"], cwd=ROOT, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    assert "KS, `quick`:" in done.stdout and "gyre, `quick`:" in done.stdout and "per seed" in done.stdout


@pytest.mark.parametrize("values, word", [
    ([[1.0, 2.0], [3.0, 4.0], [2.0, 5.0]], "holds"),
    ([[-1.0, -2.0], [-3.0, -4.0], [-2.0, -5.0]], "against"),
    ([[5.0, 6.0], [-4.0, -5.0], [1.0, 0.5]], "not resolved"),
])
def test_a_comparison_holds_only_where_its_interval_excludes_zero(reproduction, values, word):
    c = reproduction.Comparison.of("a - b", np.array(values), 0.0)
    assert c.word == word
    assert (c.low > 0) == (word == "holds") and (c.high < 0) == (word == "against")


def test_a_claim_holds_only_where_every_comparison_does(reproduction):
    c = lambda lo, hi: reproduction.Comparison("x", (lo + hi) / 2, lo, hi, 3, 3)  # noqa: E731
    assert reproduction.judge([c(1, 2), c(0.5, 3)]) == "holds"
    assert reproduction.judge([c(1, 2), c(-1, 3)]) == "partly"
    assert reproduction.judge([c(1, 2), c(-3, -1)]) == "mixed"
    assert reproduction.judge([c(-1, 2), c(-3, -1)]) == "against"
    assert reproduction.judge([c(-1, 2), c(-3, 1)]) == "not resolved"


def test_the_competence_table_states_the_cubes_return_ratio_and_seeds_beating_zero(reproduction):
    config = hc.load(scale="quick")
    rob = xr.load_dataset(ROOT / "results/quick/cubes/robustness.nc", engine="h5netcdf")
    block = reproduction.competence("quick")
    tables, per_seed = {}, {}  # env -> its table's rows, read after "<ENV>, `quick`:" / ", per seed"
    for part in block.split("\n\n"):
        lines = part.splitlines()
        if lines[0].endswith(", `quick`:") or ", `quick`, per seed" in lines[0]:
            env = {"KS": "ks", "gyre": "gyre"}[lines[0].split(",")[0]]
            into = per_seed if "per seed" in lines[0] else tables
        elif lines[0].startswith("| agent"):
            into[env] = {r[0]: r[1:] for r in ([c.strip() for c in line.strip("|").split("|")]
                                               for line in lines[2:])}
    assert set(tables) == set(per_seed) == {"ks", "gyre"}
    for env, rows in tables.items():
        at0 = rob["return"].sel(env=env, scenario="measurement", level=0.0)
        classical = float(at0.sel(algo="classical", selection="mean", seed=0).mean())
        zero = at0.sel(algo="zero", selection="mean", seed=0).mean("episode")
        for algo in AGENTS:
            x = at0.sel(algo=algo, selection=hc.headline_selection(config, algo))
            name = next(k for k in rows if k.split(" (")[0] == reproduction.label(algo))
            assert rows[name][0].startswith(f"{float(x.mean()):,.1f} [")
            assert rows[name][3] == f"{float(x.mean()) / classical:,.2f}x"
            seeds = x.mean("episode").values
            assert rows[name][-1] == f"{int((seeds > float(zero)).sum())}/{seeds.size}"
            assert [c.split(" (")[0] for c in per_seed[env][name]] == [f"{m:,.1f}" for m in seeds]


def test_paired_differences_count_seeds_and_the_sign_test_reads_them():
    from hypember.stats import paired, sign_test

    a = np.array([[3.0, 5.0], [1.0, 1.0], [-2.0, 0.0]])
    d = paired(a, np.array([[1.0, 1.0]]))  # a reference's one seed, the same episodes
    assert d["mean"] == pytest.approx(np.mean(a - 1.0))
    assert (d["above"], d["seeds"]) == (1, 3)  # seed means 3, 0, -2: one above zero
    assert not d["resolved"]
    assert sign_test(3, 3) == pytest.approx(0.25) and sign_test(5, 5) == pytest.approx(0.0625)
    assert sign_test(2, 3) == 1.0
