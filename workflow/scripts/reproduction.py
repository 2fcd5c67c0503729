"""Every number, table and verdict of REPRODUCTION.md, from the committed cubes (nothing is trained
or evaluated here).

    python workflow/scripts/reproduction.py --write          # rewrite REPRODUCTION.md's generated blocks
    python workflow/scripts/reproduction.py --check          # exit 1 where the document and the cubes disagree
    python workflow/scripts/reproduction.py --scale quick    # one scale's blocks on stdout

The generated blocks are cogapp blocks (`cog -r` rewrites them in place, `cog --check` fails when a
rerun would change one): each is a line of Python between the markers that calls a function of this
module, and what it returns lies between that line and the end marker. `--write` and `--check` run
cog with this folder on its path; `cog -r -I workflow/scripts REPRODUCTION.md` is the same.

A scale's column comes from whatever cubes are committed under results/<scale>/cubes, and says
which run they hold (seeds, episodes, from the cube's own config attribute). Method, the same
everywhere: a difference between two agents, selections or levels is taken episode by episode (the
sweeps give them the same episodes and noise draws; training episode k of a seed draws the same
parameters for every agent), then bootstrapped over seeds and episodes (hypember.stats); a
difference is resolved where its 95 % interval excludes zero, and every interval is given with its
sign count over seeds. A claim holds where every comparison it makes is resolved its way; the
words never say more than the intervals.
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from hypember import config as hc  # noqa: E402
from hypember.figures import is_reference, label  # noqa: E402
from hypember.stats import CONFIDENCE, RESAMPLES, iqm, paired, sign_test, stratified_bootstrap  # noqa: E402

DOCUMENT = ROOT / "REPRODUCTION.md"
SCALES = ("quick", "long")
AGENTS = ("hyperl", "hypember", "sunrise", "polyl0_td3", "td3")  # the paper's tables' order
ENSEMBLES = ("hypember", "sunrise")
ENVS = ("ks", "gyre")
ENV_NAME = {"ks": "KS", "gyre": "gyre"}
SCENARIOS = ("measurement", "misspecification", "combined")
CONDITIONS = ("ideal", "measurement", "misspecification", "combined")
DIVERGED = 100.0  # a run whose critic loss over its last tenth exceeds this x its first half's median

# The paper's numbers (../paper/hypember-paper.tex): Tables 1-4, and the orders its text states.
PAPER = {
    "training": {"ks": {"hyperl": (-70.4, 6.2), "hypember": (-82.9, 8.4), "sunrise": (-143.0, 77.9),
                        "polyl0_td3": (-186.4, 66.8), "td3": (-207.9, 48.5)},
                 "gyre": {"hypember": (-28.6, 5.5), "hyperl": (-34.2, 1.3), "sunrise": (-49.3, 7.4),
                          "polyl0_td3": (-69.0, 2.2), "td3": (-76.5, 5.5)}},
    "cases": {"ks": {"hypember": {"ideal": -53.6, "measurement": -67.1, "misspecification": -61.1, "combined": -76.7},
                     "sunrise": {"ideal": -59.4, "measurement": -70.8, "misspecification": -73.7, "combined": -84.7},
                     "hyperl": {"ideal": -52.6, "measurement": -68.1, "misspecification": -66.7, "combined": -89.1}},
              "gyre": {"hypember": {"ideal": -9.75, "measurement": -315.9, "misspecification": -9.12, "combined": -307.8},
                       "sunrise": {"ideal": -8.80, "measurement": -629.8, "misspecification": -8.31, "combined": -631.40},
                       "hyperl": {"ideal": -44.65, "measurement": -376.59, "misspecification": -155.2, "combined": -368.09}}},
}
CASE_LEVELS = {"ks": "measurement 20 %, misspecification 30 %", "gyre": "measurement 40 %, misspecification 40 %"}


# ----------------------------------------------------------------------------- formatting
def num(x: float, digits: int = 1) -> str:
    if not np.isfinite(x):
        return "-"
    return f"{x:,.0f}" if abs(x) >= 10_000 else f"{x:,.{digits}f}"


def signed(x: float, digits: int = 1) -> str:
    if not np.isfinite(x):
        return "-"
    return f"{x:+,.0f}" if abs(x) >= 10_000 else f"{x:+,.{digits}f}"


def lr(x) -> str:
    return f"{x:.0e}".replace("e-0", "e-")


def squash(value) -> str:
    """An obs_squash setting: off, one number, or per environment."""
    if not value:
        return "off"
    if isinstance(value, dict):
        return ", ".join(f"{ENV_NAME.get(k, k)} {v:g}" for k, v in value.items() if v) or "off"
    return f"{value:g}"


def pct(levels) -> str:
    levels = [round(100 * float(v)) for v in levels]
    return f"{levels[0]} %" if len(levels) == 1 else f"{levels[0]}-{levels[-1]} %"


def table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def interval(values) -> str:
    m, lo, hi = stratified_bootstrap(values)
    return f"{num(m)} [{num(lo)}, {num(hi)}]"


# ----------------------------------------------------------------------------- comparisons
@dataclass
class Comparison:
    """One paired difference, signed so that above zero is the claim's way."""
    what: str
    mean: float
    low: float
    high: float
    above: int
    seeds: int
    env: str = ""

    @classmethod
    def of(cls, what, a, b):
        d = paired(a, b)
        return cls(what, d["mean"], d["low"], d["high"], d["above"], d["seeds"])

    @property
    def word(self) -> str:
        if self.low > 0:
            return "holds"
        if self.high < 0:
            return "against"
        return "not resolved"

    def text(self) -> str:
        return (f"{signed(self.mean)} [{signed(self.low)}, {signed(self.high)}] "
                f"{self.above}/{self.seeds}")


