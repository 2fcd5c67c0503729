"""The paper's claims and the project's checks, each a function of a Run returning a Result.

A claim made of paired comparisons is declared as data (`Versus`: the metric, the levels, the
agents compared, the direction); what a claim adds to its cell, or a claim that compares nothing
with an interval, is a small function. CLAIMS is the registry, in the verdict table's order, its
texts from paper.yaml; results(run) gives every claim's Result."""
from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from hypember.figures import label

from .fmt import num
from .paper import AGENTS, CONDITIONS, DATA, ENSEMBLES, ENV_NAME, ENVS, SCENARIOS, case_best, paper_text, training_order
from .run import Run
from .verdict import Comparison, Result, judge, per_env, summary


@dataclass(frozen=True)
class Versus:
    """Paired comparisons, per environment and scenario: for each (a, b) of `pairs`, a's `metric`
    minus b's (`direction` "higher": a is claimed the higher; "lower": b's minus a's). A side is an
    agent or "agent@selection" ("@headline": the run's headline selection of the agent).

    metric: "return" (at `levels`), "drop" (30-40 % minus 0 %), "training" (the training reward's
    episodes) or "spread" (each seed's spread of its late evaluation returns). `what` labels a
    comparison: {a} and {b} the sides' labels, {sa} and {sb} their selections, {sc} the scenario.
    `pairs` is a list of (a, b), or a function of the environment giving it."""
    pairs: list | Callable[[str], list]
    metric: str = "return"
    levels: str = "zero"
    scenarios: tuple = ("measurement",)
    envs: tuple = ENVS
    direction: str = "higher"
    what: str = "{a} - {b}"

    def values(self, r: Run, env, side, scenario):
        algo, _, selection = side.partition("@")
        selection = r.selection(algo) if selection == "headline" else (selection or None)
        if self.metric == "return":
            return r.ret(env, algo, getattr(r, self.levels), scenario, selection)
        if self.metric == "drop":
            return r.drop(env, algo, scenario)
        if self.metric == "training":
            return r.training_returns(env, algo)
        if self.metric == "spread":
            return r.training_spread(env, algo)
        raise ValueError(f"unknown metric {self.metric!r}")

    def comparisons(self, r: Run) -> dict:
        parts = {}
        for env in (e for e in self.envs if e in r.envs):  # a run of one environment: its own
            pairs = self.pairs(env) if callable(self.pairs) else self.pairs
            parts[env] = []
            for sc in self.scenarios:
                for a, b in pairs:
                    first, second = (a, b) if self.direction == "higher" else (b, a)
                    what = self.what.format(a=label(a.split("@")[0]), b=label(b.split("@")[0]), sc=sc,
                                            sa=_selection(r, a), sb=_selection(r, b))
                    parts[env].append(Comparison.of(what, self.values(r, env, first, sc),
                                                    self.values(r, env, second, sc)))
        return parts

    def __call__(self, r: Run) -> Result:
        return per_env(self.comparisons(r))


def _selection(r: Run, side: str) -> str:
    algo, _, selection = side.partition("@")
    return r.selection(algo) if selection in ("headline", "") else selection


def against_rest(agent: str, rest=AGENTS) -> list:
    return [(agent, x) for x in rest if x != agent]


# ----------------------------------------------------------------------------- the claims' logic
def training(r: Run) -> Result:
    """The paper's training order, gap by gap, and which agent trained best."""
    result = Versus(lambda env: list(zip(training_order(env), training_order(env)[1:])), metric="training")(r)
    firsts = []
    for env in r.envs:
        means = {a: np.nanmean(r.training_returns(env, a)) for a in AGENTS}
        firsts.append(f"{ENV_NAME[env]} {label(max(means, key=means.get))}")
    result.cell = f"first: {', '.join(firsts)}. Paper's order, gap by gap: " + result.cell
    return result


def fixed_cases(r: Run) -> Result:
    """One episode per agent and condition: which agent is best, beside the paper's best; no word."""
    parts, agree = [], 0
    for env, ds in r.cases.items():
        best = []
        for cond in CONDITIONS:
            ours = {a: float(ds["return"].sel(algo=a, condition=cond)) for a in DATA["cases"][env]}
            mine = max(ours, key=ours.get)
            agree += mine == case_best(env, cond)
            best.append(label(mine))
        parts.append(f"{ENV_NAME[env]} best: {', '.join(best)}")
    cell = ("one episode per agent and condition, so no interval (and the paper's KS case starts from "
            "another state: docs/notes/2026-12-24-ks-fixed-case.md); " + "; ".join(parts)
            + f" ({agree} of {len(r.cases) * len(CONDITIONS)} as the paper)")
    return Result(cell, "not testable")


