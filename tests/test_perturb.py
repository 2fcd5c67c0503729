"""Evaluation scenarios: noise statistics, what each effect may change, level 0, streams."""

import gymnasium as gym
import numpy as np
import pytest

import hypember  # noqa: F401  (registers the ids)
from hypember.envs import make_vec
from hypember.envs.perturb import SCENARIOS, perturb, scenario_levels

N_KS, N_GYRE, STEPS = 32, 256, 10


def twins(name, n, seed=0, **levels):
    """A perturbed and a clean copy of the same batched episodes."""
    kwargs = {"burn_in": 5.0} if name == "ks" else {}
    return perturb(make_vec(name, n, **kwargs), seed=seed, **levels), make_vec(name, n, **kwargs)


def run(env, actions, seed=0):
    out = [env.reset(seed=seed)[0]]
    for a in actions:
        obs, reward, *_ = env.step(a)
        out.append(obs)
    return np.array(out), reward


def actions_for(env, steps=STEPS):
    rng = np.random.default_rng(9)
    return rng.uniform(-1, 1, (steps, env.num_envs, env.single_action_space.shape[0]))


def test_scenarios_and_levels():
    assert SCENARIOS == ("measurement", "misspecification", "combined")
    assert [scenario_levels(s, 0.2) for s in SCENARIOS] == [(0.2, 0.0), (0.0, 0.2), (0.2, 0.2)]
    with pytest.raises(ValueError, match="scenario"):
        scenario_levels("both", 0.1)
    with pytest.raises(ValueError, match="measurement"):
        perturb(make_vec("gyre", 2), measurement=-0.1)
    with pytest.raises(ValueError, match="misspecification"):
        perturb(make_vec("gyre", 2), misspecification=1.5)


@pytest.mark.parametrize("name", ["ks", "gyre"])
def test_level_zero_changes_nothing(name):
    noisy, clean = twins(name, 8, measurement=0.0, misspecification=0.0)
    acts = actions_for(clean)
    np.testing.assert_array_equal(run(noisy, acts)[0], run(clean, acts)[0])
    np.testing.assert_array_equal(noisy.state, clean.state)


def test_ks_measurement_noise_std_and_nothing_else():
    p = 0.2
    noisy, clean = twins("ks", N_KS, measurement=p)
    acts = actions_for(clean)
    obs_n, _ = run(noisy, acts)
    obs_c, _ = run(clean, acts)
    np.testing.assert_array_equal(noisy.state, clean.state)  # the noise never reaches the physics
    np.testing.assert_array_equal(obs_n[..., 8], obs_c[..., 8])  # mu untouched
    sensors = obs_c[..., :8].astype(float)
    spread = sensors.max(axis=-1, keepdims=True) - sensors.min(axis=-1, keepdims=True)
    z = (obs_n[..., :8] - sensors) / (p * spread)
    assert abs(z.std() - 1) < 4 / np.sqrt(2 * z.size) + 1e-3 and abs(z.mean()) < 4 / np.sqrt(z.size)


def test_ks_misspecification_changes_only_observed_mu():
    p = 0.3
    noisy, clean = twins("ks", 256, misspecification=p)
    acts = actions_for(clean, 3)
    obs_n, _ = run(noisy, acts)
    obs_c, _ = run(clean, acts)
    np.testing.assert_array_equal(obs_n[..., :8], obs_c[..., :8])
    np.testing.assert_array_equal(noisy.state, clean.state)
    np.testing.assert_array_equal(noisy.mu, clean.mu)
    mu_seen = obs_n[..., 8]
    assert np.all(mu_seen == mu_seen[0])  # drawn once per episode
    mu = clean.mu
    z = (noisy.observed_mu - mu)[mu != 0] / (p * np.abs(mu[mu != 0]))
    assert abs(z.std() - 1) < 4 / np.sqrt(2 * z.size) and np.allclose(mu_seen[0], noisy.observed_mu, atol=1e-6)


