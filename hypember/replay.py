"""Preallocated ring-buffer replay memory.

Keeps `terminated` and `truncated` apart: only `terminated` stops the bootstrap in the agents'
targets; a time limit (`truncated`) bootstraps. Sampling (uniform, with replacement) draws from
the buffer's own numpy Generator, whose state is part of state_dict(), so a resumed run samples
the same batches.
"""
from __future__ import annotations

import numpy as np
import torch

FIELDS = ("obs", "action", "reward", "next_obs", "terminated", "truncated")


class ReplayBuffer:
    def __init__(self, capacity: int, obs_dim: int, act_dim: int, seed: int = 0):
        for key, v in (("capacity", capacity), ("obs_dim", obs_dim), ("act_dim", act_dim)):
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ValueError(f"ReplayBuffer: {key} must be an int >= 1, got {v!r}")
        self.capacity, self.obs_dim, self.act_dim = int(capacity), int(obs_dim), int(act_dim)
        self.rng = np.random.default_rng(seed)
        self.obs = np.zeros((capacity, obs_dim), np.float32)
        self.action = np.zeros((capacity, act_dim), np.float32)
        self.reward = np.zeros(capacity, np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), np.float32)
        self.terminated = np.zeros(capacity, np.float32)
        self.truncated = np.zeros(capacity, np.float32)
        self.ptr = 0
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def _shape(self, name, x, width):
        x = np.asarray(x, np.float32)
        if width is None:
            x = x.reshape(-1) if x.ndim <= 1 else x
            if x.ndim != 1:
                raise ValueError(f"ReplayBuffer.add: {name} must be a scalar or (batch,), "
                                 f"got shape {x.shape}")
            return x
        if x.ndim == 1:
            x = x[None]
        if x.ndim != 2 or x.shape[1] != width:
            raise ValueError(f"ReplayBuffer.add: {name} must have shape ({width},) or "
                             f"(batch, {width}), got {np.shape(x)}")
        return x

    def add(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        """One transition, or a batch of them (leading batch dimension)."""
        data = {"obs": self._shape("obs", obs, self.obs_dim),
                "action": self._shape("action", action, self.act_dim),
                "reward": self._shape("reward", reward, None),
                "next_obs": self._shape("next_obs", next_obs, self.obs_dim),
                "terminated": self._shape("terminated", terminated, None),
                "truncated": self._shape("truncated", truncated, None)}
        n = data["obs"].shape[0]
        for key, v in data.items():
            if v.shape[0] != n:
                raise ValueError(f"ReplayBuffer.add: {key} has batch size {v.shape[0]}, obs has {n}")
        if n > self.capacity:  # only the newest `capacity` transitions can stay
            data = {k: v[-self.capacity:] for k, v in data.items()}
            n = self.capacity
        idx = (self.ptr + np.arange(n)) % self.capacity
        for key, v in data.items():
            getattr(self, key)[idx] = v
        self.ptr = int((self.ptr + n) % self.capacity)
        self.size = int(min(self.size + n, self.capacity))

    def sample(self, batch_size: int, device: str | torch.device = "cpu") -> dict:
        if self.size == 0:
            raise ValueError("ReplayBuffer.sample: the buffer is empty")
        if not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
            raise ValueError(f"ReplayBuffer.sample: batch_size must be an int >= 1, got {batch_size!r}")
        idx = self.rng.integers(0, self.size, size=int(batch_size))
        return {k: torch.from_numpy(getattr(self, k)[idx]).to(device) for k in FIELDS}

    def state_dict(self) -> dict:
        return {"capacity": self.capacity, "obs_dim": self.obs_dim, "act_dim": self.act_dim,
                "ptr": self.ptr, "size": self.size, "rng": self.rng.bit_generator.state,
                **{k: getattr(self, k)[: self.size].copy() for k in FIELDS}}

    def load_state_dict(self, sd: dict) -> None:
        for key in ("capacity", "obs_dim", "act_dim"):
            if sd.get(key) != getattr(self, key):
                raise ValueError(f"ReplayBuffer.load_state_dict: checkpoint {key} is "
                                 f"{sd.get(key)}, this buffer has {getattr(self, key)}")
        size = int(sd["size"])
        for k in FIELDS:
            if np.shape(sd[k])[0] != size:
                raise ValueError(f"ReplayBuffer.load_state_dict: '{k}' holds "
                                 f"{np.shape(sd[k])[0]} rows, size is {size}")
        for k in FIELDS:
            getattr(self, k)[:size] = sd[k]
        self.ptr, self.size = int(sd["ptr"]), size
        self.rng.bit_generator.state = sd["rng"]
