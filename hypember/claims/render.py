"""REPRODUCTION.md's generated blocks (and README's headline): every number, table and verdict of
the page, from the committed cubes (nothing is trained or evaluated here). Each block function is
what a cog line of the page calls (workflow/scripts/reproduction.py re-exports them); the committed
runs are read once and kept (`run`, `results`).

Method, the same everywhere: a difference between two agents, selections or levels is taken
episode by episode (the sweeps give them the same episodes and noise draws; training episode k of a
seed draws the same parameters for every agent), then bootstrapped over seeds and episodes
(hypember.stats); a difference is resolved where its 95 % interval excludes zero, and every
interval is given with its sign count over seeds. A claim holds where every comparison it makes is
resolved its way; the words never say more than the intervals.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from hypember import config as hc
from hypember import evidence, layout
from hypember.figures import is_reference, label
from hypember.stats import CONFIDENCE, RESAMPLES, iqm, sign_test

from .claims import CLAIMS, PROJECT_CLAIMS, normalised
from .claims import results as claim_results
from .fmt import interval, lr, num, pct, signed, squash, table
from .paper import AGENTS, CASE_LEVELS, CONDITIONS, ENV_NAME, ENVS, PAPER, PAPER_SEEDS, SCENARIOS, TRAINING_TABLE
from .run import DIVERGED, Run
from .verdict import WORD, Comparison, Result

ROOT = hc.project_root(Path(__file__).parent)
SCALES = ("quick", "long")
OVERALL = WORD  # the verdict column speaks the cells' words


@functools.cache
def run(scale: str) -> Run:
    """The committed run of `scale` (reference/<scale>/cubes), read once."""
    return Run(scale, evidence.cubes(scale, ROOT))


@functools.cache
def results(scale: str) -> dict:
    return claim_results(run(scale))


def verdict(quick: Result | None, long: Result | None) -> str:
    """The long scale decides (the reproduction scale), in one word; quick alone where long is absent."""
    first = long or quick
    return "no cubes" if first is None else f"**{OVERALL[first.word]}**"


def anchor(title: str) -> str:
    """GitHub's anchor of a heading."""
    return "".join(c for c in title.lower().replace(" ", "-") if c.isalnum() or c in "-_")


# ----------------------------------------------------------------------------- the blocks
def headline(scale: str = "long") -> str:
    """README's first lines: how many of the paper's claims `scale`'s run reproduces, whether its
    agents control the systems at all, and for long the width step's outcome."""
    r, res = run(scale), results(scale)
    if not res:
        return f"`{scale}`: no cubes committed.\n"
    paper = [OVERALL[res[key].word] for key in CLAIMS if key not in PROJECT_CLAIMS]  # one word each
    full = paper.count(OVERALL["holds"])
    meaning = {"partly": "partly (some comparisons for, none against)",
               "mixed": "mixed (resolved against in some comparisons)", "against": "against",
               "unresolved": "unresolved (no interval excludes zero)", "untestable": "untestable",
               "seen": "seen in one seed's model only", "unseen": "not seen in one seed's model"}
    rest = ", ".join(f"{paper.count(w)} {meaning[w]}" for w in dict.fromkeys(OVERALL.values())
                     if w != OVERALL["holds"] and paper.count(w))
    checks = "; ".join(f"{CLAIMS[key].claim.split(': ', 1)[1].split(' (')[0]}: {OVERALL[res[key].word]}"
                       for key in PROJECT_CLAIMS)
    rule = committed_width_rule()
    step = (f" Is HypEMBER weak because long's hypernetworks are 60x smaller than the paper's? The width step "
            f"on KS: {rule['outcome']} ([docs/studies.md](docs/studies.md#the-width-step-on-ks))."
            if scale == "long" and rule else "")
    return (f"At `{scale}`, the reproduction ({r.seeds} seeds), {full or 'none'} of the paper's {len(paper)} "
            f"claims holds in full: {rest}. The project's own checks: {checks}.{step}\n")


