"""The names the project knows, each in one place: the agents (family, networks, display name,
the selection each is shown with), the reference controllers and the perturbation scenarios.

The paper's five agents are registered here. Another agent is one `register` call in a module that
config.yaml's `plugins:` names (imported by the pipeline and every job before anything is built),
plus its block under `algorithms:`: a TD3 variant needs no other code (docs/extending.md).
Importing this needs neither torch nor an environment.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AgentSpec:
    family: str            # "td3" or "sunrise": the class that implements it (agents.FAMILIES)
    actor: str             # the actor's network type (config `actor.type`)
    critic: str            # the critics' network type
    label: str             # its name in figures and tables
    headline: str = "mean"  # "ua": shown with the UA selection at robustness.headline_lambda


AGENTS: dict[str, AgentSpec] = {
    "td3": AgentSpec("td3", "mlp", "mlp", "TD3"),
    "hyperl": AgentSpec("td3", "hyper", "hyper", "HypeRL"),
    "polyl0_td3": AgentSpec("td3", "poly", "mlp", "PolyL0-TD3"),
    "sunrise": AgentSpec("sunrise", "mlp", "mlp", "SUNRISE"),
    "hypember": AgentSpec("sunrise", "hyper", "hyper", "HypEMBER", headline="ua"),
}
PAPER = tuple(AGENTS)  # the paper's five, in the order of its figures


# Reference controllers (hypember.controllers builds them): name -> (display name, line style);
# dashed and grey/black, never a colour an agent could have.
REFERENCES = {"zero": ("zero action", {"color": "0.55", "ls": "--"}),
              "classical": ("classical", {"color": "black", "ls": "--"})}
# What the evaluation perturbs (hypember.envs.perturb): noisy observations, wrong parameters, both.
SCENARIOS = ("measurement", "misspecification", "combined")


def register(name: str, spec: AgentSpec) -> AgentSpec:
    """Add agent `name` (a plugin's call); registering the same spec again is a no-op."""
    if name in REFERENCES:
        raise ValueError(f"agent {name!r}: the name of a reference controller")
    if name in AGENTS and AGENTS[name] != spec:
        raise ValueError(f"agent {name!r} is registered already, as {AGENTS[name]}")
    if spec.family not in ("td3", "sunrise") or spec.headline not in ("mean", "ua"):
        raise ValueError(f"agent {name!r}: family must be td3 or sunrise and headline mean or ua, got {spec}")
    AGENTS[name] = spec
    return spec


def spec(name: str) -> AgentSpec:
    """The registered agent `name`; an unknown name is a ValueError listing the known ones."""
    if not isinstance(name, str) or name not in AGENTS:
        raise ValueError(f"unknown agent name {name!r}; choose one of {list(AGENTS)} "
                         "(or register yours: hypember.registry.register, in a module of config.yaml's plugins)")
    return AGENTS[name]


def import_plugins(modules) -> None:
    """Import each module of config.yaml's `plugins:` (each registers its agents when imported)."""
    import importlib

    for module in modules or ():
        importlib.import_module(module)
