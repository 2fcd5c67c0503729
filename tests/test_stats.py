"""hypember.stats: the bootstrap intervals, robust summaries and off-scale detection of the figures."""
import numpy as np
import pytest
from scipy.stats import bootstrap

from hypember import stats


def test_interval_of_a_two_valued_episode_sample_is_its_range():
    # one seed, episodes {0, 1}: resampled means are 0, 0.5, 1 with chance 1/4, 1/2, 1/4, so the
    # 2.5 and 97.5 percentiles fall in the point masses at 0 and 1
    mean, low, high = stats.stratified_bootstrap([[0.0, 1.0]])
    assert (mean, low, high) == (0.5, 0.0, 1.0)


def test_seeds_are_resampled_not_only_episodes():
    # constant within each seed: an episode bootstrap alone would give a zero-width interval
    values = np.array([[0.0] * 5, [10.0] * 5])
    mean, low, high = stats.stratified_bootstrap(values)
    assert (mean, low, high) == (5.0, 0.0, 10.0)


def test_one_seed_reduces_to_the_episode_bootstrap():
    episodes = np.random.default_rng(1).normal(-100.0, 20.0, size=60)
    mean, low, high = stats.stratified_bootstrap(episodes[None, :], n_resamples=20000)
    ref = bootstrap((episodes,), np.mean, n_resamples=20000, method="percentile",
                    random_state=0).confidence_interval
    width = ref.high - ref.low
    assert mean == pytest.approx(episodes.mean())
    assert low == pytest.approx(ref.low, abs=0.05 * width)
    assert high == pytest.approx(ref.high, abs=0.05 * width)


def test_one_value_per_seed_is_the_seed_bootstrap_and_near_the_normal_interval():
    per_seed = np.random.default_rng(2).normal(0.0, 1.0, size=400)
    mean, low, high = stats.stratified_bootstrap(per_seed, n_resamples=20000)  # 1-D: one per seed
    half = 1.96 * per_seed.std(ddof=1) / np.sqrt(per_seed.size)
    assert low == pytest.approx(mean - half, abs=0.1 * half)
    assert high == pytest.approx(mean + half, abs=0.1 * half)


def test_missing_episodes_and_seeds_are_ignored_and_the_result_is_deterministic():
    values = np.array([[1.0, 2.0, np.nan], [np.nan] * 3, [3.0, np.nan, 5.0]])
    first = stats.stratified_bootstrap(values, random_state=3)
    assert first == stats.stratified_bootstrap(values, random_state=3)
    assert first[0] == pytest.approx(11 / 4)
    assert 1.0 <= first[1] < first[0] < first[2] <= 5.0
    assert np.isnan(stats.stratified_bootstrap([[np.nan]])).all()


def test_iqm_is_the_mean_of_the_middle_half():
    assert stats.iqm([100.0, 1, 2, 3, 4, 5, 6, -1000]) == pytest.approx((2 + 3 + 4 + 5) / 4)
    assert stats.iqm([[1.0, np.nan], [3.0, 2.0]]) == pytest.approx(2.0)  # n=3: nothing cut


def test_summary_has_robust_columns_that_a_failed_seed_does_not_move():
    values = np.vstack([np.full((3, 4), -100.0), np.full((1, 4), -1e5)])  # 1 of 4 seeds failed
    s = stats.summarise(values)
    assert s["mean"] == pytest.approx((12 * -100 - 4e5) / 16)
    assert s["median"] == -100.0 and s["iqm"] == -100.0  # the IQM cuts a quarter each side
    assert (s["seeds"], s["values"]) == (4, 16)
    assert s["ci_low"] < -1e4 < s["ci_high"]  # the failed seed is drawn in some resamples only


def test_a_failed_agent_is_off_scale_and_a_worse_one_or_a_reference_is_not():
    centres = [-98.0, -154.0, -110_000.0, -114.0, -160.0, -99.0]
    assert stats.off_scale(centres).tolist() == [False, False, True, False, False, False]
    # a reference far from the agents widens the scale: an agent within its reach stays
    assert not stats.off_scale([-98.0, -100.0, -105.0, -2500.0], anchors=[-3000.0]).any()
    assert stats.off_scale([-98.0, -100.0, -105.0, -2500.0])[-1]
    assert not stats.off_scale([-100.0, -100.0, -100.0, -100.0, -300.0]).any()  # worse, not failed
    assert not stats.off_scale([1.0, 1e6]).any()  # two curves: no fence, nothing flagged
