"""Kuramoto-Sivashinsky solver and environment: numerics against independent references, env contract."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hypember  # noqa: F401  (registers the ids)
from hypember.envs import BatchView, make_vec
from hypember.envs.ks import KSSolver, KSVecEnv


def ks_env(**kwargs):
    """The single env that gym.make("hypember/KS-v0") builds, unwrapped."""
    return gym.make("hypember/KS-v0", **kwargs).unwrapped


L, N = 22.0, 64
FEEDBACK_GAIN = 1.2  # a_i = -k sensor_i; PROTOCOL: about -25 to -50 per episode at mu = 0


# --------------------------------------------------------------------------- independent reference
def etdrk4(u0, forcing, t_end, h):
    """Kassam & Trefethen (2005) ETDRK4 for y_t = -y y_x - y_xx - y_xxxx + forcing on the same grid.

    Written from the equation, sharing no code with the solver; same 2/3 dealiasing, Nyquist zero.
    """
    k = 2 * np.pi / L * np.fft.rfftfreq(N, 1.0 / N)
    lin = k**2 - k**4
    E, E2 = np.exp(h * lin), np.exp(h * lin / 2)
    r = np.exp(1j * np.pi * (np.arange(1, 33) - 0.5) / 32)  # contour points
    LR = h * lin[:, None] + r[None, :]
    Q = h * np.real(np.mean((np.exp(LR / 2) - 1) / LR, axis=1))
    f1 = h * np.real(np.mean((-4 - LR + np.exp(LR) * (4 - 3 * LR + LR**2)) / LR**3, axis=1))
    f2 = h * np.real(np.mean((2 + LR + np.exp(LR) * (-2 + LR)) / LR**3, axis=1))
    f3 = h * np.real(np.mean((-4 - 3 * LR - LR**2 + np.exp(LR) * (4 - LR)) / LR**3, axis=1))
    g = -0.5j * k * (np.arange(k.size) < N / 3)
    fh = np.fft.rfft(forcing)
    fh[-1] = 0.0

    def nl(vh):
        return g * np.fft.rfft(np.fft.irfft(vh, n=N) ** 2) + fh

    v = np.fft.rfft(u0)
    v[-1] = 0.0
    for _ in range(round(t_end / h)):
        Nv = nl(v)
        a = E2 * v + Q * Nv
        Na = nl(a)
        b = E2 * v + Q * Na
        Nb = nl(b)
        c = E2 * a + Q * (2 * Nb - Nv)
        Nc = nl(c)
        v = E * v + Nv * f1 + 2 * (Na + Nb) * f2 + Nc * f3
    return np.fft.irfft(v, n=N)


def paper_ic(rng):
    u = np.zeros(N)
    u[4:44] = 0.5
    return u + rng.uniform(0, 0.1, N)


# --------------------------------------------------------------------------- numerics
def test_cnab2_matches_etdrk4_reference():
    x = np.arange(N) * L / N
    u0 = etdrk4(paper_ic(np.random.default_rng(0)), 0.0 * x, 100.0, 0.02)  # a state on the attractor
    env = make_vec("ks", 1)
    a = np.array([0.5, -0.3, 0.2, 0.0, -0.6, 0.4, 0.1, -0.2])
    mu = 0.1
    forcing = a @ env.kernels - mu * np.cos(4 * np.pi * x / L)
    ref = etdrk4(u0, forcing, 10.0, 0.002)
    solver = KSSolver(L, N, 0.1, 15)
    y = solver.advance(u0[None], solver.forcing_term(forcing[None]), calls=100)[0]
    assert np.linalg.norm(y - ref) / np.linalg.norm(ref) < 2e-3


def test_spatial_mean_conserved_unforced_and_shifted_exactly_by_forcing():
    solver = KSSolver(L, N, 0.1, 15)
    y0 = np.stack([paper_ic(np.random.default_rng(s)) for s in range(3)])
    y = solver.advance(y0, 0.0, calls=1000)
    assert np.abs(y.mean(axis=1) - y0.mean(axis=1)).max() < 1e-10
    forcing = np.random.default_rng(1).normal(size=(3, N))
    y2 = solver.advance(y, solver.forcing_term(forcing), calls=7)
    np.testing.assert_allclose(y2.mean(axis=1) - y.mean(axis=1), 0.7 * forcing.mean(axis=1), atol=1e-10)


def test_unforced_attractor_lyapunov_exponent_and_energy():
    """Benettin's method on a batch of trajectories; energy from the same (unperturbed) trajectories."""
    n, delta, horizon = 24, 1e-7, 500
    solver = KSSolver(L, N, 0.1, 15)
    rng = np.random.default_rng(2)
    y = solver.advance(rng.normal(0, 0.5, (n, N)), 0.0, calls=1000)
    y -= y.mean(axis=1, keepdims=True)  # the zero-mean attractor (the mean only advects)
    dy = rng.normal(size=(n, N))
    dy *= delta / np.linalg.norm(dy, axis=1, keepdims=True)
    log_growth, energy = np.zeros(n), []
    for _ in range(horizon):
        both = solver.advance(np.concatenate([y, y + dy]), 0.0, calls=10)
        y, dy = both[:n], both[n:] - both[:n]
        growth = np.linalg.norm(dy, axis=1) / delta
        log_growth += np.log(growth)
        dy /= growth[:, None]
        energy.append(np.mean(y**2))
    lyapunov = log_growth.mean() / horizon
    assert 0.040 <= lyapunov <= 0.056
    assert abs(np.mean(energy) / 1.39 - 1) < 0.15


