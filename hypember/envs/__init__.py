"""Environments: the batched class of a parametrised system (``BatchedEnv``), its registry, and the two of the
paper, forced Kuramoto-Sivashinsky (``ks``) and double-gyre navigation (``gyre``).

An environment is one batched class (n episodes in lockstep, arrays in and out) that subclasses
``BatchedEnv`` and declares, in its own module, everything the pipeline needs: its name, gymnasium
id and label, its pinned episodes, its measurement and misspecification hooks, the state it
records, its success metric, its classical controller, and its fixed case's figures by name (the
drawing is plotting code's, ``hypember.case_plots``: this package imports none) and Q-map points.
The gymnasium single env is an n = 1 view over it (``BatchView``), so the physics exists once.
Environments are known by name: the two built in, and any class that config.yaml's
``envs.<name>.class`` names (``register``).
"""

from __future__ import annotations

import functools
import importlib
import inspect
import numbers
from typing import NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding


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


class BatchedEnv(gym.vector.VectorEnv):
    """What the pipeline needs of a parametrised system, declared by its batched class.

    A subclass sets the class attributes and implements ``reset_from(rng, seed, options)``,
    ``step(actions)``, the ``state`` and ``mu`` of the current episodes (mu: the nominal parameters
    the agent observes) and ``pinned_episodes``; every other hook has a default (no effect).
    """

    name: str = ""              # config key and file-name part
    gym_id: str = ""            # gymnasium id of its single env (registered with the class)
    label: str = ""             # display name in figures and tables
    state_variable = ("state", ("step", "component"))  # the recorded state's name and dims
    state_long_name = "physical state of the environment"  # its CF long_name in the cubes
    success: bool = False       # termination means the goal was reached: record `success`
    final_info: tuple = ()      # info keys recorded at each episode's end as final_<key>
    classical_settings: tuple = ()  # keys of the classical controller's settings (config.yaml)
    case_reset_keys: tuple = ()  # reset options a fixed case must pin (what its figure draws)
    case_plot: str = ""  # 'module:function' that draws its fixed case (hypember.figures.plot_cases)

    def reset(self, *, seed=None, options=None):
        """Seed (when given) and draw the n episodes: ``reset_from`` with this env's generator."""
        if seed is not None:
            self.np_random, _ = seeding.np_random(seed)
        return self.reset_from(self.np_random, seed, options)

    def reset_from(self, rng, seed, options):
        """Draw the n episodes from the generator ``rng`` (shared with a single-env view); the
        reset options pin parts of them. Returns (obs, info)."""
        raise NotImplementedError

    def pinned_episodes(self) -> tuple[dict, dict]:
        """(reset options, constructor-kwargs overrides) that replay the current episodes exactly."""
        raise NotImplementedError

    def state_coords(self) -> dict:
        """Coordinates of the recorded state's last dimension."""
        return {}

    # ---- the robustness scenarios (hypember.envs.perturb): `normal(shape)` draws the
    # scenario's standard-normal noise; a level of 0 never calls them
    def misspecified_mu(self, level: float, normal) -> np.ndarray:
        """The mu the agent observes this episode, drawn at reset (default: the nominal mu)."""
        return np.array(self.mu, dtype=float, copy=True)

    def misspecify_step(self, level: float, normal) -> None:
        """Perturb the true dynamics of the next step (default: nothing)."""

    def show_mu(self, obs: np.ndarray, observed_mu: np.ndarray) -> np.ndarray:
        """The observation with `observed_mu` in place of the nominal mu (default: unchanged)."""
        return obs

    def measure(self, obs: np.ndarray, level: float, normal) -> np.ndarray:
        """The observation with measurement noise at `level` (a fraction)."""
        raise NotImplementedError

    # ---- the reference controller and the fixed case's figures and Q map
    @staticmethod
    def classical(obs: np.ndarray, **settings) -> np.ndarray:
        """The controller an engineer would write first: obs (n, obs_dim) -> actions (n, act_dim)."""
        raise NotImplementedError

    @staticmethod
    def case_figures(algos: list[str]) -> list[str]:
        """File names (without .png) that the `case_plot` function writes for these agents."""
        return []

    @staticmethod
    def case_map(job: dict) -> CaseMap | None:
        """The observations over which the cases job maps an ensemble's Q on the fixed case (the
        case job's slice `job`), or None (default: no map)."""
        return None


class CaseMap(NamedTuple):
    """Observations on a grid of points (x, y) at time t, one grid per q_level: obs
    (q_level, y, x, obs_dim) float32. The cases job records the ensemble's Q mean / std there."""

    levels: list
    x: np.ndarray
    y: np.ndarray
    t: float
    obs: np.ndarray


class ObservedMuMisspecification:
    """Misspecification of the observed parameter, the observation's last entry: drawn once per
    episode at reset, mu_observed = mu + N(0, (p |mu|)^2), the physics keeping the true mu (KS's,
    as the authors' code). Mix in before BatchedEnv."""

    def misspecified_mu(self, level, normal):
        return self.mu + normal(self.mu.shape) * level * np.abs(self.mu)

    def show_mu(self, obs, observed_mu):
        obs[:, -1] = observed_mu
        return obs


BUILTIN = {"ks": "hypember.envs.ks:KSVecEnv", "gyre": "hypember.envs.gyre:GyreVecEnv"}
_REGISTRY: dict[str, str] = dict(BUILTIN)


def _load(path: str):
    module, _, attr = path.partition(":")
    check(bool(module and attr), "class", path, "'package.module:ClassName'")
    cls = getattr(importlib.import_module(module), attr, None)
    check(isinstance(cls, type) and issubclass(cls, BatchedEnv), "class", path,
          "a BatchedEnv subclass (hypember.envs.BatchedEnv)")
    return cls


def register(name: str, path: str) -> type:
    """Make environment `name` the class at `path` ('module:Class'), its gymnasium id included."""
    cls = _load(path)
    check(cls.name == name, "class", path, f"a class whose name is {name!r} (it says {cls.name!r})")
    _REGISTRY[name] = path
    if cls.gym_id and cls.gym_id not in gym.registry:
        gym.register(id=cls.gym_id, entry_point=functools.partial(_single, path), max_episode_steps=None)
    return cls


def _single(path: str, **kwargs):
    return BatchView(_load(path)(1, **kwargs))


def vec_class(name: str):
    """The batched environment class of ``name``."""
    check(name in _REGISTRY, "name", name, f"one of {sorted(_REGISTRY)} (or registered)")
    return _load(_REGISTRY[name])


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
