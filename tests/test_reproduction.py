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
from hypember.claims import CLAIMS, Run
from hypember.claims.paper import AGENTS as PAPER_AGENTS
from hypember.claims.paper import CONDITIONS, ENSEMBLES, ENVS, PAPER, SCENARIOS, training_order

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
    rob = xr.load_dataset(ROOT / "reference/quick/cubes/robustness.nc", engine="h5netcdf")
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


# ------------------------------------------------------------------ the width step's rule, on known answers
LEVELS = [0.0, 0.2, 0.3, 0.4]


def synthetic_run(reproduction, mean_return, seed=0):
    """A KS robustness cube whose agent a at level p returns mean_return(a, p) on average (5 seeds
    x 8 episodes of noise, the same draws for every agent: paired), in a Run as the report reads it."""
    rng = np.random.default_rng(seed)
    algos = ["hypember", "sunrise", "hyperl"]
    noise = rng.normal(0, 3.0, (1, 5, 8))
    values = np.array([[mean_return(a, p) for p in LEVELS] for a in algos])[:, :, None, None] + noise[None]
    rob = xr.Dataset({"return": (("env", "scenario", "selection", "algo", "level", "seed", "episode"),
                                 np.broadcast_to(values, (1, 1, 2, *values.shape)).copy())},
                     coords={"env": ["ks"], "scenario": ["measurement"], "selection": ["mean", "ua_0.25"],
                             "algo": algos, "level": LEVELS, "seed": range(5), "episode": range(8)})
    return reproduction.Run.from_cubes("synthetic", rob, config=CONFIG, goal=GOAL)


def long_like(algo, p):  # long's shape: HypEMBER breaks down under noise, SUNRISE does not
    base = {"hypember": -108, "sunrise": -144, "hyperl": -88}[algo]
    growth = {"hypember": 1.4, "sunrise": 0.45, "hyperl": 1.9}[algo]
    return base * (1 + growth * p / 0.2 if p <= 0.2 else 1 + growth + 2 * growth * (p - 0.2) / 0.2)


@pytest.mark.parametrize("wide, outcome", [
    (long_like, "not size"),   # unchanged: the gap stays, HypEMBER still degrades 3x SUNRISE
    (lambda a, p: long_like(a, p) * (0.5 if a == "hypember" and p > 0 else 1.0), "size matters"),
    (lambda a, p: long_like(a, p) * (1.5 if a == "sunrise" else 1.0), "inconclusive"),  # SUNRISE undertrained
    # between the rules: HypEMBER degrades 1.8x SUNRISE, its gap shrinks to a third and stays resolved
    (lambda a, p: long_like(a, p) * (0.75 if a == "hypember" and p > 0 else 1.0), "inconclusive"),
    # HypEMBER improves as in "not size" but HypeRL's degradation moves the other way
    (lambda a, p: long_like(a, p) * (0.95 if a == "hypember" and p > 0 else 1.2 if a == "hyperl" and p > 0
                                     else 1.0), "inconclusive"),
])
def test_the_width_rule_gives_the_answer_a_synthetic_cube_was_built_to_give(reproduction, wide, outcome):
    long = synthetic_run(reproduction, long_like)
    assert reproduction.width_rule(long, synthetic_run(reproduction, wide, seed=1))["outcome"] == outcome


def width_sentence(reproduction, wide):
    long = synthetic_run(reproduction, long_like)
    return reproduction.width_sentence(reproduction.width_rule(long, synthetic_run(reproduction, wide, seed=1)))


def test_the_width_sentence_leads_with_the_outcome_and_names_the_failed_guards(reproduction):
    one = width_sentence(reproduction, lambda a, p: long_like(a, p) * (1.5 if a == "sunrise" else 1.0))
    assert one.startswith("**Inconclusive**, because the guard fails (SUNRISE returns -21")
    assert "HypEMBER" not in one.split(": it may be undertrained")[0]  # only the failing agent is named
    two = width_sentence(reproduction, lambda a, p: long_like(a, p) * (1.5 if a != "hyperl" else 1.0))
    assert "HypEMBER (ua_0.25) returns" in two and "SUNRISE returns" in two and "they may be undertrained" in two


def test_the_width_sentence_words_each_test_as_the_rule_judged_it(reproduction):
    same = width_sentence(reproduction, long_like)
    assert same.startswith("**Not size**. ") and "still resolved against HypEMBER" in same
    assert "2x or more (as not size requires)" in same and "the same way as HypEMBER's" in same
    smaller = width_sentence(reproduction, lambda a, p: long_like(a, p) * (0.5 if a == "hypember" and p > 0 else 1.0))
    assert smaller.startswith("**Size matters**. ") and "within 1.5x (a sign of size)" in smaller
    # SUNRISE no longer degrading: no ratio to print, and the test read as the rule read it (h > 1.5 s)
    flat = width_sentence(reproduction, lambda a, p: long_like(a, 0.0) if a == "sunrise" else long_like(a, p))
    assert "x SUNRISE's" not in flat and "2x or more" in flat