def verdicts() -> str:
    """The verdict tables, the paper's claims and then the project's checks: one short row per
    claim, one word per cell, each claim linked to its section. The width step's words are in its
    own section, beside long's on KS alone: beside these both-environment verdicts they would not pair."""
    res = {s: results(s) for s in SCALES}
    columns = [f"{s} ({run(s).seeds} seeds)" if run(s).present else s for s in SCALES] + ["verdict"]

    def rows(keys):
        out = []
        for key in keys:
            title, says = CLAIMS[key].title, CLAIMS[key].says
            cells = [WORD[res[s][key].word] if res[s] else "no cubes" for s in SCALES]
            out.append([f"[{title}](#{anchor(title)})", says, *cells, verdict(*(res[s].get(key) for s in SCALES))])
        return out

    paper = [k for k in CLAIMS if k not in PROJECT_CLAIMS]
    return (table(["the paper's claim", "it says", *columns], rows(paper)) + "\n"
            + table(["the project's check", "it asks", *columns], rows(PROJECT_CLAIMS)))


def findings() -> str:
    """The page's opening: what reproduces at long and what does not, from the verdict words."""
    res = results("long")
    if not res:
        return "No long cubes are committed yet.\n"

    def named(words):
        return [c.title for k, c in CLAIMS.items() if k not in PROJECT_CLAIMS and res[k].word in words]

    def counted(key):  # a claim with its comparisons' tally
        words = [c.word for c in res[key].comparisons]
        tally = f"{words.count('holds')} of {len(words)} comparisons for it, {words.count('against')} against"
        rest = len(words) - words.count("holds") - words.count("against")
        return f"{CLAIMS[key].title} ({tally}" + (f", {rest} unresolved)" if rest else ")")

    held, partly = named(("holds",)), named(("partly",))
    mixed = [counted(k) for k in CLAIMS if k not in PROJECT_CLAIMS and res[k].word in ("mixed", "against")]
    unresolved, untestable = named(("not resolved",)), named(("not testable",))
    seen = named(("seen, one seed", "not seen, one seed"))
    checks = "; ".join(f"{CLAIMS[k].title.lower()}: {WORD[res[k].word]}" for k in PROJECT_CLAIMS)
    total = sum(k not in PROJECT_CLAIMS for k in CLAIMS)
    rule = committed_width_rule()
    step = (f"its outcome, {rule['outcome']}, and why are below" if rule else
            "its verdict will be written below once its cubes are committed")
    out = [f"**What reproduces.** At `long`, the reproduction ({run('long').seeds} seeds), "
           f"{len(held) or 'none'} of the paper's {total} claims holds in full"
           + (f" ({', '.join(held)})" if held else "")
           + (f"; {len(partly)} hold in part, some comparisons for them and none against ({', '.join(partly)})"
              if partly else "")
           + (f"; seen in one seed's model, without an interval: {', '.join(seen)}" if seen else "")
           + f". The agents do control both systems (the project's checks, not the paper's claims: {checks}).\n"]
    parts = []
    if mixed:
        parts.append(f"resolved both ways (mixed) or against, so not reproduced: {'; '.join(mixed)}")
    if unresolved:
        parts.append(f"no interval excludes zero: {', '.join(unresolved)}")
    if untestable:
        parts.append(f"nothing to compare: {', '.join(untestable)}")
    out.append("**What does not.** " + ". ".join(p[0].upper() + p[1:] for p in parts) + ".\n")
    out.append("**Why.** Under KS measurement noise the two hypernetwork agents break down where SUNRISE does "
               "not, and long's hypernetworks are far smaller than the paper's: [the width step](#the-width-step-"
               f"is-hypember-weak-because-its-hypernetworks-are-small) measures whether size is the reason ({step}). "
               "The paper's fixed-case returns cannot be reached on this project's KS grid "
               "([docs/notes](docs/notes/2026-12-24-ks-fixed-case.md)).\n")
    return "\n".join(out)


