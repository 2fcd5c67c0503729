"""The five agents, two algorithms: TD3 (td3, hyperl, polyl0_td3) and ensemble SAC (sunrise, hypember).

    agent = hypember.agents.make(name, observation_space, action_space, **hparams)

hparams: config.yaml's `agent_defaults` merged with `algorithms[name]` (every key required, no
hidden defaults), plus the runtime keys device ("auto" | "cpu" | "cuda", default "auto"),
precision ("fp32" | "bf16", default "fp32"), compile (bool, default False: torch.compile the
networks), seed (int, default 0) and threads (int or None, default None: leave torch's thread
count alone). A missing, unknown or ill-typed key is a
ValueError naming it.

An agent has act(obs, mode="explore"|"mean"|"ua", lam=None) -> float32 actions in the action Box
(lam, a number >= 0, is required by "ua" and ignored by the other modes),
update(batch) -> dict of detached 0-dim tensors (fetched by the caller once per episode),
q_values(obs, actions) -> (members, batch),
state_dict() / load_state_dict(sd); `save(agent, path)` and `load(path, spaces, **runtime)` write
and rebuild one.
"""
from __future__ import annotations

from pathlib import Path

import torch

from .. import registry
from ..registry import AGENTS, AgentSpec, register
from .common import NAMES, AgentBase, atomic_save, validate_hparams
from .sunrise import SunriseAgent
from .td3 import TD3Agent

FAMILIES = {"td3": TD3Agent, "sunrise": SunriseAgent}  # family -> the class that implements it


def agent_class(name: str) -> type[AgentBase]:
    """The class of agent `name` (a registered one: hypember.agents.registry)."""
    return FAMILIES[registry.spec(name).family]


def is_ensemble(name: str) -> bool:
    """Whether agent `name` is an ensemble (UA selections, a spread of Q over its critics)."""
    return agent_class(name).ensemble


# Keys added after agent files were first written, with the value those files were trained with.
LEGACY_HPARAMS = {"obs_squash": None}


def make(name: str, observation_space, action_space, **hparams) -> AgentBase:
    """Build agent `name` (a registered one) for the given gymnasium Box spaces."""
    return agent_class(name)(name, observation_space, action_space, hparams)


def save(agent: AgentBase, path) -> Path:
    """Write the agent's state_dict (its header names the agent and its hparams), atomically."""
    return atomic_save(path, agent.state_dict())


def load(path, observation_space, action_space, **runtime) -> AgentBase:
    """Rebuild a saved agent for these spaces on this machine's `runtime` (device, precision,
    compile, threads): the agent's name and hyperparameters come from the file itself."""
    if not Path(path).exists():
        raise FileNotFoundError(f"{path}: trained agent missing; run the train job that writes it")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
        head = state["header"]
    except Exception as err:
        raise OSError(f"{path}: unreadable agent file ({err}); delete it and rerun its train job") from err
    hparams = {**LEGACY_HPARAMS, **head["hparams"], **runtime}
    agent = make(head["name"], observation_space, action_space, **hparams)
    agent.load_state_dict(state)
    return agent


__all__ = ["AGENTS", "FAMILIES", "NAMES", "AgentBase", "AgentSpec", "SunriseAgent", "TD3Agent", "agent_class",
           "is_ensemble", "load", "make", "register", "save", "validate_hparams"]