def test_the_width_rules_guard_is_long_less_one_sd_over_seeds(reproduction):
    long = reproduction.run("long")
    rule = reproduction.width_rule(long, long)
    floors = {a: round(floor, 1) for a, (_, floor) in rule["guard"].items()}
    assert floors == {"hypember": -114.3, "sunrise": -169.1, "hyperl": -93.9}  # issue 39's, from long's cubes
    assert rule["gap"]["long"].word == "against" and round(rule["gap"]["long"].mean) == -247


def test_the_width_step_s_claims_pair_wide_s_agents_with_long_s_episodes():
    """The step's words come from long's KS run with wide's three agents in its place: theirs where
    wide has them, long's elsewhere, and a claim turns where only the swapped agents changed."""
    long = synthetic_cubes(ret=gain("hypember", -5, noisy))       # HypEMBER loses to SUNRISE under noise
    wide_all = synthetic_cubes(ret=gain("hypember", 5, noisy))    # the wider HypEMBER wins
    wide = Run.from_cubes("wide", wide_all.rob.sel(env=["ks"], algo=["hypember", "sunrise", "hyperl", "zero"]),
                          wide_all.train.sel(env=["ks"], algo=["hypember", "sunrise", "hyperl", "zero"]),
                          config=CONFIG, goal=GOAL)
    step = long.with_agents_of(wide, ("hypember", "sunrise", "hyperl"), "ks", "wide, KS")
    assert step.envs == ("ks",) and list(step.rob["algo"].values) == ALGOS
    xr.testing.assert_equal(step.rob["return"].sel(algo="hypember"), wide.rob["return"].sel(algo="hypember"))
    xr.testing.assert_equal(step.rob["return"].sel(algo="td3"), long.rob["return"].sel(env=["ks"], algo="td3"))
    assert CLAIMS["hypember_sunrise"](long.only("ks")).word == "against"
    assert CLAIMS["hypember_sunrise"](step).word == "holds"
    with pytest.raises(ValueError, match="no polyl0_td3"):
        long.with_agents_of(wide, ("polyl0_td3",), "ks", "wide, KS")


# ------------------------------------------------------------------ each claim, on synthetic cubes of known answer
SWEEP_LEVELS = [0.0, 0.05, 0.1, 0.2, 0.3, 0.4]
ALGOS = [*PAPER_AGENTS, "classical", "zero"]
SELECTIONS = ["mean", "ua_0.25"]
CONFIG = {"robustness": {"headline_lambda": 0.25}, "report": {"training_reward_last": 0.5}}
GOAL = {"within_classical": 2.0, "min_success": 0.5}
BASE = -100.0


def centred(rng, n):
    x = rng.normal(0, 1, n)
    return x - x.mean()


def synthetic_cubes(ret=None, train=None, wobble=None, case=None, q_grows=True, seeds=5, episodes=6, points=8):
    """Cubes with the real cubes' dims and coords whose answers are known: ret(env, algo, scenario,
    level, selection) the mean evaluation return (default BASE), train(env, algo) the mean training
    return, wobble(env, algo) how far a seed's evaluation curve swings point to point, case(env, algo,
    condition) the fixed case's return, q_grows whether HypEMBER's Q std grows with noise. Every agent
    and seed draws the same centred episode noise (paired: a difference of means is the whole difference)."""
    rng = np.random.default_rng(0)
    ret, train = ret or (lambda *_: BASE), train or (lambda *_: BASE)
    wobble, case = wobble or (lambda *_: 1.0), case or (lambda *_: BASE)
    noise = centred(rng, episodes)
    values = np.array([[[[[[ret(env, a, sc, lv, sel) + noise for sel in SELECTIONS] for lv in SWEEP_LEVELS]
                          for sc in SCENARIOS] for _ in range(seeds)] for a in ALGOS] for env in ENVS])
    rob = xr.Dataset({"return": (("env", "algo", "seed", "scenario", "level", "selection", "episode"), values)},
                     coords={"env": list(ENVS), "algo": ALGOS, "seed": range(seeds), "scenario": list(SCENARIOS),
                             "level": SWEEP_LEVELS, "selection": SELECTIONS, "episode": range(episodes)})
    n_train = 20
    tr = np.array([[[np.full(n_train, train(env, a)) for _ in range(seeds)] for a in ALGOS] for env in ENVS])
    swing = (-1.0) ** np.arange(points)
    ev = np.array([[[[BASE + wobble(env, a) * (1 + 0.1 * s) * swing for _ in SELECTIONS] for s in range(seeds)]
                    for a in ALGOS] for env in ENVS])
    training = xr.Dataset({"return": (("env", "algo", "seed", "episode"), tr + centred(rng, n_train)),
                           "critic_loss": (("env", "algo", "seed", "episode"), np.ones_like(tr)),
                           "eval_return": (("env", "algo", "seed", "selection", "eval_point"), ev)},
                          coords={"env": list(ENVS), "algo": ALGOS, "seed": range(seeds), "episode": range(n_train),
                                  "selection": SELECTIONS, "eval_point": range(points)})
    case_algos = ["classical", "hypember", "hyperl", "sunrise", "zero"]
    returns = {env: (("algo", "condition"), [[case(env, a, c) for c in CONDITIONS] for a in case_algos])
               for env in ENVS}
    grow = 1.0 if q_grows else -1.0
    q_levels = [0.0, 0.2, 0.4]
    cases = {"ks": xr.Dataset({"return": returns["ks"],
                               "q_std": (("algo", "step", "condition"),
                                         np.broadcast_to([[0.5 + grow * 0.1 * (c != "ideal") for c in CONDITIONS]],
                                                         (len(case_algos), 10, len(CONDITIONS))).copy())},
                              coords={"algo": case_algos, "condition": list(CONDITIONS), "step": range(10)}),
             "gyre": xr.Dataset({"return": returns["gyre"],
                                 "map_q_std": (("algo", "q_level", "map_y", "map_x"),
                                               np.broadcast_to((1 + grow * np.array(q_levels))[None, :, None, None]
                                                               * (1 + np.arange(3))[None, None, :, None],
                                                               (len(case_algos), 3, 3, 4)).copy())},
                                coords={"algo": case_algos, "condition": list(CONDITIONS), "q_level": q_levels,
                                        "map_y": range(3), "map_x": range(4)})}
    return Run.from_cubes("synthetic", rob, training, cases, config=CONFIG, goal=GOAL)