def claim_sections() -> str:
    """One short section per claim: the paper's number, then each scale's word and cell."""
    out = []
    for key, c in CLAIMS.items():
        lines = [f"### {c.title}", "", f"{c.claim}. The paper: {c.paper}.", ""]
        for s in SCALES:
            r = results(s).get(key)
            lines.append(f"- `{s}`: **{WORD[r.word]}**: {r.cell}" if r else f"- `{s}`: no cubes")
        out.append("\n".join(lines) + "\n")
    return "\n".join(out)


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
            f"nothing to compare: no agent affected). Stability: per seed, the spread of its evaluation "
            f"returns about a straight line through the second half of its evaluation points (its jumps, "
            f"not its trend), SUNRISE's minus HypEMBER's, paired by seed. Divergence: a seed whose critic "
            f"loss over the last tenth of training is above {DIVERGED:.0f} x its median over the first half.\n")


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
        row("training episodes x updates, KS",
            lambda c: f"{t(c)['episodes']['ks']} x {t(c)['updates_per_episode']['ks']} "
            f"({c['envs']['ks']['kwargs']['max_steps']} steps)"),
        row("training episodes x updates, gyre",
            lambda c: f"{t(c)['episodes']['gyre']} x {t(c)['updates_per_episode']['gyre']} "
            f"(up to {c['envs']['gyre']['kwargs']['max_steps']} steps)"),
        row("warm-up episodes", lambda c: str(t(c)["warmup_episodes"])),
        row("evaluation episodes per seed and level", lambda c: str(c["robustness"]["episodes"])),
        row("evaluation during training, every",
            lambda c: f"{t(c)['eval_every']['ks']} / {t(c)['eval_every']['gyre']} episodes"),
        row("ensemble members", lambda c: str(a(c, "sunrise")["ensemble_size"])),
        row("TD3-family exploration noise", lambda c: f"{a(c, 'td3')['explore_noise']:g}"),
        row("ensembles' entropy lr; actor update every",
            lambda c: f"{lr(a(c, 'sunrise')['alpha_lr'])}; {a(c, 'sunrise')['policy_delay']}"),
        row("SUNRISE widths, lr", lambda c: f"{'x'.join(map(str, a(c, 'sunrise')['actor']['hidden']))}, "
            f"{lr(a(c, 'sunrise')['actor_lr'])}"),
        row("hypernetwork trunk, generated layer", lambda c: f"{'-'.join(map(str, a(c, 'hyperl')['actor']['trunk']))} "
            f"({a(c, 'hyperl')['actor']['blocks']} blocks), {a(c, 'hyperl')['actor']['generated'][0]}"),
        *(row(f"{label(al)} lr actor / critic",
              lambda c, al=al: f"{lr(a(c, al)['actor_lr'])} / {lr(a(c, al)['critic_lr'])}")
          for al in ("hyperl", "hypember")),
        row("obs_squash (HypeRL, HypEMBER)", lambda c: squash(a(c, "hyperl").get("obs_squash"))),
    ]
    return table(["setting", *cfgs], rows)


def competence(scale: str) -> str:
    """Every agent at 0 % noise beside the references, per environment."""
    r = run(scale)
    if not r.present:
        return f"`{scale}`: no cubes committed.\n"
    out = [f"`{scale}`, at {pct(r.zero)} noise, {r.rob.sizes['episode']} full-length evaluation episodes per seed "
           f"(normalised: 0 = zero action, 1 = classical control):\n"]
    for env in ENVS:
        classical = r.ret(env, "classical", r.zero)
        head = ["agent", "return [interval]", "median", "IQM", "x classical", "normalised", "minus classical",
                "seeds above zero"]
        success = r.has_success(env)
        if success:
            head.insert(5, "success")
        rows = []
        for algo in (*AGENTS, "zero", "classical"):
            x = r.ret(env, algo, r.zero)
            row = [r.name(algo), interval(x),
                   num(np.nanmedian(x)), num(iqm(x)), f"{np.nanmean(x) / np.nanmean(classical):,.2f}x",
                   f"{normalised(r, env, algo):.2f}"]
            if success:
                row.append(f"{100 * np.nanmean(r.ret(env, algo, r.zero, var='success')):.0f} %")
            row.append("" if is_reference(algo) else Comparison.of("", x, classical).text())
            row.append("" if is_reference(algo) else
                       f"{Comparison.of('', x, r.ret(env, 'zero', r.zero)).above}/{r.seeds}")
            rows.append(row)
        out.append(f"{ENV_NAME[env]}, `{scale}`:\n\n" + table(head, rows))
        out.append(per_seed(r, env))
    return "\n".join(out)


