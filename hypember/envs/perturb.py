"""Robustness scenarios of the evaluation (PROTOCOL section 4), for single and batched envs.

At level p (a fraction, 0..1; the sweeps use 0..0.4) an environment's own hooks (``BatchedEnv``:
``measure``, ``misspecified_mu``, ``misspecify_step``, ``show_mu``) say what measurement noise and
misspecification are for it; the KS and gyre docstrings give theirs (PROTOCOL section 4).

Each effect draws from its own stream, spawned from ``seed`` by numpy's SeedSequence and independent
of the env's RNG, so the underlying episodes are the same at every level, and the standard-normal
draws are the same too (the noise only scales with p): common random numbers across levels. With
``repeat=S`` a batch of S blocks of the same episodes gets the same draws in every block (the sweeps'
selections: paired comparisons). The streams are seeded once, when the wrapper is made;
``reset(seed=...)`` reseeds only the env. A level of 0 draws nothing.
"""

from __future__ import annotations

import numpy as np

from hypember import registry
from hypember.envs import BatchedEnv

SCENARIOS = registry.SCENARIOS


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
            repeat: int = 1) -> Perturbed:
    """Wrap a hypember env (single gymnasium env or batched) with the two effects at these levels;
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
        if not isinstance(self.core, BatchedEnv):
            raise ValueError(f"env={env!r} is invalid: must be a hypember env (a BatchedEnv)")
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
        self._observed_mu = np.array(self.core.mu, dtype=float, copy=True)
        if self.misspecification > 0.0:
            self._observed_mu = self.core.misspecified_mu(self.misspecification, self._mis_normal)
        return self._observe(obs), info

    def step(self, action):
        if self.misspecification > 0.0:
            self.core.misspecify_step(self.misspecification, self._mis_normal)
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(obs), reward, terminated, truncated, info

    def _mis_normal(self, shape) -> np.ndarray:
        return self._normal(self.mis_rng, shape)

    def _meas_normal(self, shape) -> np.ndarray:
        return self._normal(self.meas_rng, shape)

    def _normal(self, rng, shape) -> np.ndarray:
        """Standard-normal draws of `shape` (batch first), the same in each of the `repeat` blocks."""
        block = rng.standard_normal((shape[0] // self.repeat, *shape[1:]))
        return np.tile(block, (self.repeat,) + (1,) * (len(shape) - 1))

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        """Perturbed copy of a (single or batched) observation."""
        out = self.core.show_mu(np.array(obs, dtype=np.float64, ndmin=2), self._observed_mu)
        if self.measurement > 0.0:
            out = self.core.measure(out, self.measurement, self._meas_normal)
        out = out.astype(obs.dtype)
        return out[0] if self.single else out

    @property
    def observed_mu(self):
        """The mu the agent sees this episode (the env's misspecified_mu: KS misspecified, the gyre
        nominal)."""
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