def per(ks, gyre):
    """A cube function that is `ks` on KS and `gyre` on the gyre (a claim mixed across environments)."""
    return lambda env, *rest: (ks if env == "ks" else gyre)(env, *rest)


def paper_order(sign):  # the training reward in the paper's order (sign 1) or its reverse (-1)
    return lambda env, a: BASE - sign * 10 * training_order(env).index(a) if a in PAPER_AGENTS else BASE


def high_loss(losers, sc="measurement", loss=10.0):  # `losers` {algo: loss} lose at 30-40 % of `sc`
    return lambda env, a, s, lv, sel: BASE - (losers.get(a, 0.0) if s == sc and lv >= 0.3 else 0.0)


def gain(algo, amount, where, selection=None):  # `algo` gains `amount` where where(level, scenario)
    return lambda env, a, s, lv, sel: BASE + (amount if a == algo and where(lv, s)
                                              and sel == (selection or sel) else 0.0)


def at0(values):  # a return per algo, at every level alike
    return lambda env, a, *_: values.get(a, BASE)


OTHERS = {a: 10.0 for a in PAPER_AGENTS if a not in ENSEMBLES}
ENS = {a: 10.0 for a in ENSEMBLES}
high, noisy, low = (lambda lv, s: lv >= 0.3), (lambda lv, s: lv > 0), (lambda lv, s: lv <= 0.1)


def PAPER_CASES(env, a, c):  # the paper's fixed-case returns (the references: far below)
    return PAPER["cases"][env].get(a, {}).get(c, -1e3)