# --------------------------------------------------------------------------- environment
def test_check_env_and_registration():
    env = gym.make("hypember/KS-v0")
    assert isinstance(env.unwrapped, BatchView) and isinstance(env.unwrapped.vec, KSVecEnv)
    assert env.spec.max_episode_steps is None  # the env truncates by itself
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (9,) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (8,) and env.action_space.dtype == np.float32


def rollout(env, seed, steps, options=None):
    obs, info = env.reset(seed=seed, options=options)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out += [obs, [reward]]
    return np.concatenate([np.ravel(o) for o in out])


def test_same_seed_same_episode_and_single_is_vec_view():
    env = gym.make("hypember/KS-v0", burn_in=10.0)
    a, b = rollout(env, 7, 5), rollout(env, 7, 5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, rollout(env, 8, 5))
    venv = make_vec("ks", 1, burn_in=10.0)
    obs_v, _ = venv.reset(seed=7)
    obs_s, info = env.reset(seed=7)
    np.testing.assert_array_equal(obs_v[0], obs_s)
    assert isinstance(info["mu"], float) and env.unwrapped.state.shape == (N,)


def test_vec_same_seed_same_episodes_and_options_pin():
    venv = make_vec("ks", 4, burn_in=1.0, mu_sampling="uniform")
    obs1, info1 = venv.reset(seed=3)
    obs2, info2 = venv.reset(seed=3)
    np.testing.assert_array_equal(obs1, obs2)
    assert np.all(np.abs(info1["mu"]) <= 0.25) and len(set(info1["mu"])) == 4
    u0 = np.zeros((4, N))
    u0[:, 10] = 1.0
    obs3, info3 = venv.reset(seed=3, options={"mu": np.full(4, 0.175), "u0": u0})
    np.testing.assert_array_equal(info3["mu"], 0.175)
    np.testing.assert_allclose(obs3[:, 8], 0.175, rtol=1e-6)
    direct = venv.solver.advance_stable(u0, 0.175 * venv.mu_shape, calls=10)
    np.testing.assert_array_equal(venv.state, direct)  # u0 starts the burn-in
    grid = make_vec("ks", 200, burn_in=0.0)
    _, info = grid.reset(seed=0)
    np.testing.assert_allclose(np.unique(info["mu"]), np.linspace(-0.225, 0.225, 19), atol=1e-12)


def test_action_changes_next_state():
    venv = make_vec("ks", 2, burn_in=20.0)
    venv.reset(seed=1, options={"mu": 0.0})
    actions = np.zeros((2, 8))
    actions[1, 3] = 1.0
    venv.step(actions)
    diff = venv.state[1] - venv.state[0]
    assert np.abs(diff).max() > 1e-2


def test_reward_definition_and_truncation():
    venv = make_vec("ks", 2, burn_in=5.0, max_steps=3)
    venv.reset(seed=0)
    y = venv.state
    a = np.array([[0.5] * 8, [-2.0] * 8])  # the second is clipped to -1
    _, reward, terminated, truncated, _ = venv.step(a)
    np.testing.assert_allclose(reward, -np.mean(y**2, axis=1) - 0.1 * np.array([0.25, 1.0]))
    for _ in range(2):
        _, _, terminated, truncated, _ = venv.step(np.zeros((2, 8)))
    assert truncated.all() and not terminated.any()
    frozen = venv.state
    _, reward, _, truncated, _ = venv.step(np.ones((2, 8)))
    assert truncated.all() and np.all(reward == 0) and np.array_equal(venv.state, frozen)


