"""What both agent families share: hyperparameter validation, spaces, acting in the tanh range,
the critic loss, checkpoints, optimisers and soft updates (the machine is hypember.runtime's).

No hyperparameter has a default here: every key of config.yaml's `agent_defaults` merged with
`algorithms[name]` is required, with the schema's limits; only the runtime keys (device,
precision, seed, threads) default.
"""
from __future__ import annotations

import contextlib
import copy
from pathlib import Path

import numpy as np
import torch

from .. import atomic, registry, runtime, schema

NAMES = registry.PAPER  # the paper's five agents (hypember.agents.registry: every agent's spec)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


# runtime keys, not hyperparameters: checked here, with the defaults of the Python API (a job
# always passes config.yaml's runtime). threads None leaves torch's thread count alone.
RUNTIME = {
    "device": "auto",
    "precision": "fp32",
    "compile": False,
    "seed": 0,
    "threads": None,
}


def _runtime_errors(hp: dict) -> list[str]:
    out = schema.errors({k: hp[k] for k in ("device", "precision", "compile")}, "runtime_choices")
    if not (_is_int(hp["seed"]) and 0 <= hp["seed"] < 2**63):
        out.append(f"'seed': {hp['seed']!r} is not an int in [0, 2**63)")
    if not (hp["threads"] is None or (_is_int(hp["threads"]) and hp["threads"] >= 1)):
        out.append(f"'threads': {hp['threads']!r} is not None or an int >= 1")
    return out


def validate_hparams(name: str, hparams: dict) -> dict:
    """The complete, checked hyperparameters of agent `name` (runtime defaults filled in): the
    schema's `agent` definition (hypember/config.schema.yaml) gives every limit."""
    agent = registry.spec(name)
    family, actor_type, critic_type = agent.family, agent.actor, agent.critic
    if "family" in hparams and hparams["family"] != family:  # first: every other key follows it
        raise ValueError(f"agent {name!r}: hyperparameter 'family' must be {family!r}, "
                         f"got {hparams['family']!r}")
    out = copy.deepcopy({**RUNTIME, "family": family, **hparams})  # the family is the registry's
    problems = schema.errors({k: v for k, v in out.items() if k not in RUNTIME}, "agent")
    problems += _runtime_errors(out)
    for role, kind in (("actor", actor_type), ("critic", critic_type)):
        if not problems and out[role]["type"] != kind:
            problems.append(f"'{role}.type': {name} trains a {kind!r} network, not {out[role]['type']!r}")
    bounds = out.get("log_std_bounds")
    if not problems and bounds is not None and not bounds[0] < bounds[1]:
        problems.append(f"'log_std_bounds': {bounds!r} is not a pair [lo, hi] with lo < hi")
    if problems:
        raise ValueError(f"agent {name!r}: invalid hyperparameters: " + "; ".join(problems))
    return out


def atomic_save(path, state) -> Path:
    """torch.save to a temporary file beside `path`, then rename: a kill never leaves half a file."""
    with atomic.write(path) as tmp:
        torch.save(state, tmp)
    return Path(path)


def _box(space, what: str):
    import gymnasium as gym

    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise ValueError(f"{what} must be a 1-D gymnasium Box, got {space!r}")
    return space


