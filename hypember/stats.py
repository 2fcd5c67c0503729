"""Interval estimates and robust summaries of returns over seeds x evaluation episodes (numpy only).

The intervals are percentile intervals of a stratified (two-stage) bootstrap, in the spirit of
rliable (Agarwal et al. 2021): each resample draws the seeds with replacement and then, within each
drawn seed, that seed's episodes with replacement, so the interval carries both the spread between
training runs and the spread between evaluation episodes. With one seed it is the ordinary episode
bootstrap; with one value per seed (an evaluation curve's point) the seed bootstrap.

A difference between two agents or selections is taken episode by episode first (`paired`): the
sweeps give every agent, selection and level the same episodes and noise draws, so each (seed, episode)
cell compares the two on one episode. With few seeds a percentile interval's seed level
spans at most the seeds' own range; `paired` adds a sign count over seeds (how many seeds' own
mean difference is above zero), and `sign_test` the chance of so many agreeing under no effect.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.stats import trim_mean

CONFIDENCE = 0.95
RESAMPLES = 2000


def _valid_seeds(values) -> tuple[np.ndarray, np.ndarray]:
    """(seed, episode) values with each seed's finite episodes moved to the front, seeds without
    any dropped; and each seed's count of finite episodes."""
    x = np.asarray(values, dtype=float)
    if x.ndim == 1:
        x = x[:, None]  # one value per seed
    if x.ndim != 2:
        raise ValueError(f"values must be (seed, episode), got shape {x.shape}")
    finite = np.isfinite(x)
    x, finite = x[finite.any(axis=1)], finite[finite.any(axis=1)]
    order = np.argsort(~finite, axis=1, kind="stable")  # finite first, in their order
    return np.take_along_axis(x, order, axis=1), finite.sum(axis=1)


def stratified_bootstrap(values, confidence: float = CONFIDENCE, n_resamples: int = RESAMPLES,
                         random_state: int = 0) -> tuple[float, float, float]:
    """Mean over seeds x episodes and its percentile bootstrap interval.

    `values` is (seed, episode), NaN where a seed has no such episode (a 1-D array is one value
    per seed). Each of `n_resamples` resamples draws as many seeds as there are, with replacement,
    and for each drawn seed as many of its episodes as it has, with replacement; the statistic is
    the mean of all drawn values. The interval is the (1 - confidence) / 2 and (1 + confidence) / 2
    percentiles of the resampled means: a `confidence` interval for the mean return of a fresh
    training run evaluated on fresh episodes, under the bootstrap's assumptions (with 3 seeds it
    is wide, and still too narrow). Deterministic for a given `random_state`.
    Returns (mean, low, high); all NaN without a finite value.
    """
    x, counts = _valid_seeds(values)
    if not counts.size:
        return (np.nan,) * 3
    mean = float(x[np.arange(x.shape[1]) < counts[:, None]].mean())
    rng = np.random.default_rng(random_state)
    seeds = rng.integers(0, len(counts), size=(n_resamples, len(counts)))
    n = counts[seeds][..., None]                                    # (B, S, 1) episodes per drawn seed
    episodes = (rng.random((*seeds.shape, x.shape[1])) * n).astype(int)  # uniform in [0, n)
    drawn = np.arange(x.shape[1]) < n                                # only n draws of a seed count
    means = np.where(drawn, x[seeds[..., None], episodes], 0.0).sum((1, 2)) / drawn.sum((1, 2))
    tail = 50 * (1 - confidence)
    low, high = np.percentile(means, [tail, 100 - tail])
    return mean, float(low), float(high)


def iqm(values) -> float:
    """Interquartile mean of the finite values (all seeds and episodes pooled): the mean of the
    middle half, scipy's trim_mean with a quarter cut from each end (int(n / 4) values each side),
    as rliable's IQM. Robust to a failed seed, unlike the mean; NaN without a finite value."""
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    return float(trim_mean(x, 0.25)) if x.size else np.nan