def per_seed(r: Run, env: str) -> str:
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
        rows = [[f"paper ({PAPER_SEEDS} seeds, mean +- std)"]
                + [f"{m:.1f} +- {s:.1f}" for m, s in (PAPER["training"][env][a] for a in AGENTS)]]
        for s in SCALES:
            r = run(s)
            if r.present:
                ep = r.config["training"]["episodes"][env]
                steps = r.config["envs"][env]["kwargs"]["max_steps"]
                rows.append([f"`{s}` ({ep} episodes of {steps} steps)"]
                            + [interval(r.training_returns(env, a)) for a in AGENTS])
        out.append(table([f"Table {TRAINING_TABLE[env]}, {ENV_NAME[env]}"] + [label(a) for a in AGENTS], rows))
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
        rows = [[label(a)] + [num(np.nanmean(r.ret(env, a, [float(v)])), 0) for v in levels]
                for a in (*AGENTS, "zero", "classical")]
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
            rows.append([f"KS case, {cond}: mean {name} over the steps"]
                        + [f"{v:.3f}" if var == "q_std" else f"{v:.2f}" for v in vals])
    for var, name in (("map_q_std", "Q std"), ("map_q_mean", "Q mean")):
        for stat in ("mean", "median"):
            at = " / ".join(f"{100 * v:.0f}" for v in run(shown[0]).cases["gyre"]["q_level"].values)
            row = [f"gyre map at {at} %: {stat} {name}"]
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
                            [Comparison.of("", r.ret(env, "hypember", lv, sc, s),
                                           r.ret(env, "hypember", lv, sc, "mean")).text() for s in ua])
    return table([f"`{scale}`: UA minus mean action"] + list(ua), rows)


def claims_in_full() -> str:
    """Every comparison behind each verdict cell, quick beside long (the same comparisons)."""
    shown = [s for s in SCALES if results(s)]
    rows = []
    for key, c in CLAIMS.items():
        claim = c.claim
        per_scale = [results(s)[key].comparisons for s in shown]
        for i, comparisons in enumerate(zip(*per_scale)):
            cells = [c.text() + ("" if c.word == "not resolved" else f" {c.word}") for c in comparisons]
            whats = list(dict.fromkeys(c.what for c in comparisons))  # a best agent may differ by scale
            env = f"{ENV_NAME[comparisons[0].env]}: " if comparisons[0].env else ""
            rows.append([claim if i == 0 else "", env + " / ".join(whats), *cells])
    return table(["claim", "comparison", *(f"{s}: difference [interval] k/N" for s in shown)], rows)


# ----------------------------------------------------------------------------- the width step
# Is HypEMBER weaker than the paper says because long's hypernetworks are 60x smaller than the
# paper's? The `wide` scale trains these agents on KS with about 4x the parameters, on long's
# evaluation episodes. Its rule was fixed before its results were in (docs/studies.md#the-width-step-on-ks).
WIDE_AGENTS = ("hypember", "sunrise", "hyperl")
WIDE_NOISE = 0.2  # the degradation: the mean return at 20 % measurement noise over that at 0 %, less 1


def seed_means(r: Run, algo: str, levels) -> np.ndarray:
    return np.nanmean(r.ret("ks", algo, levels), axis=1)


