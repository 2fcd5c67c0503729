"""Environments: forced Kuramoto-Sivashinsky (``ks``) and double-gyre navigation (``gyre``).

Each environment has one batched implementation (``KSVecEnv``, ``GyreVecEnv``: n episodes in
lockstep, arrays in and out); the gymnasium single env is an n = 1 view over it (``BatchView``), so
the physics exists once.
"""

from __future__ import annotations

import inspect
import numbers

import gymnasium as gym
import numpy as np


def check(ok: bool, name: str, value, allowed: str) -> None:
    """Raise a ValueError naming the argument, its value and what is allowed."""
    if not ok:
        raise ValueError(f"{name}={value!r} is invalid: must be {allowed}")


def _real(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def check_kinds(init, args: dict) -> None:
    """Every argument of `init` given in `args` is of its default's kind (an integer, a number, a
    string, a sequence of that many numbers), so that a value like dt="0.1" is named, not a
    TypeError, and a count like max_steps=801.0 is refused as the config's schema refuses it."""
    for name, param in inspect.signature(init).parameters.items():
        default, value = param.default, args.get(name)
        if name not in args or isinstance(default, bool):
            continue
        if isinstance(default, int):
            check(isinstance(value, numbers.Integral) and not isinstance(value, bool), name, value,
                  "an integer")
        elif _real(default):
            check(_real(value), name, value, "a number")
        elif isinstance(default, str):
            check(isinstance(value, str), name, value, "a string")
        elif isinstance(default, tuple):
            check(isinstance(value, (list, tuple, np.ndarray)) and len(value) == len(default)
                  and all(_real(x) for x in value), name, value, f"a sequence of {len(default)} numbers")


def vec_class(name: str):
    """The batched environment class of ``name`` in {"ks", "gyre"}."""
    if name == "ks":
        from hypember.envs.ks import KSVecEnv as cls
    elif name == "gyre":
        from hypember.envs.gyre import GyreVecEnv as cls
    else:
        raise ValueError(f"name={name!r} is invalid: must be one of 'ks', 'gyre'")
    return cls


def make_vec(name: str, n: int, **kwargs):
    """Batched environment ``name`` with ``n`` episodes stepped together."""
    return vec_class(name)(n, **kwargs)


def constructor_args(name: str) -> list[str]:
    """The constructor arguments of environment ``name`` that config.yaml sets (all but num_envs)."""
    names = inspect.signature(vec_class(name).__init__).parameters
    return [p for p in names if p not in ("self", "num_envs")]


class BatchView(gym.Env):
    """A single gymnasium env as the n = 1 slice of a batched env.

    Randomness: the batched env draws from this env's ``np_random`` (gymnasium seeding), so
    ``reset(seed=s)`` gives the same episode as ``make_vec(name, 1).reset(seed=s)``.
    """

    metadata = {"render_modes": []}

    def __init__(self, vec):
        self.vec = vec
        self.observation_space = vec.single_observation_space
        self.action_space = vec.single_action_space

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        batched = None if options is None else {k: np.asarray(v)[None] for k, v in options.items()}
        obs, info = self.vec.reset_from(self.np_random, seed, batched)
        return obs[0], _unbatch(info)

    def step(self, action):
        action = np.asarray(action)
        check(action.shape == self.action_space.shape, "action.shape", action.shape,
              f"{self.action_space.shape}")
        obs, reward, terminated, truncated, info = self.vec.step(action[None])
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), _unbatch(info)

    @property
    def state(self) -> np.ndarray:
        """The full physical state (a copy)."""
        return self.vec.state[0]

    @property
    def mu(self):
        """The true nominal parameter(s) of the current episode."""
        return _unbatch({"mu": self.vec.mu})["mu"]


def _unbatch(info: dict) -> dict:
    """First entry of every batched info value, as a Python float where scalar."""
    out = {}
    for key, value in info.items():
        v = np.asarray(value)[0]
        out[key] = v.item() if v.ndim == 0 else v
    return out
