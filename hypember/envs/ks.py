"""Forced, controlled Kuramoto-Sivashinsky equation (PROTOCOL section 1).

    y_t = -y y_x - y_xx - y_xxxx - mu cos(4 pi x / L) + sum_i a_i K_i(x),   x in [0, L) periodic

Solver: Fourier pseudo-spectral, Crank-Nicolson on the linear part (symbol k^2 - k^4), Adams-Bashforth 2
on N = -(y^2)_x / 2 (2/3 dealiased), its history restarting at every solver call (first substep
explicit Euler), the forcing added explicitly at full weight every substep, Nyquist mode zero.

Where the field grows far beyond the attractor (actuators of one sign raise the spatial mean
without bound, by dt * mean(forcing) per call), the explicit advection would break its stability
limit; a solver call whose Courant number h * max|y| * k_max exceeds ``max_courant`` is split into
2, 4, 8... times as many substeps, for that env alone (the attractor, |y| < 5, never needs it).

Every operator of one substep is a fixed linear map of (y, y^2, previous y^2), so it is precomputed
once, from numpy's rfft/irfft, as one dense real (3N, N) matrix: a substep is then one matmul on the
whole batch plus a square, with no FFT call overhead (about 3x faster than rfft for one env and as
fast for 512). The discrete scheme is exactly the spectral one; only round-off differs.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector.vector_env import AutoresetMode

from hypember.envs import BatchedEnv, ObservedMuMisspecification, check, check_kinds

MAX_REFINEMENT = 64  # beyond this the state is lost anyway and _check_finite reports it


def _fourier_matrix(n_grid: int, multiplier: np.ndarray) -> np.ndarray:
    """Real (N, N) matrix M with y @ M = irfft(multiplier * rfft(y)) for rows y."""
    eye = np.eye(n_grid)
    return np.fft.irfft(multiplier * np.fft.rfft(eye, axis=1), n=n_grid, axis=1)


class KSSolver:
    """Batched CNAB2 stepping of (n, N) fields; one ``advance`` call = ``calls`` steps of ``dt``."""

    def __init__(self, L: float = 22.0, n_grid: int = 64, dt: float = 0.1, substeps: int = 15,
                 max_courant: float = 0.5):
        self.L, self.n_grid, self.dt, self.substeps = L, n_grid, dt, substeps
        self.max_courant = max_courant
        self.h = h = dt / substeps
        k = 2.0 * np.pi / L * np.arange(n_grid // 2 + 1)
        lin = k**2 - k**4
        cn = 1.0 / (1.0 - 0.5 * h * lin)
        keep = np.ones_like(k)
        keep[-1] = 0.0  # Nyquist mode kept at zero
        dealias = (np.arange(n_grid // 2 + 1) < n_grid / 3).astype(float)
        self.k_max = float(k[dealias > 0].max())  # the fastest advected mode
        self._finer: dict[int, KSSolver] = {}
        propagate = _fourier_matrix(n_grid, (1.0 + 0.5 * h * lin) * cn * keep)
        nonlin = _fourier_matrix(n_grid, -0.5j * k * dealias * h * cn)  # acts on y^2
        self.forcing_matrix = _fourier_matrix(n_grid, h * cn * keep)
        self._w_euler = np.concatenate([propagate, nonlin])
        self._w_ab2 = np.concatenate([propagate, 1.5 * nonlin, -0.5 * nonlin])

    def forcing_term(self, forcing: np.ndarray) -> np.ndarray:
        """Per-substep increment of a forcing held constant over the call (its mean: h * mean)."""
        return forcing @ self.forcing_matrix

    def courant(self, y: np.ndarray) -> np.ndarray:
        """Per-row Courant number of the explicit advection, h * max|y| * k_max."""
        return self.h * np.abs(y).max(axis=1) * self.k_max

    def advance_stable(self, y: np.ndarray, forcing: np.ndarray, calls: int = 1) -> np.ndarray:
        """``advance`` by ``calls * dt`` with the raw forcing (n, N), refining the substeps per row
        and per call (by powers of 2) wherever the Courant number would exceed ``max_courant``."""
        y = np.array(y, dtype=float)
        forcing = np.broadcast_to(forcing, y.shape)
        g = self.forcing_term(forcing)
        for _ in range(calls):
            courant = self.courant(y)
            if not courant.size or courant.max() <= self.max_courant:  # on or near the attractor
                y = self.advance(y, g)
                continue
            factor = 2 ** np.ceil(np.log2(np.maximum(courant / self.max_courant, 1.0)))
            factor = np.where(np.isfinite(factor), np.minimum(factor, MAX_REFINEMENT), 1).astype(int)
            plain = factor == 1
            y[plain] = self.advance(y[plain], g[plain])
            for r in np.unique(factor[~plain]):
                rows = factor == r
                finer = self._finer.setdefault(r, KSSolver(self.L, self.n_grid, self.dt,
                                                            self.substeps * int(r), self.max_courant))
                y[rows] = finer.advance(y[rows], finer.forcing_term(forcing[rows]))
        return y

    def advance(self, y: np.ndarray, g: np.ndarray | float = 0.0, calls: int = 1) -> np.ndarray:
        """Advance fields ``y`` (n, N) by ``calls * dt`` with forcing term ``g`` = forcing_term(f)."""
        n, N = y.shape
        z = np.empty((n, 3 * N))  # [y, y^2, previous y^2]: one matmul per substep
        cur, sq, prev = z[:, :N], z[:, N:2 * N], z[:, 2 * N:]
        out = np.array(y, dtype=float)
        for _ in range(calls):
            cur[...] = out
            np.multiply(out, out, out=sq)
            np.matmul(z[:, :2 * N], self._w_euler, out=out)
            out += g
            for _ in range(self.substeps - 1):
                prev[...] = sq
                cur[...] = out
                np.multiply(out, out, out=sq)
                np.matmul(z, self._w_ab2, out=out)
                out += g
        return out


class KSVecEnv(ObservedMuMisspecification, BatchedEnv):
    """n KS stabilisation episodes stepped in lockstep (no autoreset).

    Observation [8 sensors, mu] (float32), action 8 actuator amplitudes in [-1, 1] (finite actions
    outside are clipped), reward -mean(y^2) - action_cost mean(a^2) with y before the action. Episodes
    never terminate; they truncate after ``max_steps``. Stepping a finished episode leaves it frozen
    (same observation, reward 0, flags kept).

    Scenarios (PROTOCOL section 4): measurement noise N(0, (p (max - min of the current readings))^2)
    on every sensor, every step; misspecification of the *observed* mu, once per episode at reset,
    N(0, (p |mu|)^2), the physics keeping the true mu (the authors' code). Classical control:
    proportional feedback a = -gain * sensors (sensor i sits at actuator i).

    Its single env, ``gym.make("hypember/KS-v0", **kwargs)``, is the n = 1 view (``BatchView``):
    reset options {"mu": float, "u0": array (N,)}; ``state`` is the (N,) field, info["mu"] a float.
    """

    metadata = {"autoreset_mode": AutoresetMode.DISABLED}
    name, gym_id, label = "ks", "hypember/KS-v0", "Kuramoto-Sivashinsky"
    state_variable = ("y", ("step", "x"))
    state_long_name = "KS field y(x, t)"
    classical_settings = ("gain",)
    case_plot = "hypember.case_plots:ks_cases"

    def __init__(self, num_envs: int = 1, *, L=22.0, n_grid=64, dt=0.1, substeps=15, frameskip=2,
                 burn_in=100.0, max_steps=999, n_actuators=8, actuator_width=0.8, ic_amplitude=0.5,
                 ic_indices=(4, 44), ic_noise=0.1, action_cost=0.1, mu_sampling="grid",
                 mu_grid=(-0.225, 0.225, 0.025), mu_range=(-0.25, 0.25), max_courant=0.5):
        _validate(locals())
        self.num_envs, self.n_grid, self.frameskip = int(num_envs), int(n_grid), int(frameskip)
        self.max_steps, self.action_cost = int(max_steps), float(action_cost)
        self.burn_in_calls = round(burn_in / dt)
        self.ic_amplitude, self.ic_indices, self.ic_noise = ic_amplitude, tuple(ic_indices), ic_noise
        self.mu_sampling, self.mu_range = mu_sampling, (float(mu_range[0]), float(mu_range[1]))
        start, stop, step = mu_grid
        self.mu_values = start + step * np.arange(round((stop - start) / step) + 1)
        self.solver = KSSolver(L, self.n_grid, dt, int(substeps), float(max_courant))

        self.x = np.arange(self.n_grid) * L / self.n_grid
        spacing = self.n_grid // n_actuators  # actuators and sensors at grid indices 4 + 8 i
        self.sensor_idx = np.arange(n_actuators) * spacing + spacing // 2
        cells = np.abs(np.arange(self.n_grid)[None, :] - self.sensor_idx[:, None])
        cells = np.minimum(cells, self.n_grid - cells)  # periodic distance in grid cells
        self.kernels = np.exp(-0.5 * (cells / actuator_width) ** 2)  # (n_act, N)
        self.mu_shape = -np.cos(4.0 * np.pi * self.x / L)  # the forcing is a @ kernels + mu * mu_shape

        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (n_actuators + 1,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (n_actuators,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self._seed, self._episode = None, 0
        self._y = None

    # ------------------------------------------------------------------ reset
    def reset_from(self, rng, seed, options):
        """Draw mu and the initial condition for all n episodes, burn in, return the first obs.

        options (each key optional, leading axis n): "mu" (n,) within mu_range, "u0" (n, N) the
        burn-in's starting field. The draws are made even for pinned values, so pinning one key
        leaves the other draws unchanged (common random numbers).
        """
        options = dict(options or {})
        unknown = set(options) - {"mu", "u0"}
        check(not unknown, "options", sorted(unknown), "keys among 'mu', 'u0'")
        n, N = self.num_envs, self.n_grid
        if self.mu_sampling == "grid":
            mu = rng.choice(self.mu_values, size=n)
        else:
            mu = rng.uniform(*self.mu_range, size=n)
        y0 = np.zeros((n, N))
        y0[:, self.ic_indices[0]:self.ic_indices[1]] = self.ic_amplitude
        y0 += rng.uniform(0.0, self.ic_noise, size=(n, N))
        if "mu" in options:
            mu = np.broadcast_to(np.asarray(options["mu"], dtype=float), (n,)).copy()
            lo, hi = self.mu_range
            check(bool(np.all((mu >= lo) & (mu <= hi))), 'options["mu"]', mu, f"within [{lo}, {hi}]")
        if "u0" in options:
            u0 = np.asarray(options["u0"], dtype=float)
            check(u0.shape in ((N,), (n, N)), 'options["u0"].shape', u0.shape, f"({n}, {N}) or ({N},)")
            check(bool(np.isfinite(u0).all()), 'options["u0"]', "non-finite", "finite")
            y0 = np.broadcast_to(u0, (n, N)).copy()
        if seed is not None:
            self._seed, self._episode = seed, 0
        self._episode += 1
        self.mu = mu
        self._steps = np.zeros(n, dtype=np.int64)
        self._done = np.zeros(n, dtype=bool)
        self._y = self.solver.advance_stable(y0, mu[:, None] * self.mu_shape, self.burn_in_calls)
        self._check_finite("burn-in")
        self._obs = self._observe()
        return self._obs.copy(), {"mu": mu.copy()}

    # ------------------------------------------------------------------ step
    def step(self, actions):
        """Apply the n actions for ``frameskip`` solver calls; returns batched (obs, r, term, trunc, info)."""
        if self._y is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=float)
        shape = (self.num_envs, self.single_action_space.shape[0])
        check(a.shape == shape, "actions.shape", a.shape, f"{shape}")
        check(bool(np.isfinite(a).all()), "actions", "non-finite", "finite")
        a = np.clip(a, -1.0, 1.0)
        live = ~self._done
        reward = -np.mean(self._y**2, axis=1) - self.action_cost * np.mean(a**2, axis=1)
        forcing = a @ self.kernels + self.mu[:, None] * self.mu_shape
        y = self.solver.advance_stable(self._y, forcing, self.frameskip)
        self._y = np.where(live[:, None], y, self._y)
        self._steps += live
        self._check_finite(f"step {self._steps.max()}")
        self._obs = self._observe()
        truncated = self._steps >= self.max_steps
        self._done |= truncated
        return (self._obs.copy(), np.where(live, reward, 0.0), np.zeros(self.num_envs, dtype=bool),
                truncated, {"mu": self.mu.copy()})

    def _observe(self) -> np.ndarray:
        obs = np.concatenate([self._y[:, self.sensor_idx], self.mu[:, None]], axis=1)
        return obs.astype(np.float32)

    def _check_finite(self, when: str) -> None:
        bad = ~np.isfinite(self._y).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise FloatingPointError(
                f"KS state became non-finite at {when} (env {i}, mu={self.mu[i]}, seed={self._seed}, "
                f"episode {self._episode} since that seed)")

    @property
    def state(self) -> np.ndarray:
        """The (n, N) fields y(x_j) at the current RL step (a copy)."""
        return self._y.copy()

    # ------------------------------------------------------------------ the spec's hooks
    def pinned_episodes(self):
        """The drawn mu and post-burn-in field; replayed with burn_in 0 (the field is the whole
        state: the solver carries no history across calls), which also burns in only once."""
        return {"mu": self.mu, "u0": self.state}, {"burn_in": 0.0}

    def state_coords(self):
        return {"x": self.x}

    def measure(self, obs, level, normal):
        sensors = obs[:, :-1]
        spread = sensors.max(axis=1, keepdims=True) - sensors.min(axis=1, keepdims=True)
        sensors += normal(sensors.shape) * level * spread
        return obs

    @staticmethod
    def classical(obs, gain):
        """a = -gain * sensors (the observation is [sensors..., mu])."""
        return -gain * obs[:, :-1]

    @staticmethod
    def case_figures(algos):
        return [f"ks_case_{algo}" for algo in algos]


def _validate(a: dict) -> None:
    """Constructor argument checks, each naming the argument and its allowed range."""
    check_kinds(KSVecEnv.__init__, a)
    check(a["L"] > 0, "L", a["L"], "> 0")
    check(int(a["n_grid"]) == a["n_grid"] and a["n_grid"] >= 8 and a["n_grid"] % 2 == 0, "n_grid",
          a["n_grid"], "an even integer >= 8")
    check(a["dt"] > 0, "dt", a["dt"], "> 0")
    for name in ("num_envs", "substeps", "frameskip", "max_steps"):
        check(int(a[name]) == a[name] and a[name] >= 1, name, a[name], "an integer >= 1")
    calls = a["burn_in"] / a["dt"]
    check(a["burn_in"] >= 0 and abs(calls - round(calls)) < 1e-9, "burn_in", a["burn_in"],
          "a non-negative multiple of dt")
    check(int(a["n_actuators"]) == a["n_actuators"] and 1 <= a["n_actuators"] <= a["n_grid"],
          "n_actuators", a["n_actuators"], f"an integer in [1, n_grid={a['n_grid']}]")
    check(a["actuator_width"] > 0, "actuator_width", a["actuator_width"], "> 0")
    check(np.isfinite(a["ic_amplitude"]), "ic_amplitude", a["ic_amplitude"], "finite")
    i0, i1 = a["ic_indices"]
    check(0 <= i0 < i1 <= a["n_grid"], "ic_indices", a["ic_indices"],
          f"(i0, i1) with 0 <= i0 < i1 <= {a['n_grid']}")
    check(a["ic_noise"] >= 0, "ic_noise", a["ic_noise"], ">= 0")
    check(a["max_courant"] > 0, "max_courant", a["max_courant"], "> 0")
    check(a["action_cost"] >= 0, "action_cost", a["action_cost"], ">= 0")
    check(a["mu_sampling"] in ("grid", "uniform"), "mu_sampling", a["mu_sampling"], "'grid' or 'uniform'")
    lo, hi = a["mu_range"]
    check(lo < hi, "mu_range", a["mu_range"], "(low, high) with low < high")
    start, stop, step = a["mu_grid"]
    check(step > 0 and lo <= start <= stop <= hi, "mu_grid", a["mu_grid"],
          f"(start, stop, step) with step > 0 and {lo} <= start <= stop <= {hi}")