def summarise(values, **bootstrap) -> dict:
    """The table columns of a (seed, episode) array: mean with its stratified bootstrap interval
    (ci_low, ci_high), std, median and IQM over the pooled seeds x episodes, and the counts."""
    x, counts = _valid_seeds(values)
    pooled = x[np.arange(x.shape[1]) < counts[:, None]] if counts.size else np.array([])
    mean, low, high = stratified_bootstrap(values, **bootstrap)
    return {"mean": mean, "ci_low": low, "ci_high": high,
            "std": float(pooled.std()) if pooled.size else np.nan,
            "median": float(np.median(pooled)) if pooled.size else np.nan, "iqm": iqm(pooled),
            "seeds": int(counts.size), "values": int(pooled.size)}


def off_scale(centres, anchors=(), k: float = 5.0, relative_floor: float = 0.5) -> np.ndarray:
    """Which of `centres` (one typical value per curve, e.g. the median of an agent's mean curve)
    would flatten a shared axis: those further than k s from the median of the centres, the range
    widened to cover the `anchors` (the reference controllers, always on scale). The spread s is the
    scaled median absolute deviation of the centres (1.4826 MAD, the std for normal data), at least
    `relative_floor` x |their median|, so that a tight cluster of good agents does not throw out a
    merely worse one (three times worse stays); median and MAD ignore up to half the curves
    failing. Returns a boolean array; with fewer than 3 finite centres nothing is off scale."""
    c = np.asarray(centres, dtype=float)
    finite = c[np.isfinite(c)]
    if finite.size < 3:
        return np.zeros(c.shape, dtype=bool)
    median = np.median(finite)
    spread = max(1.4826 * np.median(np.abs(finite - median)), relative_floor * abs(median))
    low, high = median - k * spread, median + k * spread
    anchors = np.asarray(anchors, dtype=float)
    anchors = anchors[np.isfinite(anchors)]
    if anchors.size:
        low, high = min(low, anchors.min()), max(high, anchors.max())
    return np.isfinite(c) & ((c < low) | (c > high))


def paired(a, b, **bootstrap) -> dict:
    """The difference a - b of two (seed, episode) arrays, episode by episode (b may have one seed:
    a reference controller's, the same at every seed), with its stratified bootstrap interval.

    Returns mean, low, high; `resolved` (the interval excludes zero); `above` (the seeds whose own
    mean difference is above zero) of `seeds`. NaN cells (episodes a run lacks) are left out.
    """
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if d.ndim == 1:
        d = d[:, None]
    mean, low, high = stratified_bootstrap(d, **bootstrap)
    with np.errstate(invalid="ignore"):
        per_seed = np.array([np.nanmean(row) if np.isfinite(row).any() else np.nan for row in d])
    per_seed = per_seed[np.isfinite(per_seed)]
    return {"mean": mean, "low": low, "high": high, "resolved": bool(low > 0 or high < 0),
            "above": int((per_seed > 0).sum()), "seeds": int(per_seed.size)}


def probability_of_improvement(a, b) -> float:
    """P(X > Y) for two (seed, episode) arrays (b may be one seed or a number): over every pair of
    seed means, the share where a's is above b's, ties counting half (rliable's definition,
    Agarwal et al. 2021: the Mann-Whitney U statistic over n_a n_b)."""
    def seed_means(x):
        x = np.atleast_2d(np.asarray(x, dtype=float))
        with np.errstate(invalid="ignore"):
            m = np.array([np.nanmean(row) if np.isfinite(row).any() else np.nan for row in x])
        return m[np.isfinite(m)]
    x, y = seed_means(a), seed_means(b)
    if not (x.size and y.size):
        return np.nan
    greater = (x[:, None] > y[None, :]).mean()
    ties = (x[:, None] == y[None, :]).mean()
    return float(greater + 0.5 * ties)


def sign_test(k: int, n: int) -> float:
    """Two-sided sign test: the chance that at least max(k, n - k) of n seeds agree in sign when
    each is equally likely above or below zero (n = 3, all agreeing: 0.25; n = 5: 0.0625)."""
    if n == 0:
        return np.nan
    m = max(k, n - k)
    tail = sum(math.comb(n, i) for i in range(m, n + 1)) / 2 ** n
    return min(1.0, 2 * tail)
