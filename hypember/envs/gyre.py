"""Particle navigation in the time-dependent double gyre (PROTOCOL section 2).

    v_x = -pi A sin(pi f) cos(pi y),  v_y = pi A cos(pi f) sin(pi y) f_x,
    f = a(t) x^2 + b(t) x,  a = beta sin(omega t),  b = 1 - 2 a,

evaluated at the true time t = step * dt (not a phase), forward Euler for the particle.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector.vector_env import AutoresetMode

from hypember.envs import BatchedEnv, CaseMap, check, check_kinds

OBS_SCALE_XY = (2.0, 1.0)  # domain extent in x and y: the scale of the [dx, dy] measurement noise
BETA_SCALE = 0.45  # scale of the beta misspecification noise (the code's beta span)
OMEGA_SCALE = 2.0 * np.pi / 3.0  # scale of the omega noise (top of the omega range)
PARAM_FLOOR = 1e-3  # perturbed beta and omega are clamped at or above this


def obs_scale(A: float) -> np.ndarray:
    """Noise scale of [dx, dy, zeta]: [2, 1, pi^2 A] (pi^2 A is the vorticity's magnitude)."""
    return np.array([*OBS_SCALE_XY, np.pi**2 * A])


def _f_terms(x, t, beta, omega):
    a = beta * np.sin(omega * t)
    return a, a * x**2 + (1.0 - 2.0 * a) * x, 2.0 * a * x + 1.0 - 2.0 * a


def velocity(x, y, t, beta, omega, A=0.1):
    """Flow velocity (v_x, v_y) at (x, y, t); arrays broadcast."""
    _, f, fx = _f_terms(x, t, beta, omega)
    return (-np.pi * A * np.sin(np.pi * f) * np.cos(np.pi * y),
            np.pi * A * np.cos(np.pi * f) * np.sin(np.pi * y) * fx)


def vorticity(x, y, t, beta, omega, A=0.1):
    """Analytic vorticity dv_y/dx - dv_x/dy = pi A sin(pi y) [2a cos(pi f) - pi sin(pi f)(1 + f_x^2)]."""
    a, f, fx = _f_terms(x, t, beta, omega)
    bracket = 2.0 * a * np.cos(np.pi * f) - np.pi * np.sin(np.pi * f) * (1.0 + fx**2)
    return np.pi * A * np.sin(np.pi * y) * bracket


def observation(pos, target, t, flow_mu, seen_mu, A=0.1) -> np.ndarray:
    """The observation [target - pos, zeta(pos, t) of the flow flow_mu, seen_mu] (n, 5) float32 of
    particles at pos (n, 2), anywhere (the vorticity formula holds outside the box too)."""
    zeta = vorticity(pos[:, 0], pos[:, 1], t, flow_mu[:, 0], flow_mu[:, 1], A)
    return np.column_stack([target - pos, zeta, seen_mu]).astype(np.float32)


class GyreVecEnv(BatchedEnv):
    """n navigation episodes in lockstep (no autoreset).

    Observation [x_ref - x, y_ref - y, zeta(x, y, t), beta, omega] (float32); action a in [-1, 1]^2
    (finite actions outside are clipped), physical control velocity max_speed * a. Reward
    -(d^2 + action_cost |a|^2) and termination d^2 < target_radius_sq, both on the position before
    the step; truncation after max_steps. A finished episode stays frozen (same observation,
    reward 0, flags kept). ``physics_mu`` (n, 2), when set, drives the flow of the next step only
    (and the vorticity observed after it) while the observation keeps the nominal mu: the hook of
    the misspecification scenario.

    Scenarios (PROTOCOL section 4): measurement noise N(0, (p [2, 1, pi^2 A])^2) on [dx, dy, zeta]
    every step; misspecification of the *true* flow every step, beta += N(0, (0.45 p)^2) and
    omega += N(0, (2 pi / 3 p)^2), clamped >= 1e-3, the agent observing the nominal mu. Success:
    reaching the target (termination). Classical control: full speed towards the observed target.

    Its single env, ``gym.make("hypember/DoubleGyre-v0", **kwargs)``, is the n = 1 view
    (``BatchView``): reset options {"mu": (beta, omega), "start": (x0, y0), "target": (x_ref, y_ref)};
    ``state`` is (x, y, t), info has "mu" (beta, omega) and "distance" (after the step).
    """

    metadata = {"autoreset_mode": AutoresetMode.DISABLED}
    name, gym_id, label = "gyre", "hypember/DoubleGyre-v0", "double gyre"
    success, final_info = True, ("distance",)
    case_reset_keys = ("mu", "start", "target")
    case_plot = "hypember.case_plots:gyre_cases"

    def __init__(self, num_envs: int = 1, *, A=0.1, dt=0.1, max_speed=0.4, max_steps=801,
                 target_radius_sq=0.005, action_cost=0.4, beta_range=(0.1, 0.4),
                 omega_range=(0.5, 2.0943951023931953), x_range=(0.1, 1.9), y_range=(0.1, 0.9)):
        check_kinds(GyreVecEnv.__init__, locals())
        check(int(num_envs) == num_envs and num_envs >= 1, "num_envs", num_envs, "an integer >= 1")
        positive = {"A": A, "dt": dt, "max_speed": max_speed, "target_radius_sq": target_radius_sq}
        for name, value in positive.items():
            check(value > 0, name, value, "> 0")
        check(int(max_steps) == max_steps and max_steps >= 1, "max_steps", max_steps, "an integer >= 1")
        check(action_cost >= 0, "action_cost", action_cost, ">= 0")
        for name, (lo, hi), low in (("beta_range", beta_range, 0.0), ("omega_range", omega_range, 0.0),
                                    ("x_range", x_range, -np.inf), ("y_range", y_range, -np.inf)):
            check(low <= lo < hi, name, (lo, hi), f"(low, high) with {low} <= low < high")
        self.num_envs, self.A, self.dt, self.max_speed = int(num_envs), A, dt, max_speed
        self.max_steps, self.target_radius_sq = int(max_steps), target_radius_sq
        self.action_cost = action_cost
        self.ranges = {"beta": tuple(beta_range), "omega": tuple(omega_range),
                       "x": tuple(x_range), "y": tuple(y_range)}
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (5,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.physics_mu = None
        self._pos = None

    def reset_from(self, rng, seed, options):
        """Draw start, target and mu = (beta, omega) for the n episodes.

        options (each key optional, leading axis n, or one pair broadcast): "mu" (n, 2) within
        beta_range x omega_range, "start" and "target" (n, 2) within x_range x y_range. All draws
        are made even for pinned values (common random numbers).
        """
        options = dict(options or {})
        unknown = set(options) - {"mu", "start", "target"}
        check(not unknown, "options", sorted(unknown), "keys among 'mu', 'start', 'target'")
        r, n = self.ranges, self.num_envs
        box = (r["x"], r["y"])
        drawn = {"start": self._uniform(rng, box), "target": self._uniform(rng, box),
                 "mu": self._uniform(rng, (r["beta"], r["omega"]))}
        for key, bounds in (("start", box), ("target", box), ("mu", (r["beta"], r["omega"]))):
            if key in options:
                value = np.broadcast_to(np.asarray(options[key], dtype=float), (n, 2)).copy()
                lo, hi = np.array(bounds).T
                check(bool(np.all((value >= lo) & (value <= hi))), f'options["{key}"]', value.tolist(),
                      f"within {bounds[0]} x {bounds[1]}")
                drawn[key] = value
        self._pos, self.target, self.mu = drawn["start"], drawn["target"], drawn["mu"]
        self._steps = np.zeros(n, dtype=np.int64)
        self._done = np.zeros(n, dtype=bool)
        self._terminated = np.zeros(n, dtype=bool)
        self.physics_mu = None
        self._obs = self._observe(self.mu)
        return self._obs.copy(), self._info()

    def _uniform(self, rng, bounds):
        lo, hi = np.array(bounds).T
        return rng.uniform(lo, hi, size=(self.num_envs, 2))

    def step(self, actions):
        """One forward-Euler step of all particles; returns batched (obs, r, term, trunc, info)."""
        if self._pos is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=float)
        check(a.shape == (self.num_envs, 2), "actions.shape", a.shape, f"({self.num_envs}, 2)")
        check(bool(np.isfinite(a).all()), "actions", "non-finite", "finite")
        a = np.clip(a, -1.0, 1.0)
        mu = self.mu if self.physics_mu is None else np.asarray(self.physics_mu, dtype=float)
        self.physics_mu = None
        live = ~self._done
        d2 = np.sum((self.target - self._pos) ** 2, axis=1)
        reward = np.where(live, -(d2 + self.action_cost * np.sum(a**2, axis=1)), 0.0)
        terminated = self._terminated | (live & (d2 < self.target_radius_sq))
        x, y = self._pos.T
        vx, vy = velocity(x, y, self._steps * self.dt, mu[:, 0], mu[:, 1], self.A)
        moved = self._pos + self.dt * (np.stack([vx, vy], axis=1) + self.max_speed * a)
        self._pos = np.where(live[:, None], moved, self._pos)
        self._steps += live
        if live.any():
            self._obs = np.where(live[:, None], self._observe(mu), self._obs)
        truncated = self._steps >= self.max_steps
        self._terminated = terminated
        self._done |= terminated | truncated
        return self._obs.copy(), reward, terminated, truncated, self._info()

    def _observe(self, mu) -> np.ndarray:
        return observation(self._pos, self.target, self._steps * self.dt, mu, self.mu, self.A)

    def _info(self) -> dict:
        return {"mu": self.mu.copy(), "distance": np.linalg.norm(self.target - self._pos, axis=1)}

    @property
    def state(self) -> np.ndarray:
        """(n, 3) array of (x, y, t) at the current step (a copy)."""
        return np.column_stack([self._pos, self._steps * self.dt])

    # ------------------------------------------------------------------ the spec's hooks
    def pinned_episodes(self):
        return {"mu": self.mu, "start": self.state[:, :2], "target": self.target}, {}

    def state_coords(self):
        return {"component": np.array(["x", "y", "t"])}

    def misspecify_step(self, level, normal):
        noisy = self.mu + normal(self.mu.shape) * (level * np.array([BETA_SCALE, OMEGA_SCALE]))
        self.physics_mu = np.maximum(noisy, PARAM_FLOOR)

    def measure(self, obs, level, normal):
        obs[:, :3] += normal((obs.shape[0], 3)) * (level * obs_scale(self.A))
        return obs

    @staticmethod
    def classical(obs):
        """The unit vector towards the observed target (obs = [dx, dy, zeta, beta, omega])."""
        d = obs[:, :2]
        norm = np.linalg.norm(d, axis=1, keepdims=True)
        return np.divide(d, norm, out=np.zeros_like(d), where=norm > 0)

    @staticmethod
    def case_figures(algos):
        return ["gyre_cases"]

    @staticmethod
    def case_map(job):
        """Where an ensemble's Q is mapped on the fixed case (Fig. 14): the particle's observations
        over the domain at t = 0, one grid per q_level (`q_grid` points per unit length); None
        when the case has no `q_grid`."""
        if "q_grid" not in job:
            return None
        reset = job["reset"]
        xs, ys = domain_grid(job["q_grid"])
        obs = [observations_over(xs, ys, job["env_kwargs"], mu=reset["mu"], target=reset["target"],
                                 t=0.0, measurement=p, noise_seed=job["noise_seed"])
               for p in job["q_levels"]]
        return CaseMap(levels=job["q_levels"], x=xs, y=ys, t=0.0, obs=np.stack(obs))


def domain_grid(grid: int) -> tuple[np.ndarray, np.ndarray]:
    """x and y of a grid over the domain [0, 2] x [0, 1] with `grid` points per unit length."""
    return np.linspace(0.0, 2.0, 2 * (grid - 1) + 1), np.linspace(0.0, 1.0, grid)


def observations_over(xs, ys, env_kwargs, *, mu, target, t, measurement, noise_seed) -> np.ndarray:
    """The observations (len(ys), len(xs), 5) float32 of particles at every point (x, y) at time t,
    for the gyre with parameters mu and this target: the env's [x_ref - x, y_ref - y, zeta, beta,
    omega] with the measurement scenario's noise N(0, (measurement * [2, 1, pi^2 A])^2) on its
    first three entries (drawn from `noise_seed`)."""
    A = GyreVecEnv(1, **env_kwargs).A
    X, Y = np.meshgrid(xs, ys)  # (ny, nx)
    x, y = X.ravel(), Y.ravel()
    beta, omega = mu
    obs = np.column_stack([target[0] - x, target[1] - y, vorticity(x, y, t, beta, omega, A),
                           np.full_like(x, beta), np.full_like(x, omega)])
    noise = np.random.default_rng(noise_seed).standard_normal((x.size, 3))
    obs[:, :3] += noise * measurement * obs_scale(A)
    return obs.astype(np.float32).reshape(*X.shape, -1)