ensembles = Versus([(e, x) for e in ENSEMBLES for x in AGENTS if x not in ENSEMBLES], metric="drop")
ua = Versus([("hypember@headline", "hypember@mean")], levels="high", what="{sa} - {sb}")
hyperl_low = Versus(against_rest("hyperl"), levels="low", what="HypeRL - {b}")
robust = Versus(against_rest("hypember"), levels="high", scenarios=SCENARIOS, what="{b}, {sc}")


def hypember_sunrise(r: Run) -> Result:
    """HypEMBER minus SUNRISE at 5-40 %, every scenario; the same gap at 0 % as description."""
    result = Versus([("hypember", "sunrise")], levels="noisy", scenarios=SCENARIOS, what="{sc}")(r)
    at0 = [f"{ENV_NAME[env]} " + Comparison.of("", r.ret(env, "hypember", r.zero), r.ret(env, "sunrise", r.zero)).text()
           for env in r.envs]
    result.cell += f". The same gap at 0 %: {'; '.join(at0)}"
    return result


def polyl0(r: Run) -> Result:
    """PolyL0-TD3's change under KS misspecification against each agent's; not testable where no
    agent's own change is resolved."""
    env, sc = "ks", "misspecification"
    own = {a: Comparison.of(label(a), r.drop(env, a, sc), 0.0) for a in AGENTS}
    result = Versus(against_rest("polyl0_td3"), metric="drop", scenarios=(sc,), envs=(env,),
                    what="PolyL0-TD3 - {b}")(r)
    affected = [c for c in own.values() if c.word != "not resolved"]
    result.cell = (f"each agent's change 0 to 30-40 %, resolved for {len(affected)} of {len(own)} "
                   f"(PolyL0-TD3 {own['polyl0_td3'].text()}); " + result.cell)
    if not affected:
        result.word = "not testable"
    return result


def q_std(r: Run) -> Result:
    """One seed's model on one case: the ensemble's Q std, seen growing or not, no interval."""
    parts, grows = [], []
    if "ks" in r.cases:
        q = r.cases["ks"]["q_std"].sel(algo="hypember").mean("step")
        ideal, noisy = float(q.sel(condition="ideal")), float(q.sel(condition="measurement"))
        parts.append(f"KS along the case, mean Q std: {ideal:.3f} ideal, {noisy:.3f} at 20 %")
        grows.append(noisy > ideal)
    if "gyre" in r.cases:
        m = r.cases["gyre"]["map_q_std"].sel(algo="hypember")
        means, medians = (getattr(m, f)(["map_x", "map_y"]).values for f in ("mean", "median"))
        levels = " / ".join(f"{100 * v:.0f}" for v in m["q_level"].values)
        parts.append(f"gyre map at {levels} %, Q std mean {' / '.join(f'{v:.2f}' for v in means)}, "
                     f"median {' / '.join(f'{v:.2f}' for v in medians)}")
        grows.append(bool(np.all(np.diff(means) > 0) and np.all(np.diff(medians) > 0)))
    word = "seen, one seed" if grows and all(grows) else "not seen, one seed"
    return Result("; ".join(parts), word)


STABILITY = Versus([("hypember", "sunrise")], metric="spread", direction="lower",
                   what="SUNRISE - HypEMBER late spread")


def stability(r: Run) -> Result:
    """Per seed, the spread (std) of its evaluation returns over the second half of training,
    SUNRISE's minus HypEMBER's, paired by seed; the diverged seeds as description."""
    parts = STABILITY.comparisons(r)
    result = per_env(parts)
    cells = []
    for env, cs in parts.items():
        d = {a: r.diverged(env, a) for a in ENSEMBLES}
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a one-seed run's spreads are all NaN
            spread = {a: num(float(np.nanmean(r.training_spread(env, a)))) for a in ENSEMBLES}
        cells.append(f"{summary(env, cs)} (mean spread HypEMBER {spread['hypember']}, SUNRISE "
                     f"{spread['sunrise']}; diverged seeds HypEMBER {d['hypember']}/{r.seeds}, "
                     f"SUNRISE {d['sunrise']}/{r.seeds})")
    result.cell = "; ".join(cells)
    return result