class AgentBase:
    """Spaces, device, precision, RNG, input checks and checkpoints of an agent."""

    family: str = ""
    ensemble: bool = False

    def __init__(self, name: str, observation_space, action_space, hparams: dict):
        hp = validate_hparams(name, hparams)
        self.name, self.hparams = name, hp
        obs_space = _box(observation_space, "observation_space")
        act_space = _box(action_space, "action_space")
        low, high = np.asarray(act_space.low, np.float64), np.asarray(act_space.high, np.float64)
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(high > low)):
            raise ValueError(f"action_space needs finite bounds with high > low, got {act_space!r}")
        self.obs_dim, self.act_dim = int(obs_space.shape[0]), int(act_space.shape[0])
        self._low32, self._high32 = low.astype(np.float32), high.astype(np.float32)
        self.device = runtime.prepare(hp["device"], hp["precision"], hp["threads"], f"agent {name!r}")
        self.bf16 = hp["precision"] == "bf16"
        # the hyperparameters both families read in their updates, unpacked once
        self.gamma, self.tau, self.policy_delay = hp["gamma"], hp["tau"], hp["policy_delay"]
        self.obs_squash, self.huber = hp["obs_squash"], hp["critic_loss"] == "huber"
        self.center = torch.as_tensor((high + low) / 2, dtype=torch.float32, device=self.device)
        self.scale = torch.as_tensor((high - low) / 2, dtype=torch.float32, device=self.device)
        # initialisation draws from a CPU generator (same weights on every device), sampling
        # (exploration, target smoothing, SAC noise, L0 gates) from the agent's own generator
        self.init_generator = torch.Generator().manual_seed(hp["seed"])
        self.generator = torch.Generator(device=self.device).manual_seed(hp["seed"] + 1)
        self.updates = 0

    # ---- helpers ---------------------------------------------------------------------------
    def compile_networks(self, *nets: torch.nn.Module) -> None:
        """runtime `compile`: torch.compile each network in place (inductor; its state_dict keys,
        and so checkpoints, stay those of the eager network). Compiled code may round differently
        from eager, so a compiled run is bit-identical only to compiled runs."""
        if self.hparams["compile"]:
            if self.device.type == "cpu" and not runtime.cpp_compiler():
                raise ValueError(f"agent {self.name!r}: runtime 'compile' on the CPU needs a C++ "
                                 "compiler for torch.compile's inductor (g++, clang++ or $CXX)")
            for net in nets:
                net.compile()

    def autocast(self):
        if self.bf16:
            return torch.autocast(self.device.type, dtype=torch.bfloat16)
        return contextlib.nullcontext()

    def randn(self, *shape) -> torch.Tensor:
        return torch.randn(shape, generator=self.generator, device=self.device)

    def to_env(self, a_unit: torch.Tensor) -> np.ndarray:
        a = (self.center + self.scale * a_unit.float()).cpu().numpy().astype(np.float32)
        return np.clip(a, self._low32, self._high32)

    def to_unit(self, a_env: torch.Tensor) -> torch.Tensor:
        return ((a_env - self.center) / self.scale).clamp(-1.0, 1.0)

    def _tensor(self, x, what: str, shape: tuple) -> torch.Tensor:
        t = torch.as_tensor(x, dtype=torch.float32, device=self.device)
        if t.dim() != len(shape) or any(s is not None and d != s for d, s in zip(t.shape, shape)):
            want = "(" + ", ".join("batch" if s is None else str(s) for s in shape) + ")"
            raise ValueError(f"agent {self.name!r}: {what} must have shape {want}, "
                             f"got {tuple(t.shape)}")
        return t

    def _obs(self, obs):
        arr = np.asarray(obs) if not isinstance(obs, torch.Tensor) else obs
        single = arr.ndim == 1
        t = self._tensor(arr[None] if single else arr, "obs", (None, self.obs_dim))
        return self._squash(t), single

    def _squash(self, obs: torch.Tensor) -> torch.Tensor:
        """What every network sees of an observation: itself, or c tanh(o / c) with obs_squash c."""
        c = self.obs_squash
        return obs if c is None else c * torch.tanh(obs / c)

    def _batch(self, batch: dict):
        need = ("obs", "action", "reward", "next_obs", "terminated")
        for key in need:
            if key not in batch:
                raise ValueError(f"agent {self.name!r}: update batch lacks '{key}'")
        obs = self._tensor(batch["obs"], "batch['obs']", (None, self.obs_dim))
        b = obs.shape[0]
        action = self._tensor(batch["action"], "batch['action']", (b, self.act_dim))
        reward = self._tensor(batch["reward"], "batch['reward']", (b,))
        next_obs = self._tensor(batch["next_obs"], "batch['next_obs']", (b, self.obs_dim))
        terminated = self._tensor(batch["terminated"], "batch['terminated']", (b,))
        return self._squash(obs), self.to_unit(action), reward, self._squash(next_obs), terminated

    @staticmethod
    def q(critic, obs: torch.Tensor, action: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        """Q_j(s, a) of each critic j in float32, (members, B); `action` is (B, A), one action per
        observation shared by all critics, or (N, B, A), critic j at member j's action a_j. Hides
        the critics' (N, K, B, A) calling convention (hypember.nets.mlp.MLPCritic) with K = 1;
        `idx` keeps some critics (TD3's actor step: the first twin)."""
        per_member = action[None, None] if action.dim() == 2 else action[:, None]
        return critic(obs, per_member, idx=idx)[:, 0].float()

    @staticmethod
    def q_of_every_action(critic, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Q_j(s, a_i) of every critic j at every member i's action: actions (N, B, A) ->
        (N critics, N actions, B) in float32 (the critics' convention with K = N)."""
        return critic(obs, actions[None]).float()

    def critic_loss(self, q: torch.Tensor, y: torch.Tensor, w: torch.Tensor | None = None):
        """q, y (members, B) -> sum over members of the (weighted) batch mean of MSE or Huber."""
        if self.huber:
            err = torch.nn.functional.smooth_l1_loss(q, y, reduction="none", beta=1.0)
        else:
            err = (q - y).pow(2)
        if w is not None:
            err = w * err
        return err.mean(-1).sum()

    # ---- checkpoints -----------------------------------------------------------------------
    def _parts(self) -> dict:
        """name -> nn.Module | LazyOptimizer | torch.Tensor to checkpoint."""
        raise NotImplementedError

    def header(self) -> dict:
        return {"name": self.name, "obs_dim": self.obs_dim, "act_dim": self.act_dim,
                "hparams": copy.deepcopy(self.hparams)}

    def state_dict(self) -> dict:
        parts = {}
        for key, part in self._parts().items():
            parts[key] = part.detach().clone() if isinstance(part, torch.Tensor) else part.state_dict()
        return copy.deepcopy({"header": self.header(), **parts, "updates": self.updates,
                              "rng": self.generator.get_state()})

    def load_state_dict(self, sd: dict) -> None:
        """Restore everything; any mismatch raises ValueError before anything is modified."""
        if not isinstance(sd, dict) or "header" not in sd:
            raise ValueError(f"agent {self.name!r}: not an agent checkpoint (no 'header')")
        head = sd["header"]
        if head.get("name") != self.name:
            raise ValueError(f"checkpoint is of agent {head.get('name')!r}, this agent is {self.name!r}")
        for key in ("obs_dim", "act_dim"):
            if head.get(key) != getattr(self, key):
                raise ValueError(f"agent {self.name!r}: checkpoint {key} is {head.get(key)}, "
                                 f"this agent has {getattr(self, key)}")
        mine, theirs = self.hparams, head.get("hparams", {})
        diff = sorted(k for k in set(mine) | set(theirs)
                      if k not in RUNTIME and mine.get(k) != theirs.get(k))
        if diff:
            raise ValueError(f"agent {self.name!r}: checkpoint hyperparameters differ in {diff}: "
                             + ", ".join(f"{k}: checkpoint {theirs.get(k)!r} vs {mine.get(k)!r}"
                                         for k in diff))
        parts = self._parts()
        for key, part in parts.items():
            if key not in sd:
                raise ValueError(f"agent {self.name!r}: checkpoint lacks '{key}'")
            if isinstance(part, torch.nn.Module):
                want = {k: tuple(v.shape) for k, v in part.state_dict().items()}
                got = {k: tuple(v.shape) for k, v in sd[key].items()}
                if want != got:
                    bad = sorted(k for k in set(want) | set(got) if want.get(k) != got.get(k))
                    raise ValueError(f"agent {self.name!r}: checkpoint '{key}' has other shapes: "
                                     + ", ".join(f"{k} {got.get(k)} vs {want.get(k)}" for k in bad[:5]))
            elif isinstance(part, torch.Tensor):
                if tuple(sd[key].shape) != tuple(part.shape):
                    raise ValueError(f"agent {self.name!r}: checkpoint '{key}' has shape "
                                     f"{tuple(sd[key].shape)}, expected {tuple(part.shape)}")
        for key in ("updates", "rng"):
            if key not in sd:
                raise ValueError(f"agent {self.name!r}: checkpoint lacks '{key}'")
        for key, part in parts.items():
            if isinstance(part, torch.Tensor):
                with torch.no_grad():
                    part.copy_(sd[key])
            else:
                part.load_state_dict(copy.deepcopy(sd[key]))
        self.updates = int(sd["updates"])
        self.generator.set_state(sd["rng"].cpu() if isinstance(sd["rng"], torch.Tensor) else sd["rng"])

    # ---- interface -------------------------------------------------------------------------
    def act(self, obs, mode: str = "explore", lam: float | None = None) -> np.ndarray:
        raise NotImplementedError

    def update(self, batch: dict) -> dict:
        """One gradient update; returns {name: detached 0-dim float32 tensor on self.device}.

        Nothing is copied to the host (no .item(), no float()): a training loop stacks the
        values and fetches them once (e.g. per episode). Keys vary with the delays: actor_loss
        and the other actor-step values only on the updates that step the actor.
        """
        raise NotImplementedError

    @torch.no_grad()
    def q_values(self, obs, actions) -> np.ndarray:
        """Every critic's Q(obs, actions), (members, batch): the N ensemble critics or TD3's twins;
        actions in env bounds."""
        o, single = self._obs(obs)
        a = np.asarray(actions) if not isinstance(actions, torch.Tensor) else actions
        a = self._tensor(a[None] if a.ndim == 1 else a, "actions", (o.shape[0], self.act_dim))
        with self.autocast():
            q = self.q(self.critic, o, self.to_unit(a))
        q = q.cpu().numpy()
        return q[:, 0] if single else q


def soft_update(target: torch.nn.Module, source: torch.nn.Module, tau: float) -> None:
    with torch.no_grad():
        torch._foreach_lerp_(list(target.parameters()), list(source.parameters()), tau)


class LazyOptimizer:
    """A torch optimiser built at its first use. Building or loading one imports torch._dynamo
    (torch.optim's methods are wrapped by it), about 3 s on a 2-core EPYC: a third of a smoke
    sweep job, which only acts and never steps. A state loaded before that is handed over then."""

    def __init__(self, build):
        self._build, self._optimizer, self._state = build, None, None

    @property
    def optimizer(self) -> torch.optim.Optimizer:
        if self._optimizer is None:
            self._optimizer = self._build()
            if self._state is not None:
                self._optimizer.load_state_dict(self._state)
                self._state = None
        return self._optimizer

    def zero_grad(self, set_to_none: bool = True) -> None:
        self.optimizer.zero_grad(set_to_none=set_to_none)

    def step(self) -> None:
        self.optimizer.step()

    def state_dict(self) -> dict:  # references, as torch's (AgentBase.state_dict copies)
        unbuilt = self._optimizer is None and self._state is not None
        return self._state if unbuilt else self.optimizer.state_dict()

    def load_state_dict(self, state: dict) -> None:
        if self._optimizer is None:
            self._state = state
        else:
            self._optimizer.load_state_dict(state)


def make_adam(params, lr: float, device: torch.device, *, betas=(0.9, 0.999),
              weight_decay: float | None = None) -> LazyOptimizer:
    """Adam (fused where the build allows), or AdamW with decoupled `weight_decay` when given."""
    params = list(params)
    cls, extra = torch.optim.Adam, {}
    if weight_decay is not None:
        cls, extra = torch.optim.AdamW, {"weight_decay": weight_decay}

    def build():
        try:
            return cls(params, lr=lr, betas=betas, fused=True, **extra)
        except (RuntimeError, TypeError):  # fused unsupported on this device/build
            return cls(params, lr=lr, betas=betas, foreach=True, **extra)

    return LazyOptimizer(build)


def set_requires_grad(module: torch.nn.Module, flag: bool) -> None:
    for p in module.parameters():
        p.requires_grad_(flag)