CASES = {  # claim: [(cubes, the word it must take)]: holds, against, mixed, unresolved
    "training": [(dict(train=paper_order(1)), "holds"), (dict(train=paper_order(-1)), "against"),
                 (dict(train=per(paper_order(1), paper_order(-1))), "mixed"), ({}, "not resolved")],
    "ensembles": [(dict(ret=high_loss(OTHERS)), "holds"), (dict(ret=high_loss(ENS)), "against"),
                  (dict(ret=per(high_loss(OTHERS), high_loss(ENS))), "mixed"), ({}, "not resolved")],
    "ua": [(dict(ret=gain("hypember", 5, high, "ua_0.25")), "holds"),
           (dict(ret=gain("hypember", -5, high, "ua_0.25")), "against"),
           (dict(ret=per(gain("hypember", 5, high, "ua_0.25"), gain("hypember", -5, high, "ua_0.25"))), "mixed"),
           ({}, "not resolved")],
    "hypember_sunrise": [(dict(ret=gain("hypember", 5, noisy)), "holds"),
                         (dict(ret=gain("hypember", -5, noisy)), "against"),
                         (dict(ret=per(gain("hypember", 5, noisy), gain("hypember", -5, noisy))), "mixed"),
                         ({}, "not resolved")],
    "hyperl_low": [(dict(ret=gain("hyperl", 5, low)), "holds"), (dict(ret=gain("hyperl", -5, low)), "against"),
                   (dict(ret=per(gain("hyperl", 5, low), gain("hyperl", -5, low))), "mixed"), ({}, "not resolved")],
    "polyl0": [(dict(ret=high_loss({a: 10.0 for a in PAPER_AGENTS if a != "polyl0_td3"}, "misspecification")),
                "holds"),
               (dict(ret=high_loss({"polyl0_td3": 10.0}, "misspecification")), "against"),
               (dict(ret=high_loss({"polyl0_td3": 5.0, "td3": 10.0}, "misspecification")), "mixed"),
               ({}, "not testable")],  # no agent affected: nothing to compare
    "q_std": [({}, "seen, one seed"), (dict(q_grows=False), "not seen, one seed")],  # one seed: no interval
    "stability": [(dict(wobble=lambda env, a: 20.0 if a == "sunrise" else 5.0), "holds"),
                  (dict(wobble=lambda env, a: 5.0 if a == "sunrise" else 20.0), "against"),
                  (dict(wobble=lambda env, a: 20.0 if (a == "sunrise") == (env == "ks") else 5.0), "mixed"),
                  ({}, "not resolved")],
    "robust": [(dict(ret=gain("hypember", 5, high)), "holds"), (dict(ret=gain("hypember", -5, high)), "against"),
               (dict(ret=per(gain("hypember", 5, high), gain("hypember", -5, high))), "mixed"), ({}, "not resolved")],
    "classical": [(dict(ret=at0({"classical": -10.0, "td3": -15.0})), "holds"),  # 1.5x classical's cost
                  (dict(ret=at0({"classical": -10.0})), "against"),  # the best agent at 10x
                  (dict(ret=per(at0({"classical": -10.0, "td3": -15.0}), at0({"classical": -10.0}))), "mixed"),
                  (dict(ret=at0({"classical": -10.0, "td3": -20.0})), "not resolved")],  # exactly 2x
    "zero": [(dict(ret=at0({"zero": -110.0})), "holds"), (dict(ret=at0({"zero": -90.0})), "against"),
             (dict(ret=per(at0({"zero": -110.0}), at0({"zero": -90.0}))), "mixed"), ({}, "not resolved")],
    "cases": [(dict(case=PAPER_CASES), "not testable")],  # one episode each: never a word
}


def test_every_claim_has_synthetic_cases():
    assert set(CASES) == set(CLAIMS)


@pytest.mark.parametrize("key, cubes, word", [(k, c, w) for k, cases in CASES.items() for c, w in cases],
                         ids=[f"{k}-{w}" for k, cases in CASES.items() for _, w in cases])
def test_a_claim_takes_the_word_its_synthetic_cubes_were_built_to_give(key, cubes, word):
    result = CLAIMS[key](synthetic_cubes(**cubes))
    assert result.word == word, result.cell
    assert all(c.env in ENVS for c in result.comparisons)


def test_the_fixed_cases_count_the_conditions_where_the_paper_s_best_agent_is_best():
    assert CLAIMS["cases"](synthetic_cubes(case=PAPER_CASES)).cell.endswith("(8 of 8 as the paper)")
    reversed_ = lambda *k: -PAPER_CASES(*k)  # noqa: E731  (the paper's worst agent is best)
    assert CLAIMS["cases"](synthetic_cubes(case=reversed_)).cell.endswith("(0 of 8 as the paper)")


def test_the_stability_cell_keeps_the_diverged_seeds():
    cell = CLAIMS["stability"](synthetic_cubes()).cell
    assert "diverged seeds HypEMBER 0/5, SUNRISE 0/5" in cell and cell.startswith("KS SUNRISE - HypEMBER")


def test_the_paper_s_numbers_are_quoted_from_paper_yaml():
    assert CLAIMS["training"].paper.startswith("KS HypeRL -70.4, HypEMBER -82.9, SUNRISE -143.0")
    assert CLAIMS["cases"].paper.startswith("KS best: HypeRL, HypEMBER, HypEMBER, HypEMBER; gyre best: SUNRISE")
    assert "-67.1 against -70.8" in CLAIMS["hypember_sunrise"].paper


def test_the_claims_figure_draws_every_comparison_in_its_claims_panel(reproduction):
    from hypember.claims import figure

    results = reproduction.results("long")
    fig = figure.draw(results, "long")
    drawn = {ax.get_title(loc="left"): len(ax.get_yticks()) for ax in fig.axes if ax.get_title(loc="left")}
    for key, result in results.items():
        for env in {c.env for c in result.comparisons}:
            name = {"ks": "KS", "gyre": "gyre"}[env]
            title = [t for t in drawn if t.startswith(f"{reproduction.CLAIMS[key].title} (") and t.endswith(name)]
            assert len(title) == 1 and drawn[title[0]] == sum(c.env == env for c in result.comparisons), (key, env)
