"""What the figure notebooks and the reproduction report share: display names, the paper's order,
the reference controllers' style, the training reward, curves with intervals on an axis that an
off-scale agent or a far reference does not set, each environment's fixed-case figures (through
its spec), the plot style and saving. Importing it needs neither torch nor an environment."""
from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hypember import registry, selections, stats
from hypember.envs import vec_class

REFERENCE_STYLES = {name: style for name, (_, style) in registry.REFERENCES.items()}
def load_cube(path):
    """A merged cube, read whole (xr.load_dataset: no file kept open), with the plugins of the run
    that made it imported, so that its agents have their registered names."""
    import json

    import xarray as xr

    ds = xr.load_dataset(path, engine="h5netcdf")
    registry.import_plugins(json.loads(ds.attrs.get("config", "{}")).get("plugins"))
    return ds


def env_label(name: str) -> str:
    """An environment's display name: its class's `label`, or the name if it is not registered."""
    try:
        return vec_class(name).label or name
    except ValueError:
        return name


def label(algo: str) -> str:
    """An agent's or reference controller's display name (a name the registry lacks is its own)."""
    algo = str(algo)
    if algo in registry.AGENTS:
        return registry.AGENTS[algo].label
    return registry.REFERENCES[algo][0] if algo in registry.REFERENCES else algo


def is_reference(algo: str) -> bool:
    return str(algo) in registry.REFERENCES


def split_references(names) -> tuple[list, list]:
    """(the agents in the paper's order, the reference controllers in REFERENCES' order)."""
    names = [str(n) for n in names]
    return in_order([n for n in names if not is_reference(n)]), [r for r in registry.REFERENCES if r in names]


def in_order(names, order=None) -> list:
    """`names` in `order` (default: the registry's agents, the paper's five first); names not in
    it (a condition, an unregistered name) after, as given."""
    names, order = [str(n) for n in names], tuple(registry.AGENTS) if order is None else order
    return [n for n in order if n in names] + [n for n in names if n not in order]


def algos(ds) -> list:
    """A cube's algorithms: the agents in the paper's order, then the reference controllers."""
    agents, references = split_references(ds["algo"].values)
    return agents + references


def agents(ds) -> list:
    """A cube's trained agents in the paper's order (no reference controllers)."""
    return split_references(ds["algo"].values)[0]


def references(ds) -> list:
    """A cube's reference controllers."""
    return split_references(ds["algo"].values)[1]


def shown_selections(algo: str, shown: dict) -> list:
    """The selections an agent is drawn with: mean, and its shown one (HypEMBER's UA) besides."""
    return list(dict.fromkeys([selections.MEAN, shown.get(algo, selections.MEAN)]))


def curve_name(algo: str, selection: str) -> str:
    return label(algo) + ("-UA" if selections.is_ua(selection) else "")


def one_evaluation(da):
    """A reference controller's values with its seed copies dropped: it does not train, so the
    cube broadcasts one evaluation over `seed`, and resampling the copies as seeds would narrow
    its interval."""
    if "seed" not in da.dims or da.sizes["seed"] < 2:
        return da
    first = da.isel(seed=[0])
    return first if bool((da.fillna(np.inf) == first.fillna(np.inf).values).all()) else da


def summary_along(da, dim: str):
    """stats.summarise at each point of `dim` of `da` (dims: dim, seed and optionally episode):
    a DataFrame indexed by the coordinate of `dim`, with mean, ci_low, ci_high, std, median, iqm."""
    import pandas as pd

    rest = [d for d in ("seed", "episode") if d in da.dims and d != dim]
    rows = [stats.summarise(da.isel({dim: i}).transpose(*rest).values) for i in range(da.sizes[dim])]
    return pd.DataFrame(rows, index=pd.Index(da[dim].values, name=dim))


def last_episodes(returns, last_fraction: float):
    """The last `last_fraction` of the episodes of `returns` (..., episode; episodes past the run's
    end dropped), rounded half up, at least one: what the training reward averages."""
    last = max(1, math.floor(last_fraction * returns.sizes["episode"] + 0.5))
    return returns.isel(episode=slice(-last, None))


def training_reward(returns, last_fraction: float):
    """Per-seed training reward (Tables 1, 3): the mean return of each seed's `last_episodes`.
    Returns (the rewards, dims of `returns` but episode; the episodes averaged)."""
    last = last_episodes(returns, last_fraction)
    return last.mean("episode"), last.sizes["episode"]


