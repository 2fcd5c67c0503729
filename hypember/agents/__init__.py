"""The five agents, two algorithms: TD3 (td3, hyperl, polyl0_td3) and ensemble SAC (sunrise, hypember).

    agent = hypember.agents.make(name, observation_space, action_space, **hparams)

hparams: config.yaml's `agent_defaults` merged with `algorithms[name]` (every key required, no
hidden defaults), plus the runtime keys device ("auto" | "cpu" | "cuda", default "auto"),
precision ("fp32" | "bf16", default "fp32"), seed (int, default 0) and threads (int or None,
default None: leave torch's thread count alone). A missing, unknown or ill-typed key is a
ValueError naming it.

An agent has act(obs, mode="explore"|"mean"|"ua", lam=None) -> float32 actions in the action Box
(lam, a number >= 0, is required by "ua" and ignored by the other modes),
update(batch) -> dict of detached 0-dim tensors (fetched by the caller once per episode), q_values(obs, actions) -> (members, batch),
state_dict() / load_state_dict(sd).
"""
from __future__ import annotations

from .common import NAMES, NETWORKS, SUNRISE_NAMES, TD3_NAMES, AgentBase, validate_hparams
from .sunrise import SunriseAgent
from .td3 import TD3Agent


def make(name: str, observation_space, action_space, **hparams) -> AgentBase:
    """Build agent `name` (one of NAMES) for the given gymnasium Box spaces."""
    if not isinstance(name, str) or name not in NAMES:
        raise ValueError(f"unknown agent name {name!r}; choose one of {list(NAMES)}")
    cls = TD3Agent if name in TD3_NAMES else SunriseAgent
    return cls(name, observation_space, action_space, hparams)


__all__ = ["NAMES", "NETWORKS", "AgentBase", "SunriseAgent", "TD3Agent", "make",
           "validate_hparams"]
