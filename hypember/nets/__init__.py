"""Networks: ensemble MLPs, hypernetworks, sparse polynomial (L0) policies, and their factory.

Every network is an ensemble over stacked parameters (size 1 for a single network):
actors map obs (B, obs_dim) -> (N, B, out_dim), critics map obs (B, obs_dim) and actions
(N or 1, K, B, act_dim) -> (N, K, B).

`make_actor(spec, n, obs_dim, out_dim, generator)` / `make_critic(spec, n, obs_dim, act_dim,
generator)` build one from a spec dict ({type: mlp|hyper|poly, ...}); `check_spec` validates a spec
and names the offending key. A new network type is one entry in ACTORS/CRITICS and SPEC_KEYS.
"""
from __future__ import annotations

import math

import torch

from .hyper import HyperActor, HyperCritic, HyperNet
from .mlp import EnsembleLinear, EnsembleMLP, MLPActor, MLPCritic
from .poly import L0Gate, PolyFeatures, PolyL0Actor, n_features

ACTORS = {"mlp": MLPActor, "hyper": HyperActor, "poly": PolyL0Actor}
CRITICS = {"mlp": MLPCritic, "hyper": HyperCritic}


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _widths(v, allow_empty: bool) -> bool:
    return (isinstance(v, (list, tuple)) and (allow_empty or len(v) > 0)
            and all(_is_int(w) and w >= 1 for w in v))


# key -> (check, description of the allowed values)
SPEC_KEYS = {
    "mlp": {"hidden": (lambda v: _widths(v, True), "a list of positive ints")},
    "hyper": {
        "trunk": (lambda v: _widths(v, False), "a non-empty list of positive ints"),
        "blocks": (lambda v: _is_int(v) and v >= 0, "an int >= 0"),
        "generated": (lambda v: _widths(v, True), "a list of positive ints"),
    },
    "poly": {
        # the schema's limit: the features grow as C(n + degree, degree) (9 inputs: 220 at 3)
        "degree": (lambda v: _is_int(v) and 1 <= v <= 3, "an int in [1, 3]"),
        "drop_rate": (lambda v: _is_num(v) and 0 < v < 1, "a number in (0, 1)"),
        "temperature": (lambda v: _is_num(v) and v > 0, "a number > 0"),
        "stretch": (lambda v: isinstance(v, (list, tuple)) and len(v) == 2
                    and all(_is_num(x) for x in v) and v[0] < 0 and v[1] > 1,
                    "a pair [lo, hi] with lo < 0 and hi > 1"),
        "l0_weight_decay": (lambda v: _is_num(v) and v >= 0, "a number >= 0"),
        "l0_penalty": (lambda v: _is_num(v) and v >= 0, "a number >= 0"),
        # the actor's AdamW decoupled weight decay (the agent's optimiser reads it)
        "adamw_weight_decay": (lambda v: _is_num(v) and math.isfinite(v) and v >= 0,
                               "a number >= 0"),
    },
}


def check_spec(spec, where: str, allowed_types) -> None:
    """Raise ValueError naming `where.key` if the network spec is malformed."""
    if not isinstance(spec, dict):
        raise ValueError(f"hyperparameter '{where}' must be a dict with a 'type', got {spec!r}")
    kind = spec.get("type")
    if kind not in allowed_types:
        raise ValueError(f"hyperparameter '{where}.type' must be one of {sorted(allowed_types)}, "
                         f"got {kind!r}")
    keys = SPEC_KEYS[kind]
    for key in keys:
        if key not in spec:
            raise ValueError(f"hyperparameter '{where}.{key}' is missing (type {kind})")
    for key in spec:
        if key != "type" and key not in keys:
            raise ValueError(f"hyperparameter '{where}.{key}' is unknown for type {kind} "
                             f"(allowed: {sorted(keys)})")
    for key, (ok, allowed) in keys.items():
        if not ok(spec[key]):
            raise ValueError(f"hyperparameter '{where}.{key}' must be {allowed}, got {spec[key]!r}")


def make_actor(spec: dict, n: int, obs_dim: int, out_dim: int,
               generator: torch.Generator | None = None):
    check_spec(spec, "actor", ACTORS)
    return ACTORS[spec["type"]](n, obs_dim, out_dim, spec, generator=generator)


def make_critic(spec: dict, n: int, obs_dim: int, act_dim: int,
                generator: torch.Generator | None = None):
    check_spec(spec, "critic", CRITICS)
    return CRITICS[spec["type"]](n, obs_dim, act_dim, spec, generator=generator)


__all__ = ["ACTORS", "CRITICS", "EnsembleLinear", "EnsembleMLP", "HyperActor", "HyperCritic",
           "HyperNet", "L0Gate", "MLPActor", "MLPCritic", "PolyFeatures", "PolyL0Actor",
           "check_spec", "make_actor", "make_critic", "n_features"]