@dataclass
class Result:
    """A claim at one scale: its cell, its word and every comparison it made."""
    cell: str
    word: str
    comparisons: list = field(default_factory=list)


def judge(comparisons) -> str:
    """holds: every comparison resolved the claim's way; against: some resolved against it and none
    its way; partly / mixed; not resolved: none resolved."""
    words = [c.word for c in comparisons]
    held, against = words.count("holds"), words.count("against")
    if held == len(words):
        return "holds"
    if held and against:
        return "mixed"
    if held:
        return "partly"
    return "against" if against else "not resolved"


def summary(env, comparisons) -> str:
    """One environment's part of a cell: the weakest comparison (lowest mean) and the counts."""
    weakest = min(comparisons, key=lambda c: c.mean)
    if len(comparisons) == 1:
        return f"{ENV_NAME[env]} {weakest.what}: {weakest.text()}"
    words = [c.word for c in comparisons]
    return (f"{ENV_NAME[env]} {words.count('holds')} of {len(words)} hold, {words.count('against')} against; "
            f"weakest {weakest.what}: {weakest.text()}")


def per_env(parts: dict) -> Result:
    """A claim tested per environment: {env: [Comparison]} -> one Result."""
    for env, cs in parts.items():
        for c in cs:
            c.env = env
    comparisons = [c for cs in parts.values() for c in cs]
    return Result("; ".join(summary(env, cs) for env, cs in parts.items()), judge(comparisons), comparisons)