def degradation(r: Run, algo: str) -> float:
    """The relative loss of return from 0 to 20 % measurement noise (+1.42: 142 % more cost)."""
    return float(np.nanmean(r.ret("ks", algo, [WIDE_NOISE])) / np.nanmean(r.ret("ks", algo, r.zero)) - 1)


def width_rule(long: Run, wide: Run) -> dict:
    """The decision rule of the width step, from long's and wide's KS cubes:
    - guard: each wider agent's mean return at 0 % is no worse than long's mean less one standard
      deviation over seeds, else the step is inconclusive;
    - size matters if HypEMBER (its headline selection) minus SUNRISE at 30-40 % measurement is
      no longer resolved against HypEMBER, or HypEMBER's degradation falls within 1.5x SUNRISE's;
    - not size if that gap stays resolved below zero at half its long size or more, HypEMBER's
      degradation stays at least 2x SUNRISE's, and HypeRL's degradation moves the same way as
      HypEMBER's from long to wide;
    - inconclusive otherwise.
    Returns the outcome with each test's result (`tests`) and the numbers they read."""
    guard = {}
    for algo in WIDE_AGENTS:
        m = seed_means(long, algo, long.zero)
        floor = float(m.mean() - m.std())
        guard[algo] = (float(np.nanmean(wide.ret("ks", algo, wide.zero))), floor)
    gap = {name: Comparison.of("HypEMBER - SUNRISE", r.ret("ks", "hypember", r.high), r.ret("ks", "sunrise", r.high))
           for name, r in (("long", long), ("wide", wide))}
    deg = {algo: (degradation(long, algo), degradation(wide, algo)) for algo in WIDE_AGENTS}
    (hl, h), s_, (yl, y) = deg["hypember"], deg["sunrise"][1], deg["hyperl"]
    undertrained = [a for a, (mean, floor) in guard.items() if mean < floor]
    tests = {"trained": not undertrained,
             "gap unresolved": gap["wide"].word != "against",  # size
             "degradation close": h <= 1.5 * s_,  # size
             "gap kept": gap["wide"].high < 0 and gap["wide"].mean <= 0.5 * gap["long"].mean,  # not size
             "degradation far": h >= 2 * s_,  # not size
             "hyperl moves with": bool(np.sign(y - yl) == np.sign(h - hl))}  # not size
    if not tests["trained"]:
        outcome = "inconclusive"
    elif tests["gap unresolved"] or tests["degradation close"]:
        outcome = "size matters"
    elif tests["gap kept"] and tests["degradation far"] and tests["hyperl moves with"]:
        outcome = "not size"
    else:
        outcome = "inconclusive"
    return {"guard": guard, "undertrained": undertrained, "gap": gap, "degradation": deg, "tests": tests,
            "outcome": outcome, "names": {a: wide.name(a) for a in WIDE_AGENTS}}


@functools.cache
def committed_width_rule() -> dict | None:
    """The width rule on the committed long and wide cubes, computed once; None until both exist."""
    long, wide = run("long"), run("wide")
    return width_rule(long, wide) if long.present and wide.present else None


@functools.cache
def width_results() -> dict | None:
    """Every claim's Result on KS at long and at the width step: long's run with wide's agents in
    place of its own (the same evaluation episodes: each comparison stays paired episode by
    episode); None until wide's cubes are committed."""
    long, wide = run("long"), run("wide")
    if not (long.present and wide.present):
        return None
    step = long.with_agents_of(wide, WIDE_AGENTS, "ks", "wide, KS")
    return {"long": claim_results(long.only("ks")), "wide": claim_results(step)}


def width_words() -> str:
    """Each claim's word on KS, long's beside the width step's."""
    step = width_results()
    rows = [[f"[{c.title}](#{anchor(c.title)})", WORD[step["long"][k].word], WORD[step["wide"][k].word]]
            for k, c in CLAIMS.items()]
    return table(["claim, on KS", "long", "wide"], rows)