def test_episode_returns_match_protocol_ranges():
    """Zero action at mu = 0 and 0.2, proportional feedback at mu = 0, full 999-step episodes."""
    mu = np.array([0.0, 0.0, 0.2, 0.2] + [0.0] * 16)
    gain = np.array([0.0] * 4 + [FEEDBACK_GAIN] * 16)
    venv = make_vec("ks", mu.size)
    obs, _ = venv.reset(seed=0, options={"mu": mu})
    total = np.zeros(mu.size)
    for _ in range(999):
        obs, reward, _, truncated, _ = venv.step(-gain[:, None] * obs[:, :8])
        total += reward
    assert truncated.all()
    assert np.all((-1900 < total[:2]) & (total[:2] < -1250)), total  # about -1560
    assert np.all((-2900 < total[2:4]) & (total[2:4] < -2450)), total  # about -2660
    assert np.all((-120 < total[4:]) & (total[4:] < -10)) and -50 <= total[4:].mean() <= -25, total


def test_one_signed_actuation_drifts_the_mean_exactly_and_stays_finite():
    """All actuators at +1 (or -1) raise the mean by 0.25 per time unit without bound; at |y| ~ 25
    the fixed 15 substeps break the advection's stability limit, the refined substeps do not."""
    venv = make_vec("ks", 2)
    obs, _ = venv.reset(seed=0, options={"mu": np.array([0.0, 0.2])})
    start = venv.state.mean(axis=1)
    sign = np.array([[1.0], [-1.0]])
    for _ in range(999):
        obs, reward, _, _, _ = venv.step(np.repeat(sign, 8, axis=1))
    drift = 999 * venv.frameskip * 0.1 * venv.kernels.sum(axis=0).mean()
    np.testing.assert_allclose(venv.state.mean(axis=1) - start, sign[:, 0] * drift, rtol=1e-9)
    assert drift > 45 and np.isfinite(venv.state).all()
    fixed = make_vec("ks", 1, max_courant=np.inf)
    fixed.reset(seed=0, options={"mu": np.array([0.0])})
    with np.errstate(all="ignore"), pytest.raises(FloatingPointError):
        for _ in range(999):
            fixed.step(np.ones((1, 8)))


def test_refined_substeps_are_accurate_and_per_env():
    """Far from the attractor (mean 20, reward about -400 a step) the refinement is for stability:
    the fluctuations stay within 10 % of a uniformly 8x finer solution over 2 time units (the mean
    is exact), and a row's result does not depend on the other rows of the batch."""
    rng = np.random.default_rng(0)
    y = 20.0 + rng.normal(0, 1.0, (1, N))
    forcing = np.full((1, N), 0.1)
    coarse = KSSolver(L, N, 0.1, 15)
    assert coarse.courant(y)[0] > coarse.max_courant
    fine = KSSolver(L, N, 0.1, 120, max_courant=np.inf)
    ref = fine.advance(y, fine.forcing_term(forcing), calls=20)
    got = coarse.advance_stable(y, forcing, calls=20)
    assert np.linalg.norm(got - ref) / np.linalg.norm(ref - ref.mean()) < 0.1
    calm = rng.normal(0, 1.0, (1, N))
    both = coarse.advance_stable(np.concatenate([calm, y]), np.concatenate([forcing, forcing]), 20)
    np.testing.assert_allclose(both[0], coarse.advance_stable(calm, forcing, 20)[0], atol=1e-12)
    np.testing.assert_allclose(both[1], got[0], atol=1e-12)  # equal up to BLAS round-off


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, name", [
    ({"dt": 0.0}, "dt"), ({"substeps": 0}, "substeps"), ({"burn_in": 0.05}, "burn_in"),
    ({"mu_sampling": "gauss"}, "mu_sampling"), ({"mu_range": (0.3, 0.1)}, "mu_range"),
    ({"mu_grid": (-0.5, 0.5, 0.1)}, "mu_grid"), ({"ic_indices": (40, 4)}, "ic_indices"),
    ({"n_grid": 63}, "n_grid"), ({"actuator_width": -1.0}, "actuator_width"),
    ({"max_courant": 0.0}, "max_courant"),
])
def test_bad_constructor_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ks_env(**kwargs)


def test_bad_options_and_actions():
    env = ks_env(burn_in=0.0)
    with pytest.raises(ValueError, match=r"mu.*\[-0.25, 0.25\]"):
        env.reset(seed=0, options={"mu": 0.3})
    with pytest.raises(ValueError, match="u0"):
        env.reset(seed=0, options={"u0": np.zeros(10)})
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options={"nu": 1.0})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action.shape"):
        env.step(np.zeros(7))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(8, np.nan))
    venv = make_vec("ks", 3, burn_in=0.0)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="actions.shape"):
        venv.step(np.zeros((2, 8)))


def test_nonfinite_state_fails_loudly():
    env = ks_env(burn_in=0.0)
    with np.errstate(all="ignore"), pytest.raises(FloatingPointError, match=r"step 1.*mu=0.1.*seed=5"):
        env.reset(seed=5, options={"mu": 0.1, "u0": 1e100 * np.cos(np.arange(N))})
        env.step(np.zeros(8))