@dataclass
class Curve:
    """One line of a figure: its mean and optional interval band. A reference controller's curve
    is dashed, has no band, and sets the scale unless it lies far beyond the agents (axis_limits);
    without x it is a horizontal line."""
    name: str
    x: np.ndarray | None
    mean: np.ndarray
    low: np.ndarray | None = None
    high: np.ndarray | None = None
    reference: str | None = None

    @classmethod
    def of(cls, name, summary, x=None, reference=None) -> Curve:
        """From a summary_along table (x: its index unless given)."""
        x = np.asarray(summary.index if x is None else x, dtype=float)
        return cls(name, x, summary["mean"].to_numpy(), summary["ci_low"].to_numpy(),
                   summary["ci_high"].to_numpy(), reference)


def short(value: float) -> str:
    """-109839.0 -> '-110k': a value for a label."""
    for size, suffix in ((1e6, "M"), (1e3, "k")):
        if abs(value) >= size:
            return f"{value / size:.3g}{suffix}"
    return f"{value:.3g}"


def axis_limits(curves: list[Curve], band_room: float = 0.25, pad: float = 0.06,
                reference_room: float = 1.5, tail: float = 1.0):
    """(low, high, off): y-limits spanning the agents on scale and the references near them, and
    the names of the curves off it. An agent is off scale by stats.off_scale on the median of its
    mean curve. The agents' mean values set the span through their central range (_robust_range),
    widened by up to `band_room` of it to their extremes (an episode-wise curve's early spikes are
    cut at the axis, a curve over a few levels keeps all its points); their bands may widen it by
    as much again (a band beyond is cut: a failed seed inside an interval must not set the scale
    either). A reference widens the span to itself unless it lies more than `reference_room` times
    the agents' scale (their span, at least their median's size) beyond it: zero action on a
    robustness axis, three of the agents' spans below them, would squash them into a quarter of it. Only the last
    `tail` of each curve's points sets the scale (a learning curve's end, where agents are compared;
    its early points are cut at the axis and marked)."""
    curves = [_tail(c, tail) for c in curves]
    agents = [c for c in curves if c.reference is None]
    refs = [c for c in curves if c.reference is not None]
    centres = [_centre(c) for c in agents]
    near = refs
    while True:  # until every reference left is near the agents: a far one anchors nothing
        flags = stats.off_scale(centres, anchors=_finite([c.mean for c in near]))
        kept = [c for c, f in zip(agents, flags) if not f]
        means = _finite([c.mean for c in kept])
        if not means.size:
            break
        low, high = _robust_range(means, band_room)
        scale = reference_room * max(high - low, abs(np.median(means)), 1e-9)
        far = [c for c in near if not low - scale <= _centre(c) <= high + scale]
        if not far:
            break
        near = [c for c in near if c not in far]
    off = [c.name for c, f in zip(agents, flags) if f] + [c.name for c in refs if c not in near]
    ref_values = _finite([c.mean for c in near])
    if not means.size and not ref_values.size:
        return -1.0, 1.0, off
    if not means.size:
        low, high = ref_values.min(), ref_values.max()
    if ref_values.size:
        low, high = min(low, ref_values.min()), max(high, ref_values.max())
    span = high - low if high > low else max(abs(high), 1.0)
    bands = _finite([b for c in kept for b in (c.low, c.high) if b is not None])
    if bands.size:
        low = max(min(low, bands.min()), low - band_room * span)
        high = min(max(high, bands.max()), high + band_room * span)
    room = pad * (high - low if high > low else span)
    return low - room, high + room, off


def _tail(curve: Curve, tail: float) -> Curve:
    """The curve's last `tail` of points (at least one)."""
    if curve.x is None or tail >= 1.0:
        return curve
    keep = slice(len(curve.mean) - max(1, math.ceil(tail * len(curve.mean))), None)
    cut = (lambda a: None if a is None else np.asarray(a)[keep])
    return Curve(curve.name, curve.x[keep], curve.mean[keep], cut(curve.low), cut(curve.high),
                 curve.reference)


def _centre(curve: Curve) -> float:
    return float(np.nanmedian(curve.mean)) if np.isfinite(curve.mean).any() else np.nan


def _finite(arrays) -> np.ndarray:
    values = np.concatenate([np.ravel(a) for a in arrays] or [[]]).astype(float)
    return values[np.isfinite(values)]