def width_sentence(rule: dict) -> str:
    """The rule's outcome in one sentence, why, and what each of its tests found."""
    g, d, t, name = rule["gap"], rule["degradation"], rule["tests"], rule["names"]
    h, s_ = name["hypember"], name["sunrise"]
    fails = rule["undertrained"]
    guard = ", ".join(f"{name[a]} returns {num(rule['guard'][a][0])} at 0 % against long's mean less one sd, "
                      f"{num(rule['guard'][a][1])}" for a in fails)
    gap = ("no longer resolved against HypEMBER (a sign of size)" if t["gap unresolved"] else
           "still resolved against HypEMBER at half its long size or more (as not size requires)" if t["gap kept"]
           else "resolved against HypEMBER but at less than half its long size (not size requires half or more)")
    (hl, hw), (sl, sw), (yl, yw) = d["hypember"], d["sunrise"], d["hyperl"]
    times = f"{hw / sw:.2f}x " if sw > 0 else ""
    deg = ("within 1.5x (a sign of size)" if t["degradation close"] else
           "2x or more (as not size requires)" if t["degradation far"] else
           "above 1.5x and below 2x (neither outcome's threshold)")
    hyperl = ("the same way as HypEMBER's (as not size requires)" if t["hyperl moves with"] else
              "the other way from HypEMBER's (not size requires the same way)")
    head = {"size matters": "**Size matters**", "not size": "**Not size**",
            "inconclusive": "**Inconclusive**"}[rule["outcome"]]
    why = (f", because the guard fails ({guard}: {'it' if len(fails) == 1 else 'they'} may be undertrained), so "
           "the size tests do not decide" if fails else "")
    return (f"{head}{why}. {h} minus {s_} at 30-40 % measurement is {g['wide'].text()} wide against "
            f"{g['long'].text()} long: {gap}. From 0 to {pct([WIDE_NOISE])}, {h} degrades by {100 * hw:+.0f} %, "
            f"{times}{s_}'s {100 * sw:+.0f} % (long {100 * hl:+.0f} % and {100 * sl:+.0f} %): {deg}. "
            f"HypeRL degrades by {100 * yw:+.0f} % (long {100 * yl:+.0f} %), moving {hyperl}.\n")


def width_shift(long: Run, wide: Run) -> str:
    """Each agent wide minus long, on the same episodes and noise draws: what the width bought;
    HypEMBER's mean action too, beside its headline UA selection (the one the rule judges)."""
    rows = [(wide.name(a), a, None) for a in WIDE_AGENTS]
    rows.insert(1, (f"{label('hypember')} (mean)", "hypember", "mean"))
    levels = (wide.zero, [WIDE_NOISE], wide.high)
    cells = [[shown] + [Comparison.of("", wide.ret("ks", a, lv, selection=sel),
                                      long.ret("ks", a, lv, selection=sel)).text() for lv in levels]
             for shown, a, sel in rows]
    return table(["wide minus long, KS measurement", *(pct(lv) for lv in levels)], cells)


def width_missing() -> str:
    """What the width step's blocks say while long's or wide's cubes are not committed."""
    return "; ".join(f"no `{s}` cubes are committed ({layout.evidence_dir(s)}/cubes)"
                     for s in ("long", "wide") if not run(s).present) + ".\n"


def width_answer() -> str:
    """The width step's outcome and what the width changed, agent by agent (docs/studies.md's answer)."""
    rule = committed_width_rule()
    if not rule:
        return width_missing()
    return width_sentence(rule) + "\n" + width_shift(run("long"), run("wide"))


def width_step() -> str:
    """REPRODUCTION.md's width-step section: the rule's outcome in one sentence, and its numbers."""
    rule = committed_width_rule()
    if not rule:
        return width_missing()
    d = rule["degradation"]
    rows = [[rule["names"][a], num(rule["guard"][a][0]), num(rule["guard"][a][1]),
             "no" if a in rule["undertrained"] else "yes",
             f"{100 * d[a][0]:+.0f} %", f"{100 * d[a][1]:+.0f} %"] for a in WIDE_AGENTS]
    return (width_sentence(rule) + "\n" + table(["agent", "wide, 0 %", "long's mean - 1 sd", "trained",
                                                 "degradation long", "degradation wide"], rows)
            + "\nEach agent wide minus long (return; above zero: the wider agent does better):\n\n"
            + width_shift(run("long"), run("wide"))
            + "\nEach claim on KS, long's agents against the width step's (the same episodes and noise draws):\n\n"
            + width_words())


