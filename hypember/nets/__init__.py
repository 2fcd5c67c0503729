"""Networks: ensemble MLPs, hypernetworks, sparse polynomial (L0) policies, and their factory.

Every network is an ensemble over stacked parameters (size 1 for a single network):
actors map obs (B, obs_dim) -> (N, B, out_dim), critics map obs (B, obs_dim) and actions
(N or 1, K, B, act_dim) -> (N, K, B).

`make_actor(spec, n, obs_dim, out_dim, generator)` / `make_critic(spec, n, obs_dim, act_dim,
generator)` build one from a spec dict ({type: mlp|hyper|poly, ...}); `check_spec` validates a spec
against the schema's `net` and names the offending key. A new network type is one entry in
ACTORS/CRITICS and one branch of the schema's `net`.
"""
from __future__ import annotations

import torch

from .. import schema
from .hyper import HyperActor, HyperCritic, HyperNet
from .mlp import EnsembleLinear, EnsembleMLP, MLPActor, MLPCritic
from .poly import L0Gate, PolyFeatures, PolyL0Actor, n_features

ACTORS = {"mlp": MLPActor, "hyper": HyperActor, "poly": PolyL0Actor}
CRITICS = {"mlp": MLPCritic, "hyper": HyperCritic}


def check_spec(spec, where: str, allowed_types) -> None:
    """Raise ValueError naming `where.key` if the network spec breaks the schema's `net`
    definition (hypember/config.schema.yaml) or is not of an allowed type."""
    if not isinstance(spec, dict):
        raise ValueError(f"hyperparameter '{where}' must be a dict with a 'type', got {spec!r}")
    if spec.get("type") not in allowed_types:
        raise ValueError(f"hyperparameter '{where}.type' must be one of {sorted(allowed_types)}, "
                         f"got {spec.get('type')!r}")
    problems = schema.errors(spec, "net", where)
    if problems:
        raise ValueError("invalid network spec: " + "; ".join(problems))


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