def _robust_range(values, room: float, fence: float = 3.0) -> tuple[float, float]:
    """The agents' central range: Tukey's outer fences (`fence` interquartile ranges beyond the
    quartiles) clipped to the values' extremes, widened by up to `room` of it to them. A few
    catastrophic points (a seed that flew off the domain at two noise levels, a first evaluation
    of an untrained policy) lie beyond the fences whatever their number."""
    q1, q3 = np.quantile(values, [0.25, 0.75])
    iqr = q3 - q1 if q3 > q1 else max(abs(q3), 1.0) * 0.1
    low, high = max(values.min(), q1 - fence * iqr), min(values.max(), q3 + fence * iqr)
    span = high - low if high > low else max(abs(high), 1.0)
    return max(values.min(), low - room * span), min(values.max(), high + room * span)


def draw(ax, curves: list[Curve], colours: dict | None = None, marker: str | None = "o",
         legend_columns: int = 3, tail: float = 1.0) -> list[str]:
    """Draw `curves` on `ax` with axis_limits' scale: agents as lines with their band, references
    dashed. Where an agent's mean leaves the axis, triangles at the edge say so; an agent off scale
    has no band and its median in the legend ("off scale, median -110k"), a reference off scale its
    value ("zero action (off scale, -2.3k)"). `tail`: as axis_limits'. The legend goes below the
    axes, where it covers no curve. Returns the names of the curves off scale."""
    low, high, off = axis_limits(curves, tail=tail)
    colours = colours or {}
    for c in curves:
        if c.reference is not None:
            style = {**REFERENCE_STYLES.get(c.reference, {"color": "0.3", "ls": "--"}), "lw": 1.2}
            name = f"{c.name} (off scale, {short(_centre(c))})" if c.name in off else c.name
            if c.x is None:
                ax.axhline(float(np.ravel(c.mean)[0]), label=name, **style)
            else:
                ax.plot(c.x, c.mean, label=name, **style)
            continue
        name = f"{c.name} (off scale, median {short(np.nanmedian(c.mean))})" if c.name in off else c.name
        line, = ax.plot(c.x, c.mean, marker=marker, ms=3, label=name, color=colours.get(c.name))
        _mark_edges(ax, c.x, c.mean, low, high, line.get_color())
        if c.low is not None and c.name not in off:
            ax.fill_between(c.x, c.low, c.high, color=line.get_color(), alpha=0.12, lw=0)
    ax.set_ylim(low, high)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=legend_columns, fontsize=7,
              frameon=False)
    return off


def _mark_edges(ax, x, y, low, high, colour, most: int = 12) -> None:
    """Triangles at the axis edge (outside the clip) where a curve lies beyond it (at most `most`
    per edge, evenly spread)."""
    for beyond, edge, symbol in ((y < low, low, "v"), (y > high, high, "^")):
        where = np.flatnonzero(beyond)
        if not where.size:  # an empty unclipped line would still stretch the saved figure
            continue
        where = where[np.linspace(0, where.size - 1, min(most, where.size)).astype(int)]
        ax.plot(np.asarray(x)[where], np.full(len(where), edge), symbol, color=colour, ms=6,
                clip_on=False, zorder=5)


def plot_cases(spec, ds, case: dict, env_kwargs: dict, save) -> None:
    """Draw an environment's fixed-case figures from its case cube `ds` with the function that its
    spec (a BatchedEnv class) names in `case_plot` ('module:function'; "" draws nothing);
    `save(fig, name)` writes each of the spec's `case_figures`."""
    if not spec.case_plot:
        return
    module, _, function = spec.case_plot.partition(":")
    getattr(importlib.import_module(module), function)(ds, case, env_kwargs, save)


def palette(names) -> dict:
    """One colour per curve name. Agents' curves keep one colour in every figure and every run: each
    registered agent (and its UA curve, where UA is its headline) has its place in the registry's
    order. Other names (selections, conditions) take the colours in the order given."""
    import seaborn as sns

    names = [str(n) for n in names]
    fixed = [curve_name(a, s) for a, spec in registry.AGENTS.items()
             for s in [selections.MEAN] + ([selections.ua(1.0)] if spec.headline == "ua" else [])]
    order = (fixed if set(names) & set(fixed) else []) + [n for n in names if n not in fixed]
    return {n: c for n, c in zip(order, sns.color_palette("deep", len(order))) if n in names}


def set_style() -> None:
    """Seaborn's paper style; small inline previews (saved figures use `save`'s dpi)."""
    import matplotlib.pyplot as plt
    import seaborn as sns

    sns.set_theme(style="whitegrid", context="paper")
    plt.rcParams["figure.dpi"] = 60


def save(fig, folder: str | Path, name: str) -> Path:
    """Write `fig` to folder/name.png at 120 dpi, the folder created if needed."""
    path = Path(folder) / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    return path