# ----------------------------------------------------------------------------- a user's run
def claim_words(r: Run) -> dict:
    """Each claim's word on run `r`; "n/a" where the run lacks what the claim needs (a scenario,
    a level, an agent: a smoke run)."""
    words = {}
    for key, claim in CLAIMS.items():
        try:
            words[key] = claim(r).word
        except (KeyError, IndexError, ValueError):
            words[key] = "n/a"
    return words


def evaluation(r: Run) -> dict:
    """What makes two runs' sweep episodes the same episodes: their evaluation settings."""
    c = r.config
    return {"robustness": {k: c["robustness"][k] for k in ("seed", "episodes", "levels")},
            "envs": {e: hc.eval_env_kwargs(c, e) for e in c["envs"]}}


def compare(folder: Path, against: str | None = None) -> str:
    """A run of one's own (a results/<scale> folder) beside the committed run of its scale: each
    claim's word for both, and per agent and environment the 0 % return of the user's run minus the
    committed one's, paired episode by episode where the two evaluated the same episodes."""
    theirs = Run(f"yours ({folder})", Path(folder) / "cubes")
    if not theirs.present:
        raise SystemExit(f"no cubes in {folder}/cubes: run the pipeline first")
    scale = against or theirs.config["scale"]
    ours = run(scale)
    if not ours.present:
        raise SystemExit(f"no committed run of scale '{scale}' ({layout.evidence_dir(scale)}); "
                         "choose one with --against")
    out = [f"Yours: {folder} ({theirs.describe().split(': ', 1)[1]})",
           f"Committed: {layout.evidence_dir(scale)} ({ours.describe().split(': ', 1)[1]})\n"]
    words = claim_words(ours), claim_words(theirs)
    rows = [[c.claim, words[0][key], words[1][key],
             "" if "n/a" in (words[0][key], words[1][key]) else "same" if words[0][key] == words[1][key] else "differs"]
            for key, c in CLAIMS.items()]
    out.append(table(["claim", "committed", "yours", ""], rows))
    paired_ok = evaluation(ours) == evaluation(theirs)
    seeds = sorted(set(ours.rob["seed"].values) & set(theirs.rob["seed"].values))
    note = (f"paired episode by episode over seeds {', '.join(map(str, seeds))}" if paired_ok and seeds else
            "NOT paired: the two runs evaluated different episodes (robustness or evaluation settings "
            "differ), so only the means are shown")
    rows = []
    for env in [e for e in ENVS if e in theirs.rob["env"].values and e in ours.rob["env"].values]:
        for algo in [a for a in (*AGENTS, "zero", "classical") if a in theirs.rob["algo"].values
                     and a in ours.rob["algo"].values]:
            mine, committed = (x.ret(env, algo, x.zero) for x in (theirs, ours))
            row = [ENV_NAME[env], ours.name(algo), num(np.nanmean(committed)), num(np.nanmean(mine))]
            if paired_ok and seeds:
                def pick(x, r, algo=algo):
                    return x if is_reference(algo) else x[[list(r.rob["seed"].values).index(s) for s in seeds]]
                row.append(Comparison.of("", pick(mine, theirs), pick(committed, ours)).text())
            else:
                row.append(signed(np.nanmean(mine) - np.nanmean(committed)))
            rows.append(row)
    out.append(f"\nReturn at 0 % noise, yours minus committed ({note}):\n")
    out.append(table(["env", "agent", "committed", "yours", "yours - committed [95 % interval] k/N"], rows))
    return "\n".join(out)