def test_gyre_measurement_noise_std():
    p = 0.3
    noisy, clean = twins("gyre", N_GYRE, measurement=p)
    acts = actions_for(clean)
    obs_n, _ = run(noisy, acts)
    obs_c, _ = run(clean, acts)
    np.testing.assert_array_equal(noisy.state, clean.state)
    np.testing.assert_array_equal(obs_n[..., 3:], obs_c[..., 3:])
    z = (obs_n[..., :3] - obs_c[..., :3]) / (p * np.array([2.0, 1.0, np.pi**2 * 0.1]))
    n = z[..., 0].size
    assert np.all(np.abs(z.reshape(-1, 3).std(axis=0) - 1) < 4 / np.sqrt(2 * n) + 1e-4)


def test_gyre_misspecification_changes_only_physics():
    p = 0.4
    noisy, clean = twins("gyre", N_GYRE, misspecification=p)
    acts = actions_for(clean)
    obs_n, _ = run(noisy, acts)
    obs_c, _ = run(clean, acts)
    np.testing.assert_array_equal(obs_n[..., 3:], obs_c[..., 3:])  # nominal mu observed
    np.testing.assert_array_equal(noisy.mu, clean.mu)
    moved = np.abs(noisy.state - clean.state)[:, :2].max(axis=1)
    assert np.mean(moved > 1e-6) > 0.9  # the flow itself was perturbed
    # the per-step physics values: nominal + N(0, (p * [0.45, 2 pi / 3])^2), clamped at 1e-3
    def physics_mu(env):  # the hook the scenario calls before every step, with the scenario's draws
        env.core.misspecify_step(env.misspecification, env._mis_normal)
        return env.core.physics_mu

    draws = np.array([physics_mu(noisy) for _ in range(20)])
    assert draws.min() == 1e-3  # p = 0.4 does reach the clamp
    small = perturb(make_vec("gyre", N_GYRE), misspecification=0.05, seed=1)  # never clamped
    small.reset(seed=0)
    draws = np.array([physics_mu(small) for _ in range(20)]).reshape(-1, 2)
    z = (draws - np.tile(small.mu, (20, 1))) / (0.05 * np.array([0.45, 2 * np.pi / 3]))
    assert np.all(np.abs(z.std(axis=0) - 1) < 4 / np.sqrt(2 * len(z)))


def test_combined_uses_independent_streams():
    """Combined = the measurement draws of 'measurement' plus the mu draws of 'misspecification'."""
    acts = actions_for(make_vec("ks", N_KS, burn_in=5.0))
    runs = {s: run(twins("ks", N_KS, seed=3, **dict(zip(("measurement", "misspecification"),
                                                          scenario_levels(s, 0.2))))[0], acts)[0]
            for s in SCENARIOS}
    np.testing.assert_array_equal(runs["combined"][..., :8], runs["measurement"][..., :8])
    np.testing.assert_array_equal(runs["combined"][..., 8], runs["misspecification"][..., 8])
    other_seed = run(twins("ks", N_KS, seed=4, measurement=0.2)[0], acts)[0]
    assert not np.array_equal(other_seed, runs["measurement"])


@pytest.mark.parametrize("env_id, shape", [("hypember/KS-v0", (9,)), ("hypember/DoubleGyre-v0", (5,))])
def test_single_env_wrapper(env_id, shape):
    kwargs = {"burn_in": 5.0} if "KS" in env_id else {}
    env = perturb(gym.make(env_id, **kwargs), measurement=0.1, misspecification=0.1, seed=0)
    clean = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=1)
    obs_c, _ = clean.reset(seed=1)
    assert obs.shape == shape and obs.dtype == np.float32 and not np.array_equal(obs, obs_c)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == shape and isinstance(reward, float) and isinstance(terminated, bool)
    assert env.state.shape == clean.unwrapped.state.shape and np.shape(env.observed_mu) == np.shape(clean.unwrapped.mu)
