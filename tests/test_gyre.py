"""Double gyre: analytic flow and vorticity, environment contract, the paper's fixed case."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hypember  # noqa: F401  (registers the ids)
from hypember.envs import BatchView, make_vec
from hypember.envs.gyre import GyreVecEnv, velocity, vorticity


def gyre_env(**kwargs):
    """The single env that gym.make("hypember/DoubleGyre-v0") builds, unwrapped."""
    return gym.make("hypember/DoubleGyre-v0", **kwargs).unwrapped


FIXED = {"mu": (0.19, 0.85), "start": (0.55, 0.51), "target": (1.09, 0.13)}


def formula(x, y, t, beta, omega, A=0.1):
    """PROTOCOL section 2, written out again independently of the module."""
    a = beta * np.sin(omega * t)
    f = a * x * x + (1 - 2 * a) * x
    return (-np.pi * A * np.sin(np.pi * f) * np.cos(np.pi * y),
            np.pi * A * np.cos(np.pi * f) * np.sin(np.pi * y) * (2 * a * x + 1 - 2 * a))


@pytest.fixture
def points():
    rng = np.random.default_rng(0)
    n = 200
    return (rng.uniform(0, 2, n), rng.uniform(0, 1, n), rng.uniform(0, 80, n),
            rng.uniform(0.1, 0.4, n), rng.uniform(0.5, 2 * np.pi / 3, n))


def test_flow_divergence_free_and_vorticity_analytic(points):
    x, y, t, beta, omega = points
    h = 1e-5
    dvx_dx = (velocity(x + h, y, t, beta, omega)[0] - velocity(x - h, y, t, beta, omega)[0]) / (2 * h)
    dvy_dy = (velocity(x, y + h, t, beta, omega)[1] - velocity(x, y - h, t, beta, omega)[1]) / (2 * h)
    assert np.abs(dvx_dx + dvy_dy).max() < 1e-6
    dvy_dx = (velocity(x + h, y, t, beta, omega)[1] - velocity(x - h, y, t, beta, omega)[1]) / (2 * h)
    dvx_dy = (velocity(x, y + h, t, beta, omega)[0] - velocity(x, y - h, t, beta, omega)[0]) / (2 * h)
    assert np.abs(vorticity(x, y, t, beta, omega) - (dvy_dx - dvx_dy)).max() < 1e-6


@pytest.mark.parametrize("omega", [0.5, 0.6283185307179586, 1.3, 2.0943951023931953])
def test_env_flow_uses_true_time(omega):
    """Zero-action particle = forward Euler of the formula at t = k dt; zeta observed at the true time."""
    env = gyre_env()
    obs, _ = env.reset(seed=0, options={"mu": (0.3, omega), "start": (0.3, 0.4), "target": (1.9, 0.5)})
    x, y, t = 0.3, 0.4, 0.0
    for k in range(300):
        vx, vy = formula(x, y, t, 0.3, omega)
        x, y, t = x + 0.1 * vx, y + 0.1 * vy, (k + 1) * 0.1
        obs, _, terminated, _, _ = env.step(np.zeros(2, dtype=np.float32))
        assert not terminated
    np.testing.assert_allclose(env.unwrapped.state, [x, y, t], rtol=1e-12, atol=1e-12)
    h = 1e-6
    zeta = ((formula(x + h, y, t, 0.3, omega)[1] - formula(x - h, y, t, 0.3, omega)[1])
            - (formula(x, y + h, t, 0.3, omega)[0] - formula(x, y - h, t, 0.3, omega)[0])) / (2 * h)
    np.testing.assert_allclose(obs, [1.9 - x, 0.5 - y, zeta, 0.3, omega], rtol=1e-5, atol=1e-6)


def test_check_env_and_registration():
    env = gym.make("hypember/DoubleGyre-v0")
    assert isinstance(env.unwrapped, BatchView) and isinstance(env.unwrapped.vec, GyreVecEnv)
    assert env.spec.max_episode_steps is None  # the env truncates by itself
    check_env(env.unwrapped, skip_render_check=True)
    assert env.observation_space.shape == (5,) and env.action_space.shape == (2,)


def test_same_seed_same_episode_and_vec_view():
    env = gym.make("hypember/DoubleGyre-v0")
    runs = []
    for seed in (4, 4, 5):
        obs, info = env.reset(seed=seed)
        env.action_space.seed(seed)
        traj = [obs]
        for _ in range(20):
            traj.append(env.step(env.action_space.sample())[0])
        runs.append(np.array(traj))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    venv = make_vec("gyre", 1)
    np.testing.assert_array_equal(venv.reset(seed=4)[0][0], runs[0][0])
    venv = make_vec("gyre", 64)
    obs, info = venv.reset(seed=1)
    assert np.all((obs[:, 3] >= 0.1) & (obs[:, 3] <= 0.4) & (obs[:, 4] >= 0.5) & (obs[:, 4] <= 2 * np.pi / 3))
    assert info["mu"].shape == (64, 2) and venv.state.shape == (64, 3) and np.all(venv.state[:, 2] == 0)
    start = venv.state[:, :2]
    assert np.all((start[:, 0] >= 0.1) & (start[:, 0] <= 1.9) & (start[:, 1] >= 0.1) & (start[:, 1] <= 0.9))


def test_reward_termination_radius_and_freeze():
    venv = make_vec("gyre", 3)
    target = (1.0, 0.5)
    starts = np.array([[1.05, 0.5], [1.0, 0.57], [1.0, 0.58]])  # d^2 = 0.0025, 0.0049, 0.0064
    venv.reset(seed=0, options={"start": starts, "target": target, "mu": (0.2, 1.0)})
    a = np.array([[0.0, 0.0], [0.5, -0.5], [3.0, 0.0]])  # the last is clipped to (1, 0)
    _, reward, terminated, truncated, info = venv.step(a)
    np.testing.assert_allclose(reward, -(np.array([0.0025, 0.0049, 0.0064]) + 0.4 * np.array([0, 0.5, 1.0])))
    np.testing.assert_array_equal(terminated, [True, True, False])
    assert not truncated.any() and info["distance"].shape == (3,)
    frozen = venv.state[:2]
    _, reward, terminated, _, _ = venv.step(np.ones((3, 2)))
    np.testing.assert_array_equal(venv.state[:2], frozen)
    assert np.all(reward[:2] == 0) and terminated[:2].all()


def test_step_limit_truncates_at_801():
    venv = make_vec("gyre", 16)
    venv.reset(seed=2)
    for k in range(1, 802):
        _, _, terminated, truncated, _ = venv.step(np.zeros((16, 2)))
        assert not truncated.any() if k < 801 else np.array_equal(truncated, ~terminated)
    assert truncated.sum() >= 8 and np.allclose(venv.state[truncated, 2], 80.1)


def test_fixed_case_straight_line_controller():
    env = gym.make("hypember/DoubleGyre-v0")
    obs, info = env.reset(seed=0, options=FIXED)
    total, steps, done = 0.0, 0, False
    while not done:
        d = obs[:2].astype(float)
        obs, reward, terminated, truncated, info = env.step((d / np.linalg.norm(d)).astype(np.float32))
        total, steps, done = total + reward, steps + 1, terminated or truncated
    assert terminated and abs(total - (-12.6)) < 0.15 and abs(steps - 24) <= 1
    np.testing.assert_allclose(info["mu"], FIXED["mu"])


@pytest.mark.parametrize("kwargs, name", [
    ({"dt": -0.1}, "dt"), ({"max_speed": 0.0}, "max_speed"), ({"max_steps": 0}, "max_steps"),
    ({"beta_range": (0.4, 0.1)}, "beta_range"), ({"target_radius_sq": 0.0}, "target_radius_sq"),
])
def test_bad_constructor_arguments(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gyre_env(**kwargs)


def test_bad_options_and_actions():
    env = gyre_env()
    with pytest.raises(ValueError, match=r"target.*\(0.1, 1.9\) x \(0.1, 0.9\)"):
        env.reset(seed=0, options={"target": (1.0, 1.5)})
    with pytest.raises(ValueError, match="mu"):
        env.reset(seed=0, options={"mu": (0.19, 3.0)})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action.shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.inf, 0.0]))
