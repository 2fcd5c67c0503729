"""Reference controllers: what a learned policy is judged beside (config.yaml `references`).

    policy = hypember.controllers.make("classical", "ks", action_space, gain=8.0)
    policy.act(obs, mode="mean")

- ``zero``: no actuation.
- ``classical``: the controller an engineer writes first, which each environment declares
  (``BatchedEnv.classical``, its settings ``classical_settings``), clipped to the action bounds. KS:
  proportional feedback on the sensors, a = -gain * sensors; gyre: head for the observed target
  at full speed, a = (dx, dy) / |(dx, dy)|.

They have the agents' ``act`` interface (numpy only, no training, no state), so the sweeps and the
fixed cases run them like any agent. They see the same (perturbed) observations; misspecification
changes the true dynamics, never their control law. Their only selection is ``mean``.
"""
from __future__ import annotations

import numpy as np

from hypember import registry
from hypember.envs import BatchedEnv, vec_class

REFERENCES = tuple(registry.REFERENCES)  # the names on the cubes' algo coordinate


class Reference:
    """A fixed control law with the agents' act(obs, mode, lam) interface."""

    ensemble = False

    def __init__(self, name, env_name, action_space, law=None, **settings):
        self.name, self.env_name, self.settings = name, env_name, settings
        self.low, self.high = action_space.low, action_space.high
        self.law = law

    def act(self, obs, mode: str = "mean", lam: float | None = None) -> np.ndarray:
        if mode not in ("explore", "mean"):
            raise ValueError(f"reference {self.name!r}: act mode must be 'mean' (or 'explore', the "
                             f"same: a fixed law does not explore), got {mode!r}")
        o = np.asarray(obs, dtype=np.float64)
        single = o.ndim == 1
        o = np.atleast_2d(o)
        a = np.zeros((o.shape[0], self.low.shape[0])) if self.law is None else self.law(o, **self.settings)
        a = np.clip(a, self.low, self.high).astype(np.float32)
        return a[0] if single else a


def make(name: str, env_name: str, action_space, **settings) -> Reference:
    """Reference controller `name` (one of REFERENCES) for environment `env_name`; `settings` are
    config.yaml's references.<name>.<env_name> (every key required)."""
    if name not in REFERENCES:
        raise ValueError(f"unknown reference controller {name!r}; choose one of {list(REFERENCES)}")
    if name == "zero":
        expected, law = (), None
    else:
        spec = vec_class(env_name)
        if spec.classical is BatchedEnv.classical:
            raise ValueError(f"reference 'classical' has no control law for env {env_name!r}: "
                             f"its class {spec.__name__} defines no classical()")
        law, expected = spec.classical, spec.classical_settings
    if set(settings) != set(expected):
        raise ValueError(f"reference {name!r} on {env_name!r}: settings must be exactly {list(expected)}, "
                         f"got {sorted(settings)}")
    for key, value in settings.items():
        if not (isinstance(value, (int, float)) and not isinstance(value, bool) and value >= 0):
            raise ValueError(f"reference {name!r} on {env_name!r}: {key}={value!r} must be a number >= 0")
    return Reference(name, env_name, action_space, law, **settings)