# ----------------------------------------------------------------------------- one scale's cubes
class Run:
    """A scale's committed cubes and the config they were made with (their `config` attribute)."""

    def __init__(self, scale: str):
        self.scale = scale
        cubes = ROOT / "results" / scale / "cubes"
        self.present = (cubes / "robustness.nc").exists() and (cubes / "training.nc").exists()
        if not self.present:
            return
        load = lambda name: xr.load_dataset(cubes / f"{name}.nc", engine="h5netcdf")  # noqa: E731
        self.rob, self.train = load("robustness"), load("training")
        self.cases = {env: load(f"cases_{env}") for env in ENVS if (cubes / f"cases_{env}.nc").exists()}
        self.config = json.loads(self.rob.attrs["config"])
        self.goal = hc.load(scale="paper")["report"]["goal"]  # the project's criterion, not the run's
        levels = self.rob["level"].values
        self.zero, self.noisy = [0.0], [float(v) for v in levels if v > 0]
        self.low = [float(v) for v in levels if v <= 0.1 + 1e-9]
        self.high = [float(v) for v in levels if v >= 0.3 - 1e-9]
        self.seeds = int(self.rob.sizes["seed"])

    # data
    def selection(self, algo):
        return hc.headline_selection(self.config, algo)

    def name(self, algo) -> str:
        """The agent's label, with its headline selection where that is not the mean action."""
        return label(algo) + (f" ({self.selection(algo)})" if self.selection(algo) != "mean" else "")

    def ret(self, env, algo, levels, scenario="measurement", selection=None, var="return") -> np.ndarray:
        """(seed, episode) values of `algo` averaged over `levels` (a reference: its one seed)."""
        block = self.rob[var].sel(env=env, scenario=scenario, algo=algo, selection=selection or self.selection(algo))
        block = block.sel(level=list(levels)).mean("level").transpose("seed", "episode").values
        return block[:1] if is_reference(algo) else block

    def drop(self, env, algo, scenario="measurement") -> np.ndarray:
        """Each episode's return at 30-40 % minus the same episode's at 0 %."""
        return self.ret(env, algo, self.high, scenario) - self.ret(env, algo, self.zero, scenario)

    def training_returns(self, env, algo) -> np.ndarray:
        """(seed, episode) returns of each seed's last `report.training_reward_last` of its
        training episodes (the training reward of Tables 1 and 3 is their mean)."""
        r = self.train["return"].sel(env=env, algo=algo).dropna("episode", how="all")
        last = max(1, math.floor(self.config["report"]["training_reward_last"] * r.sizes["episode"] + 0.5))
        return r.isel(episode=slice(-last, None)).transpose("seed", "episode").values

    def diverged(self, env, algo) -> int:
        """Seeds whose critic loss over the last tenth of training exceeds DIVERGED x the median of
        its first half."""
        loss = self.train["critic_loss"].sel(env=env, algo=algo).transpose("seed", "episode").values
        count = 0
        for row in loss:
            row = row[np.isfinite(row)]
            tenth = max(1, round(0.1 * row.size))
            count += bool(row.size and row[-tenth:].mean() > DIVERGED * np.median(row[: row.size // 2]))
        return count

    def describe(self) -> str:
        c, a = self.config, self.rob.attrs
        ep = c["training"]["episodes"]
        squashed = {k: v for k, v in ((al, c["algorithms"][al].get("obs_squash")) for al in AGENTS) if squash(v) != "off"}
        text = (f"`{self.scale}`: {self.seeds} seeds; training KS {ep['ks']} / gyre {ep['gyre']} episodes; "
                f"{self.rob.sizes['episode']} evaluation episodes per seed and level; "
                f"{c['algorithms']['sunrise']['ensemble_size']} ensemble members")
        if squashed:
            text += "; obs_squash " + ", ".join(f"{label(k)} {squash(v)}" for k, v in squashed.items())
        return text + f" ({self.provenance()})"

    def provenance(self) -> str:
        """The commits and CPUs of the run's training and sweep jobs (a run in parts may span
        several), with how many jobs each; a cube merged before jobs were recorded: the merge's own."""
        if "job_git_commit" not in self.rob:
            a = self.rob.attrs
            return f"cubes of git {a.get('git_commit', '?')[:7]}, {a.get('cpu_model', '?')}"

        def jobs(var, show=str):
            values = []
            for cube in (self.train, self.rob):
                for algo in cube["algo"].values:  # a reference's one file stands for every seed
                    block = cube[var].sel(algo=algo)
                    values += map(str, (block.isel(seed=[0]) if is_reference(algo) else block).values.ravel())
            names, counts = np.unique([v for v in values if v not in ("", "nan")], return_counts=True)
            return ", ".join(f"{show(n)} ({c})" for n, c in zip(names, counts))

        def commit(n):
            return n[:7] + (" dirty" if n.endswith("-dirty") else "")
        return f"jobs at git {jobs('job_git_commit', commit)}; on {jobs('job_cpu_model')}"

    # the claims
    def training_ranking(self) -> Result:
        parts = {}
        for env in ENVS:
            order = sorted(PAPER["training"][env], key=lambda a: -PAPER["training"][env][a][0])
            parts[env] = [Comparison.of(f"{label(a)} - {label(b)}", self.training_returns(env, a),
                                        self.training_returns(env, b)) for a, b in zip(order, order[1:])]
        result = per_env(parts)
        firsts = []
        for env in ENVS:
            means = {a: np.nanmean(self.training_returns(env, a)) for a in AGENTS}
            firsts.append(f"{ENV_NAME[env]} {label(max(means, key=means.get))}")
        result.cell = f"first: {', '.join(firsts)}. Paper's order, gap by gap: " + result.cell
        return result

    def fixed_cases(self) -> Result:
        parts, agree = [], 0
        for env, ds in self.cases.items():
            best = []
            for cond in CONDITIONS:
                paper = PAPER["cases"][env]
                ours = {a: float(ds["return"].sel(algo=a, condition=cond)) for a in paper}
                mine, theirs = max(ours, key=ours.get), max(paper, key=lambda a: paper[a][cond])
                agree += mine == theirs
                best.append(label(mine))
            parts.append(f"{ENV_NAME[env]} best: {', '.join(best)}")
        cell = "; ".join(parts) + f" ({agree} of {len(self.cases) * len(CONDITIONS)} as the paper)"
        return Result(cell, "not testable")

    def ensembles_degrade_least(self) -> Result:
        parts = {}
        for env in ENVS:
            parts[env] = [Comparison.of(f"{label(e)} - {label(x)}", self.drop(env, e), self.drop(env, x))
                          for e in ENSEMBLES for x in AGENTS if x not in ENSEMBLES]
        return per_env(parts)

    def ua_helps(self) -> Result:
        sel = self.selection("hypember")
        return per_env({env: [Comparison.of(f"{sel} - mean", self.ret(env, "hypember", self.high, selection=sel),
                                            self.ret(env, "hypember", self.high, selection="mean"))]
                        for env in ENVS})

    def hypember_beats_sunrise(self) -> Result:
        parts, at0 = {}, []
        for env in ENVS:
            parts[env] = [Comparison.of(sc, self.ret(env, "hypember", self.noisy, sc), self.ret(env, "sunrise", self.noisy, sc))
                          for sc in SCENARIOS]
            at0.append(f"{ENV_NAME[env]} " + Comparison.of("", self.ret(env, "hypember", self.zero),
                                                           self.ret(env, "sunrise", self.zero)).text())
        result = per_env(parts)
        result.cell += f". The same gap at 0 %: {'; '.join(at0)}"
        return result

    def hyperl_best_at_low_noise(self) -> Result:
        return per_env({env: [Comparison.of(f"HypeRL - {label(x)}", self.ret(env, "hyperl", self.low), self.ret(env, x, self.low))
                              for x in AGENTS if x != "hyperl"] for env in ENVS})

    def polyl0_least_affected(self) -> Result:
        env, sc = "ks", "misspecification"
        own = {a: Comparison.of(label(a), self.drop(env, a, sc), 0.0) for a in AGENTS}
        result = per_env({env: [Comparison.of(f"PolyL0-TD3 - {label(x)}", self.drop(env, "polyl0_td3", sc), self.drop(env, x, sc))
                                for x in AGENTS if x != "polyl0_td3"]})
        affected = [c for c in own.values() if c.word != "not resolved"]
        result.cell = (f"each agent's change 0 to 30-40 %, resolved for {len(affected)} of {len(own)} "
                       f"(PolyL0-TD3 {own['polyl0_td3'].text()}); " + result.cell)
        if not affected:
            result.word = "not testable"
        return result

    def q_std_grows(self) -> Result:
        parts, grows = [], []
        if "ks" in self.cases:
            q = self.cases["ks"]["q_std"].sel(algo="hypember").mean("step")
            ideal, noisy = float(q.sel(condition="ideal")), float(q.sel(condition="measurement"))
            parts.append(f"KS along the case, mean Q std: {ideal:.3f} ideal, {noisy:.3f} at 20 %")
            grows.append(noisy > ideal)
        if "gyre" in self.cases:
            m = self.cases["gyre"]["map_q_std"].sel(algo="hypember")
            means, medians = (getattr(m, f)(["map_x", "map_y"]).values for f in ("mean", "median"))
            levels = " / ".join(f"{100 * v:.0f}" for v in m["q_level"].values)
            parts.append(f"gyre map at {levels} %, Q std mean {' / '.join(f'{v:.2f}' for v in means)}, "
                         f"median {' / '.join(f'{v:.2f}' for v in medians)}")
            grows.append(bool(np.all(np.diff(means) > 0) and np.all(np.diff(medians) > 0)))
        word = "seen, one seed" if grows and all(grows) else "not seen, one seed"
        return Result("; ".join(parts), word)

    def stability(self) -> Result:
        parts, against, favour = [], False, False
        for env in ENVS:
            d = {a: self.diverged(env, a) for a in ENSEMBLES}
            spread = {}
            for a in ENSEMBLES:
                last = self.train["eval_return"].sel(env=env, algo=a, selection="mean").dropna("eval_point", how="all")
                spread[a] = float(last.isel(eval_point=-1).std(ddof=1))
            against |= d["hypember"] > d["sunrise"]
            favour |= d["hypember"] < d["sunrise"]
            parts.append(f"{ENV_NAME[env]} diverged seeds HypEMBER {d['hypember']}/{self.seeds}, SUNRISE "
                         f"{d['sunrise']}/{self.seeds}; std over seeds of the last evaluation "
                         f"{num(spread['hypember'])} and {num(spread['sunrise'])}")
        word = "against" if against and not favour else ("partly" if favour and not against else "not resolved")
        return Result("; ".join(parts), word)

    def hypember_most_robust(self) -> Result:
        parts = {}
        for env in ENVS:
            parts[env] = [Comparison.of(f"{label(x)}, {sc}", self.ret(env, "hypember", self.high, sc), self.ret(env, x, self.high, sc))
                          for sc in SCENARIOS for x in AGENTS if x != "hypember"]
        return per_env(parts)

    def competent(self) -> Result:
        parts, comparisons, word = [], [], []
        for env in ENVS:
            at0 = {a: self.ret(env, a, self.zero) for a in AGENTS}
            best = max(at0, key=lambda a: np.nanmean(at0[a]))
            classical = self.ret(env, "classical", self.zero)
            ratio = np.nanmean(at0[best]) / np.nanmean(classical)
            c = Comparison.of(f"{label(best)} - 2 x classical", at0[best], self.goal["within_classical"] * classical)
            c1 = Comparison.of("", at0[best], classical)
            text = (f"{label(best)} {ratio:,.2f}x classical; minus classical {c1.text()}; "
                    f"minus {self.goal['within_classical']:g} x classical {c.text()}")
            ok = c.word
            if self.has_success(env):
                success = float(np.nanmean(self.ret(env, best, self.zero, var="success")))
                text += f"; success {100 * success:.0f} % (goal {100 * self.goal['min_success']:.0f} %)"
                if ok == "holds" and success < self.goal["min_success"]:
                    ok = "against"
            parts.append(f"{ENV_NAME[env]} {ok}: {text}")
            c.env = env
            comparisons.append(c)
            word.append(ok)
        result = Result("; ".join(parts), "", comparisons)
        result.word = ("holds" if all(w == "holds" for w in word) else "mixed" if "holds" in word and "against" in word
                       else "partly" if "holds" in word else "against" if "against" in word else "not resolved")
        return result

    def beat_zero(self) -> Result:
        parts = {env: [Comparison.of(label(a), self.ret(env, a, self.zero), self.ret(env, "zero", self.zero)) for a in AGENTS]
                 for env in ENVS}
        result = per_env(parts)
        seeds = {env: (sum(c.above for c in cs), sum(c.seeds for c in cs)) for env, cs in parts.items()}
        result.cell = ("seeds above zero action: " + ", ".join(f"{ENV_NAME[e]} {k}/{n}" for e, (k, n) in seeds.items())
                       + "; " + result.cell)
        return result

    def has_success(self, env) -> bool:
        return "success" in self.rob and bool(self.rob["success"].sel(env=env).notnull().any())


CLAIMS = (  # (key, the claim, the paper's number, Run method)
    ("training", "Training ranking (Tables 1, 3)",
     "KS HypeRL -70.4, HypEMBER -82.9, SUNRISE -143.0, PolyL0-TD3 -186.4, TD3 -207.9; gyre HypEMBER -28.6, "
     "HypeRL -34.2, SUNRISE -49.3, PolyL0-TD3 -69.0, TD3 -76.5 (5 seeds)", Run.training_ranking),
    ("cases", "Fixed cases: HypEMBER best under uncertainty (Tables 2, 4)",
     "KS best: HypeRL, HypEMBER, HypEMBER, HypEMBER; gyre best: SUNRISE, HypEMBER, SUNRISE, HypEMBER "
     "(ideal, measurement, misspecification, combined)", Run.fixed_cases),
    ("ensembles", "The ensembles degrade least (measurement, 0 to 30-40 %)",
     "Figs. 3, 10 (curves, no numbers)", Run.ensembles_degrade_least),
    ("ua", "UA with lambda 0.25 helps at high noise (measurement, 30-40 %)",
     "Appendix D (curves, no numbers)", Run.ua_helps),
    ("hypember_sunrise", "HypEMBER beats SUNRISE under uncertainty (5-40 %)",
     "Figs. 3-5, 10-12; Table 2 at mu 0.175: -67.1 against -70.8 (measurement)", Run.hypember_beats_sunrise),
    ("hyperl_low", "HypeRL best at low noise (measurement, 0-10 %)",
     "Figs. 3, 10 (curves, no numbers)", Run.hyperl_best_at_low_noise),
    ("polyl0", "PolyL0-TD3 least affected by misspecification (KS, 0 to 30-40 %)",
     "Fig. 4 (curves, no numbers)", Run.polyl0_least_affected),
    ("q_std", "Ensemble Q std grows with noise (Figs. 9, 14)",
     "Figs. 9, 14 (maps, no numbers)", Run.q_std_grows),
    ("stability", "Abstract: HypEMBER trains more stably than SUNRISE",
     "Figs. 2, 10 (curves: smoother, less spread over seeds)", Run.stability),
    ("robust", "Abstract: HypEMBER most robust (30-40 %, every scenario, against each agent)",
     "Figs. 3-5, 10-12 (curves, no numbers)", Run.hypember_most_robust),
    ("classical", "Competence: the best agent within 2x classical control's cost (0 %)",
     "none (the paper shows no reference controller)", Run.competent),
    ("zero", "Competence: every agent beats zero action (0 %)",
     "none (the paper shows no reference controller)", Run.beat_zero),
)

OVERALL = {"holds": "reproduced", "partly": "partly", "mixed": "mixed", "not resolved": "not resolved",
           "against": "contradicted", "not testable": "not testable", "seen, one seed": "seen in one seed",
           "not seen, one seed": "not seen in one seed"}


@functools.lru_cache(maxsize=None)
def run(scale: str) -> Run:
    return Run(scale)


@functools.lru_cache(maxsize=None)
def results(scale: str) -> dict:
    r = run(scale)
    return {key: method(r) for key, _, _, method in CLAIMS} if r.present else {}


def verdict(quick: Result | None, long: Result | None) -> str:
    """The long scale decides (the reproduction scale); quick is named where it differs."""
    first = long or quick
    if first is None:
        return "no cubes"
    text = OVERALL[first.word] + ("" if long else " (quick only)")
    if long and quick and quick.word != long.word:
        text += f" (quick: {quick.word})"
    return f"**{text}**"


# ----------------------------------------------------------------------------- the blocks
def verdicts() -> str:
    """The verdict table: one row per claim, the paper's number, each scale's cell and word."""
    res = {s: results(s) for s in SCALES}
    head = ["claim", "paper's number"] + [f"{s} ({run(s).seeds} seeds)" if run(s).present else s for s in SCALES] + ["verdict"]
    rows = []
    for key, claim, paper, _ in CLAIMS:
        cells = [f"{res[s][key].word}: {res[s][key].cell}" if res[s] else "no cubes" for s in SCALES]
        rows.append([claim, paper, *cells, verdict(*(res[s].get(key) for s in SCALES))])
    return table(head, rows)


def reading() -> str:
    """The line under the verdict table: what an interval over N seeds can and cannot show."""
    counts = sorted({run(s).seeds for s in SCALES if run(s).present})
    tail = (1 - CONFIDENCE) / 2
    every = [n for n in counts if (1 / n) ** n > tail]  # the worst seed drawn n times is in the tail
    chance = ", ".join(f"{sign_test(n, n):.2f} for N = {n}" for n in counts)
    text = (f"Cells: a paired difference, mean [{100 * CONFIDENCE:.0f} % interval] k/N, with k of the N seeds "
            f"above zero on their own: above zero is the claim's way. ")
    if every:
        text += f"With N = {' or '.join(map(str, every))} an interval excludes zero only where every seed agrees. "
    text += f"All N seeds agree by chance alone with probability {chance} (two-sided sign test): "
    return text + ("a resolved difference describes these seeds, not yet new training runs; an unresolved "
                   "one says these seeds do not settle it, not that there is no difference.\n")


def runs() -> str:
    """Which run each column comes from."""
    return "".join(f"- {run(s).describe()}\n" if run(s).present else f"- `{s}`: no cubes committed\n"
                   for s in SCALES)


def method() -> str:
    return (f"Intervals: {100 * CONFIDENCE:.0f} % percentile intervals of a stratified bootstrap "
            f"({RESAMPLES} resamples: seeds with replacement, then each drawn seed's episodes), over the "
            f"episode-by-episode difference where two things are compared. A difference is resolved where "
            f"its interval excludes zero. The words of a claim: holds (every comparison it makes resolved "
            f"its way), partly (some, and none against), mixed (some each way), against (some against it, "
            f"none for it), not resolved (none resolved); seen / not seen in one seed (a point value "
            f"without an interval: one seed's model on one case); not testable (one episode each, or "
            f"nothing to compare: no agent affected). Divergence: a seed whose critic loss over the last "
            f"tenth of training is above {DIVERGED:.0f} x its median over the first half.\n")


def scales() -> str:
    """What the scales change, from the cubes' configs (the paper column: config.yaml's base)."""
    paper = hc.load(scale="paper")
    cfgs = {"paper": paper, **{s: run(s).config for s in SCALES if run(s).present}}

    def row(name, f):
        return [name] + [f(c) for c in cfgs.values()]

    t = lambda c: c["training"]  # noqa: E731
    a = lambda c, al: c["algorithms"][al]  # noqa: E731
    rows = [
        row("seeds", lambda c: str(len(t(c)["seeds"]))),
        row("training episodes x updates, KS", lambda c: f"{t(c)['episodes']['ks']} x {t(c)['updates_per_episode']['ks']} "
            f"({c['envs']['ks']['kwargs']['max_steps']} steps)"),
        row("training episodes x updates, gyre", lambda c: f"{t(c)['episodes']['gyre']} x {t(c)['updates_per_episode']['gyre']} "
            f"(up to {c['envs']['gyre']['kwargs']['max_steps']} steps)"),
        row("warm-up episodes", lambda c: str(t(c)["warmup_episodes"])),
        row("evaluation episodes per seed and level", lambda c: str(c["robustness"]["episodes"])),
        row("evaluation during training, every", lambda c: f"{t(c)['eval_every']['ks']} / {t(c)['eval_every']['gyre']} episodes"),
        row("ensemble members", lambda c: str(a(c, "sunrise")["ensemble_size"])),
        row("TD3-family exploration noise", lambda c: f"{a(c, 'td3')['explore_noise']:g}"),
        row("ensembles' entropy lr; actor update every", lambda c: f"{lr(a(c, 'sunrise')['alpha_lr'])}; {a(c, 'sunrise')['policy_delay']}"),
        row("SUNRISE widths, lr", lambda c: f"{'x'.join(map(str, a(c, 'sunrise')['actor']['hidden']))}, "
            f"{lr(a(c, 'sunrise')['actor_lr'])}"),
        row("hypernetwork trunk, generated layer", lambda c: f"{'-'.join(map(str, a(c, 'hyperl')['actor']['trunk']))} "
            f"({a(c, 'hyperl')['actor']['blocks']} blocks), {a(c, 'hyperl')['actor']['generated'][0]}"),
        row("HypeRL lr actor / critic", lambda c: f"{lr(a(c, 'hyperl')['actor_lr'])} / {lr(a(c, 'hyperl')['critic_lr'])}"),
        row("HypEMBER lr actor / critic", lambda c: f"{lr(a(c, 'hypember')['actor_lr'])} / {lr(a(c, 'hypember')['critic_lr'])}"),
        row("obs_squash (HypeRL, HypEMBER)", lambda c: squash(a(c, "hyperl").get("obs_squash"))),
    ]
    return table(["setting", *cfgs], rows)


def competence(scale: str) -> str:
    """Every agent at 0 % noise beside the references, per environment."""
    r = run(scale)
    if not r.present:
        return f"`{scale}`: no cubes committed.\n"
    out = [f"`{scale}`, at {pct(r.zero)} noise, {r.rob.sizes['episode']} full-length evaluation episodes per seed:\n"]
    for env in ENVS:
        classical = r.ret(env, "classical", r.zero)
        head = ["agent", "return [interval]", "median", "IQM", "x classical", "minus classical", "seeds above zero"]
        success = r.has_success(env)
        if success:
            head.insert(5, "success")
        rows = []
        for algo in (*AGENTS, "zero", "classical"):
            x = r.ret(env, algo, r.zero)
            row = [r.name(algo), interval(x),
                   num(np.nanmedian(x)), num(iqm(x)), f"{np.nanmean(x) / np.nanmean(classical):,.2f}x"]
            if success:
                row.append(f"{100 * np.nanmean(r.ret(env, algo, r.zero, var='success')):.0f} %")
            row.append("" if is_reference(algo) else Comparison.of("", x, classical).text())
            row.append("" if is_reference(algo) else
                       f"{Comparison.of('', x, r.ret(env, 'zero', r.zero)).above}/{r.seeds}")
            rows.append(row)
        out.append(f"{ENV_NAME[env]}, `{scale}`:\n\n" + table(head, rows))
        out.append(per_seed(r, env))
    return "\n".join(out)


def per_seed(r: "Run", env: str) -> str:
    """Each seed's mean return at 0 % (and its success, where the env has a target), every agent."""
    rows = []
    for algo in AGENTS:
        cells = [num(m) for m in np.nanmean(r.ret(env, algo, r.zero), axis=1)]
        if r.has_success(env):
            wins = 100 * np.nanmean(r.ret(env, algo, r.zero, var="success"), axis=1)
            cells = [f"{c} ({w:.0f} %)" for c, w in zip(cells, wins)]
        rows.append([r.name(algo), *cells])
    seeds = r.rob["seed"].values
    return (f"{ENV_NAME[env]}, `{r.scale}`, per seed (the mean over its episodes"
            f"{', with its success' if r.has_success(env) else ''}):\n\n"
            + table(["agent", *(f"seed {s}" for s in seeds)], rows))


def training() -> str:
    """Tables 1 and 3: the paper's mean +- std beside each scale's mean [interval]."""
    fractions = sorted({run(s).config["report"]["training_reward_last"] for s in SCALES if run(s).present})
    out = [f"The mean return over the last {' / '.join(f'{100 * f:g} %' for f in fractions)} of each seed's "
           f"training episodes, with its interval over seeds and those episodes.\n"]
    for env in ENVS:
        rows = [["paper (5 seeds, mean +- std)"] + [f"{m:.1f} +- {s:.1f}" for m, s in (PAPER["training"][env][a] for a in AGENTS)]]
        for s in SCALES:
            r = run(s)
            if r.present:
                ep = r.config["training"]["episodes"][env]
                steps = r.config["envs"][env]["kwargs"]["max_steps"]
                rows.append([f"`{s}` ({ep} episodes of {steps} steps)"] + [interval(r.training_returns(env, a)) for a in AGENTS])
        out.append(table([f"Table {1 if env == 'ks' else 3}, {ENV_NAME[env]}"] + [label(a) for a in AGENTS], rows))
    return "\n".join(out)


def curves(scale: str) -> str:
    """Evaluation return against training CPU-seconds, and the budget a log-linear trend of the
    curve's second half would need to reach 2 x classical control on these episodes."""
    r = run(scale)
    if not r.present or "eval_return" not in r.train:
        return f"`{scale}`: no evaluation curves.\n"
    out = []
    for env in ENVS:
        ev = r.train.sel(env=env)
        classical = float(ev["eval_return"].sel(algo="classical", selection="mean").mean())
        target = r.goal["within_classical"] * classical
        rows = []
        for algo in AGENTS:
            ret = ev["eval_return"].sel(algo=algo, selection=r.selection(algo)).dropna("eval_point", how="all")
            secs = ev["eval_train_wall_time"].sel(algo=algo).dropna("eval_point", how="all").mean("seed").values
            curve = ret.mean("seed").values
            half = max(2, len(curve) // 2)
            slope, icpt = np.polyfit(np.log(secs[-half:]), curve[-half:], 1)
            if curve[-1] >= target:
                need = "reached"
            elif slope <= 0:
                need = "no upward trend"
            elif (target - icpt) / slope > np.log(100 * secs[-1]):
                need = "beyond 100x this run"
            else:
                t = np.exp((target - icpt) / slope)
                need = f"about {t:,.0f} s ({t / secs[-1]:.2f}x the last point's)"
            rows.append([label(algo), f"{secs[0]:,.0f} ... {secs[-1]:,.0f}", ", ".join(num(v, 0) for v in curve),
                         f"{num(curve[-1])} ({num(float(ret.isel(eval_point=-1).std()))})", need])
        out.append(f"{ENV_NAME[env]}, `{scale}` (classical control {num(classical)} on these episodes, so "
                   f"{r.goal['within_classical']:g} x classical is {num(target)}):\n\n"
                   + table(["agent", "CPU-s at the points", "return at the points", "last (std over seeds)",
                            f"trend to {r.goal['within_classical']:g} x classical"], rows))
    return "\n".join(out)


def cases() -> str:
    """Tables 2 and 4: the paper / quick / long returns of the fixed case, condition by condition."""
    out = []
    for env in ENVS:
        shown = [s for s in SCALES if run(s).present and env in run(s).cases]
        head = [f"{ENV_NAME[env]} fixed case ({CASE_LEVELS[env]}): paper / " + " / ".join(shown)]
        algos = list(PAPER["cases"][env])
        head += [label(a) for a in algos] + ["zero action", "classical"]
        rows = []
        for cond in CONDITIONS:
            row = [cond]
            for a in algos + ["zero", "classical"]:
                vals = [f"{PAPER['cases'][env][a][cond]:g}"] if a in PAPER["cases"][env] else []
                vals += [num(float(run(s).cases[env]["return"].sel(algo=a, condition=cond)), 2) for s in shown]
                row.append(" / ".join(vals))
            rows.append(row)
        out.append(table(head, rows))
    return "\n".join(out)


def robustness(scale: str) -> str:
    """Mean return per level under measurement noise, and each agent's change from 0 % to 30-40 %."""
    r = run(scale)
    if not r.present:
        return f"`{scale}`: no cubes committed.\n"
    out = []
    levels = r.rob["level"].values
    for env in ENVS:
        rows = [[label(a)] + [num(np.nanmean(r.ret(env, a, [float(v)])), 0) for v in levels] for a in (*AGENTS, "zero", "classical")]
        if env == ENVS[0]:
            out.append(f"`{scale}`: the change is each episode's return at {pct(r.high)} minus the same "
                       f"episode's at {pct(r.zero)}.\n")
        out.append(table([f"{ENV_NAME[env]}, measurement, `{scale}`"] + [f"{100 * v:.0f} %" for v in levels], rows))
        rows = [[label(a)] + [Comparison.of("", r.drop(env, a, sc), 0.0).text() for sc in SCENARIOS] for a in AGENTS]
        out.append(table([f"{ENV_NAME[env]}, change 0 to {pct(r.high)}, `{scale}`"] + list(SCENARIOS), rows))
    return "\n".join(out)


def q_values() -> str:
    """Figs. 9 and 14: HypEMBER's ensemble Q along the KS case and over the gyre domain."""
    shown = [s for s in SCALES if run(s).present and {"ks", "gyre"} <= set(run(s).cases)]
    rows = []
    for var, name in (("q_std", "Q std"), ("q_mean", "Q mean")):
        for cond in CONDITIONS:
            vals = [float(run(s).cases["ks"][var].sel(algo="hypember", condition=cond).mean("step")) for s in shown]
            rows.append([f"KS case, {cond}: mean {name} over the steps"] + [f"{v:.3f}" if var == "q_std" else f"{v:.2f}" for v in vals])
    for var, name in (("map_q_std", "Q std"), ("map_q_mean", "Q mean")):
        for stat in ("mean", "median"):
            row = [f"gyre map at {' / '.join(f'{100 * v:.0f}' for v in run(shown[0]).cases['gyre']['q_level'].values)} %: {stat} {name}"]
            for s in shown:
                m = run(s).cases["gyre"][var].sel(algo="hypember")
                row.append(" / ".join(f"{v:.2f}" for v in getattr(m, stat)(["map_x", "map_y"]).values))
            rows.append(row)
    return table(["HypEMBER (seed 0)"] + shown, rows)


def lambdas(scale: str) -> str:
    """Appendix D: every UA lambda minus HypEMBER's own mean action, paired, at 5-40 % and 30-40 %."""
    r = run(scale)
    if not r.present:
        return f"`{scale}`: no cubes committed.\n"
    ua = [s for s in r.rob["selection"].values if s != "mean"]
    rows = []
    for env in ENVS:
        for sc in SCENARIOS:
            for name, lv in ((pct(r.noisy), r.noisy), (pct(r.high), r.high)):
                rows.append([f"{ENV_NAME[env]}, {sc}, {name}"] +
                            [Comparison.of("", r.ret(env, "hypember", lv, sc, s), r.ret(env, "hypember", lv, sc, "mean")).text() for s in ua])
    return table([f"`{scale}`: UA minus mean action"] + list(ua), rows)


def claims_in_full() -> str:
    """Every comparison behind each verdict cell, quick beside long (the same comparisons)."""
    shown = [s for s in SCALES if results(s)]
    rows = []
    for key, claim, _, _ in CLAIMS:
        per_scale = [results(s)[key].comparisons for s in shown]
        for i, comparisons in enumerate(zip(*per_scale)):
            cells = [c.text() + ("" if c.word == "not resolved" else f" {c.word}") for c in comparisons]
            whats = list(dict.fromkeys(c.what for c in comparisons))  # a best agent may differ by scale
            env = f"{ENV_NAME[comparisons[0].env]}: " if comparisons[0].env else ""
            rows.append([claim if i == 0 else "", env + " / ".join(whats), *cells])
    return table(["claim", "comparison", *(f"{s}: difference [interval] k/N" for s in shown)], rows)


# ----------------------------------------------------------------------------- command line
def cog(*args: str) -> int:
    from cogapp import Cog

    sys.modules.setdefault("reproduction", sys.modules[__name__])
    return Cog().main(["cog", "-I", str(Path(__file__).parent), *args])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--write", action="store_true", help="rewrite the document's generated blocks")
    what.add_argument("--check", action="store_true", help="exit 1 where the document and the cubes disagree")
    what.add_argument("--scale", help="print one scale's blocks")
    parser.add_argument("--doc", default=str(DOCUMENT), help="the document (default: REPRODUCTION.md)")
    args = parser.parse_args()
    if args.write:
        return cog("-r", args.doc)
    if args.check:
        status = cog("--check", "--diff", "--check-fail-msg=rerun: python workflow/scripts/reproduction.py --write", args.doc)
        return 1 if status else 0
    scale = args.scale or "quick"
    for block in (runs(), competence(scale), curves(scale), robustness(scale), lambdas(scale), claims_in_full()):
        print(block)
    return 0


if __name__ == "__main__":
    sys.exit(main())