def normalised(r: Run, env: str, algo: str) -> float:
    """`algo`'s mean return at 0 % on the scale 0 = zero action, 1 = classical control (comparable
    across environments)."""
    zero_, classical_ = (float(np.nanmean(r.ret(env, ref, r.zero))) for ref in ("zero", "classical"))
    if classical_ == zero_:  # no scale to measure on
        return float("nan")
    return float((np.nanmean(r.ret(env, algo, r.zero)) - zero_) / (classical_ - zero_))


def classical(r: Run) -> Result:
    """The best agent at 0 % against goal.within_classical x classical control's return, and its
    success where the environment has a target."""
    parts, comparisons, words = [], [], []
    within = r.goal["within_classical"]
    for env in r.envs:
        at0 = {a: r.ret(env, a, r.zero) for a in AGENTS}
        best = max(at0, key=lambda a: np.nanmean(at0[a]))
        reference = r.ret(env, "classical", r.zero)
        ratio = np.nanmean(at0[best]) / np.nanmean(reference)
        c = Comparison.of(f"{label(best)} - 2 x classical", at0[best], within * reference)
        c.norm = normalised(r, env, best)
        c1 = Comparison.of("", at0[best], reference)
        text = (f"{label(best)} {ratio:,.2f}x classical; minus classical {c1.text()}; "
                f"minus {within:g} x classical {c.text()}")
        ok = c.word
        if r.has_success(env):
            success = float(np.nanmean(r.ret(env, best, r.zero, var="success")))
            text += f"; success {100 * success:.0f} % (goal {100 * r.goal['min_success']:.0f} %)"
            if ok == "holds" and success < r.goal["min_success"]:
                ok = "against"
        parts.append(f"{ENV_NAME[env]} {ok}: {text}")
        c.env = env
        comparisons.append(c)
        words.append(ok)
    return Result("; ".join(parts), judge(words), comparisons)


BEAT_ZERO = Versus([(a, "zero") for a in AGENTS], what="{a}")


def zero(r: Run) -> Result:
    """Every agent minus zero action at 0 %, with the seeds above it."""
    parts = BEAT_ZERO.comparisons(r)
    for env, cs in parts.items():
        for (agent, _), c in zip(BEAT_ZERO.pairs, cs):
            c.norm = normalised(r, env, agent)
    result = per_env(parts)
    seeds = {env: (sum(c.above for c in cs), sum(c.seeds for c in cs)) for env, cs in parts.items()}
    result.cell = ("seeds above zero action: " + ", ".join(f"{ENV_NAME[e]} {k}/{n}" for e, (k, n) in seeds.items())
                   + "; " + result.cell)
    return result


# ----------------------------------------------------------------------------- the registry
@dataclass(frozen=True)
class Claim:
    key: str
    claim: str      # the full statement
    title: str      # the short title: its section's heading
    says: str       # the verdict table's row: what the paper says
    paper: str      # the paper's number, or where it shows the claim
    test: Callable[[Run], Result] = field(repr=False)
    project: bool = False  # the project's own check, not one of the paper's claims

    def __call__(self, r: Run) -> Result:
        return self.test(r)


LOGIC = {"training": training, "cases": fixed_cases, "ensembles": ensembles, "ua": ua,
         "hypember_sunrise": hypember_sunrise, "hyperl_low": hyperl_low, "polyl0": polyl0, "q_std": q_std,
         "stability": stability, "robust": robust, "classical": classical, "zero": zero}

CLAIMS = {c["key"]: Claim(c["key"], c["claim"], c["title"], c["says"], paper_text(c["paper"]), LOGIC[c["key"]],
                          c.get("project", False)) for c in DATA["claims"]}
PROJECT_CLAIMS = tuple(k for k, c in CLAIMS.items() if c.project)  # the project's competence checks


def results(r: Run) -> dict:
    """{key: Result} of every claim on run `r` (empty where the run has no cubes)."""
    return {key: claim(r) for key, claim in CLAIMS.items()} if r.present else {}
