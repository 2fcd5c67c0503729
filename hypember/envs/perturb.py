"""Robustness scenarios of the evaluation (PROTOCOL section 4), for single and batched envs.

At level p (a fraction, 0..1; the sweeps use 0..0.4):

- KS measurement: every step, sensor_i += N(0, (p * (max - min of the current 8 readings))^2); mu untouched.
- KS misspecification: once per episode at reset, the *observed* mu += N(0, (p |mu|)^2); physics uses true mu.
- Gyre measurement: every step, [dx, dy, zeta] += N(0, (p * GYRE_OBS_SCALE)^2), scale [2, 1, pi^2 A].
- Gyre misspecification: every step, the *true* beta += N(0, (p * GYRE_BETA_SCALE)^2) and omega +=
  N(0, (p * GYRE_OMEGA_SCALE)^2), clamped >= GYRE_PARAM_FLOOR; these values drive that step's flow (and
  the vorticity observed after it); the agent observes the nominal (beta, omega).

Each effect draws from its own stream, spawned from ``seed`` by numpy's SeedSequence and independent
of the env's RNG, so the underlying episodes are the same at every level, and the standard-normal
draws are the same too (the noise only scales with p): common random numbers across levels. With
``repeat=S`` a batch of S blocks of the same episodes gets the same draws in every block (the sweeps'
selections: paired comparisons). The streams are seeded once, when the wrapper is made;
``reset(seed=...)`` reseeds only the env. A level of 0 draws nothing.
"""

from __future__ import annotations

import numpy as np

from hypember.envs.gyre import GyreVecEnv
from hypember.envs.ks import KSVecEnv

SCENARIOS = ("measurement", "misspecification", "combined")

GYRE_OBS_SCALE_XY = (2.0, 1.0)  # domain extent in x and y: the scale of the [dx, dy] noise
GYRE_BETA_SCALE = 0.45  # scale of the beta noise (the code's beta span)
GYRE_OMEGA_SCALE = 2.0 * np.pi / 3.0  # scale of the omega noise (top of the omega range)
GYRE_PARAM_FLOOR = 1e-3  # perturbed beta and omega are clamped at or above this


def gyre_obs_scale(A: float) -> np.ndarray:
    """Noise scale of [dx, dy, zeta]: [2, 1, pi^2 A] (pi^2 A is the vorticity's magnitude)."""
    return np.array([*GYRE_OBS_SCALE_XY, np.pi**2 * A])


def scenario_levels(scenario: str, p: float) -> tuple[float, float]:
    """(measurement, misspecification) levels of ``scenario`` at level ``p``."""
    levels = {"measurement": (p, 0.0), "misspecification": (0.0, p), "combined": (p, p)}
    if scenario not in levels:
        raise ValueError(f"scenario={scenario!r} is invalid: must be one of {SCENARIOS}")
    _check_level("p", p)
    return levels[scenario]


def _check_level(name: str, p: float) -> None:
    if not (np.isfinite(p) and 0.0 <= p <= 1.0):
        raise ValueError(f"{name}={p!r} is invalid: must be a fraction in [0, 1]")


def perturb(env, measurement: float = 0.0, misspecification: float = 0.0, seed=None,
            repeat: int = 1) -> "Perturbed":
    """Wrap a KS or gyre env (single gymnasium env or batched) with the two effects at these levels;
    a batch of `repeat` blocks of the same episodes gets the same noise in every block."""
    return Perturbed(env, measurement, misspecification, seed, repeat)


class Perturbed:
    """The wrapped env with perturbed observations / physics; same reset and step signatures.

    ``observed_mu`` is the mu the agent sees; ``mu`` and ``state`` are the true nominal mu and state.
    Other attributes are those of the wrapped env.
    """

    def __init__(self, env, measurement=0.0, misspecification=0.0, seed=None, repeat=1):
        _check_level("measurement", measurement)
        _check_level("misspecification", misspecification)
        self.env, self.measurement, self.misspecification = env, float(measurement), float(misspecification)
        self.core = env.unwrapped
        self.single = not hasattr(self.core, "num_envs")
        if self.single:
            self.core = self.core.vec
        if not isinstance(self.core, (KSVecEnv, GyreVecEnv)):
            raise ValueError(f"env={env!r} is invalid: must be a hypember KS or double-gyre env")
        self.is_ks = isinstance(self.core, KSVecEnv)
        if not (isinstance(repeat, int) and repeat >= 1 and self.core.num_envs % repeat == 0):
            raise ValueError(f"repeat={repeat!r} is invalid: must be an integer >= 1 dividing the "
                             f"batch of {self.core.num_envs} episodes")
        self.repeat = repeat
        meas_seq, mis_seq = np.random.SeedSequence(seed).spawn(2)
        self.meas_rng, self.mis_rng = np.random.default_rng(meas_seq), np.random.default_rng(mis_seq)
        self._observed_mu = None

    def __getattr__(self, name):
        return getattr(self.env, name)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        mu = self.core.mu
        self._observed_mu = mu.copy()
        if self.is_ks and self.misspecification > 0.0:
            noise = self._normal(self.mis_rng, mu.shape) * self.misspecification * np.abs(mu)
            self._observed_mu = mu + noise
        return self._observe(obs), info

    def step(self, action):
        if not self.is_ks and self.misspecification > 0.0:
            self.core.physics_mu = self._perturbed_gyre_mu()
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(obs), reward, terminated, truncated, info

    def _perturbed_gyre_mu(self) -> np.ndarray:
        scale = self.misspecification * np.array([GYRE_BETA_SCALE, GYRE_OMEGA_SCALE])
        noisy = self.core.mu + self._normal(self.mis_rng, self.core.mu.shape) * scale
        return np.maximum(noisy, GYRE_PARAM_FLOOR)

    def _normal(self, rng, shape) -> np.ndarray:
        """Standard-normal draws of `shape` (batch first), the same in each of the `repeat` blocks."""
        block = rng.standard_normal((shape[0] // self.repeat, *shape[1:]))
        return np.tile(block, (self.repeat,) + (1,) * (len(shape) - 1))

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        """Perturbed copy of a (single or batched) observation."""
        out = np.array(obs, dtype=np.float64, ndmin=2)
        if self.is_ks:
            out[:, -1] = self._observed_mu
            if self.measurement > 0.0:
                sensors = out[:, :-1]
                spread = sensors.max(axis=1, keepdims=True) - sensors.min(axis=1, keepdims=True)
                sensors += self._normal(self.meas_rng, sensors.shape) * self.measurement * spread
        elif self.measurement > 0.0:
            scale = self.measurement * gyre_obs_scale(self.core.A)
            out[:, :3] += self._normal(self.meas_rng, (out.shape[0], 3)) * scale
        out = out.astype(obs.dtype)
        return out[0] if self.single else out

    @property
    def observed_mu(self):
        """The mu the agent sees this episode (KS: misspecified; gyre: the nominal one)."""
        return self._observed_mu[0] if self.single else self._observed_mu

    @property
    def state(self):
        return self.env.unwrapped.state

    @property
    def mu(self):
        return self.env.unwrapped.mu

    @property
    def unwrapped(self):
        return self.env.unwrapped
