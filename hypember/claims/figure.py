"""A picture of every comparison the verdicts rest on: per claim and environment, each paired
difference with its 95 % interval, coloured by its word, beside the probability of improvement
over seeds (an rliable-style interval plot, drawn here: rliable pins a heavy statistics stack for a
few lines of matplotlib, and has no paired interval)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .claims import CLAIMS  # noqa: E402
from .paper import ENV_NAME  # noqa: E402
from .verdict import WORD  # noqa: E402

COLOURS = {"holds": "#1b7837", "against": "#c51b7d", "not resolved": "0.55"}
FAR = 3.0  # an interval end further out than this many times the spread of the means is cut


def limits(comparisons) -> tuple[float, float]:
    """An axis that holds every mean, zero and the intervals, but that one far interval end does
    not squash (it is cut and drawn as an arrow)."""
    means = np.array([c.mean for c in comparisons] + [0.0])
    span = max(np.ptp(means), 1e-9)
    lo = max(min(c.low for c in comparisons), means.min() - FAR * span)
    hi = min(max(c.high for c in comparisons), means.max() + FAR * span)
    pad = 0.05 * (hi - lo)
    return min(lo, 0.0) - pad, max(hi, 0.0) + pad


def panel(ax, comparisons) -> None:
    rows = comparisons[::-1]  # the first comparison on top
    lo, hi = limits(rows)
    for y, c in enumerate(rows):
        colour = COLOURS.get(c.word, "0.55")
        ax.plot([max(c.low, lo), min(c.high, hi)], [y, y], color=colour, lw=2.2, solid_capstyle="butt")
        ax.plot([c.mean], [y], "o", color=colour, ms=3.5)
        for end, edge, marker in ((c.low, lo, "<"), (c.high, hi, ">")):
            if (end < edge) if marker == "<" else (end > edge):
                ax.plot([edge], [y], marker, color=colour, ms=4)
        norm = f"  normalised {c.norm:.2f}" if np.isfinite(c.norm) else ""
        ax.annotate(f"{c.text().rsplit(' ', 1)[0]}  P(>) {c.poi:.2f}{norm}", (1.01, y),
                    xycoords=("axes fraction", "data"), va="center", fontsize=5.5, color="0.3")
    ax.axvline(0.0, color="black", lw=0.6)
    ax.set_xlim(lo, hi)
    ax.set_yticks(range(len(rows)), [c.what for c in rows], fontsize=6)
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.tick_params(axis="x", labelsize=6)
    ax.spines[["top", "right"]].set_visible(False)


def draw(results: dict, title: str):
    """The figure of one run's results ({claim key: Result}): a row per claim, a column per
    environment, each panel the claim's comparisons there."""
    shown = [(c, results[c.key]) for c in CLAIMS.values() if c.key in results and results[c.key].comparisons]
    if not shown:
        fig = plt.figure(figsize=(6, 1))
        fig.text(0.02, 0.5, f"{title}\nno claim of the paper can be tested on this run", fontsize=8, va="center")
        return fig
    envs = list(dict.fromkeys(c.env for _, r in shown for c in r.comparisons))
    finite = [c for _, r in shown for c in r.comparisons if np.isfinite([c.mean, c.low, c.high]).all()]
    per = [{e: [c for c in r.comparisons if c.env == e and c in finite] for e in envs} for _, r in shown]
    keep = [i for i, p in enumerate(per) if any(p.values())]  # a claim with nothing drawable (one seed) goes
    shown, per = [shown[i] for i in keep], [per[i] for i in keep]
    if not shown:
        return draw({}, title)
    heights = [max(len(v) for v in p.values()) + 1.8 for p in per]
    fig, axes = plt.subplots(len(shown), len(envs), figsize=(6.2 * len(envs), 0.19 * sum(heights) + 0.8),
                             gridspec_kw={"height_ratios": heights}, squeeze=False)
    for row, ((claim, result), p) in enumerate(zip(shown, per)):
        for col, env in enumerate(envs):
            ax = axes[row, col]
            if not p[env]:
                ax.axis("off")
                continue
            panel(ax, p[env])
            ax.set_title(f"{claim.title} ({WORD[result.word]}): {ENV_NAME.get(env, env)}", fontsize=7.5, loc="left")
    for col in range(len(envs)):
        axes[-1, col].set_xlabel("paired difference, the claim's way above zero", fontsize=6.5)
    fig.suptitle(title, fontsize=9, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.4 / fig.get_figheight()))  # room for the title's two lines
    return fig


def save_run(cubes, scale: str, path) -> None:
    """The figure of the run whose merged cubes are in folder `cubes`, written to `path` (a claim the
    run cannot test, a smoke run lacking a scenario or an agent, is left out)."""
    from pathlib import Path

    from hypember import atomic

    from .run import Run

    run = Run(scale, Path(cubes))
    results = {}
    for key, claim in CLAIMS.items():
        try:
            results[key] = claim(run)
        except (KeyError, IndexError, ValueError):
            continue
    fig = draw(results, f"{scale} ({run.seeds} seeds): every comparison behind the verdicts: mean [95 % "
                        "interval], P(>): probability of improvement over seeds\ngreen: resolved the claim's "
                        "way, magenta: against it, grey: unresolved")
    with atomic.write(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
