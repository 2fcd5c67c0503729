"""Polynomial features and the L0 hard-concrete gate (Louizos, Welling & Kingma 2018).

PolyL0 actor: a = tanh(Theta(z) (Xi * Z)), Theta(z) = [1, z, all monomials of degree 2..d]
(for 9 inputs and degree 2: 1 + 9 + 45 = 55 features), Xi the (features, actions) coefficients,
Z a hard-concrete gate per coefficient (one L0-gated linear head per action).

Gate: log_alpha initialised to log(1 - drop_rate) - log(drop_rate) (constant, no jitter).
Training: u ~ U(0, 1), s = sigmoid((log u - log(1 - u) + log_alpha) / temperature),
s = s (hi - lo) + lo, gate = clamp(s, 0, 1): one mask per forward pass, shared by every sample
of the batch (the authors' L0Dense with local_rep=False: `sample_weights`).
Test time: gate = clamp(sigmoid(log_alpha) (hi - lo) + lo, 0, 1).
Regulariser (the authors' L0Dense `_reg_w` with lamba 1, times their reg_coeff = l0_penalty,
without the 1/N dataset scaling):
l0_penalty * sum over gates of P(gate != 0) * (1 + 0.5 * l0_weight_decay * Xi^2), with
P(gate != 0) = sigmoid(log_alpha - temperature * log(-lo / hi)); its sum is the expected L0.
The L2 term is thus scaled by the penalty coefficient too, as in the authors' code.
`adamw_weight_decay` is the decoupled weight decay of the actor's AdamW optimiser (read by the
agent; the authors' torch.optim.AdamW default 0.01).
"""
from __future__ import annotations

import itertools
import math

import torch
from torch import nn

EPS = 1e-6


def monomial_indices(n_inputs: int, degree: int) -> list[tuple[int, ...]]:
    """Index tuples of every monomial of degree 0..degree (the empty tuple is the constant 1)."""
    out: list[tuple[int, ...]] = []
    for d in range(degree + 1):
        out.extend(itertools.combinations_with_replacement(range(n_inputs), d))
    return out


def n_features(n_inputs: int, degree: int) -> int:
    return math.comb(n_inputs + degree, degree)


class PolyFeatures(nn.Module):
    """z (..., n) -> (..., n_features) ordered [1, z_i, z_i z_j (i <= j), ...]."""

    def __init__(self, n_inputs: int, degree: int):
        super().__init__()
        self.n_inputs, self.degree = n_inputs, degree
        self.monomials = monomial_indices(n_inputs, degree)
        self.n_features = len(self.monomials)
        for d in range(2, degree + 1):
            idx = [m for m in self.monomials if len(m) == d]
            self.register_buffer(f"idx{d}", torch.tensor(idx, dtype=torch.long), persistent=False)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        parts = [torch.ones_like(z[..., :1]), z]
        for d in range(2, self.degree + 1):
            idx = getattr(self, f"idx{d}")
            parts.append(z[..., idx].prod(-1))
        return torch.cat(parts, dim=-1)

    def names(self, input_names: list[str] | None = None) -> list[str]:
        input_names = input_names or [f"z{i}" for i in range(self.n_inputs)]
        return ["1" if not m else "*".join(input_names[i] for i in m) for m in self.monomials]


class L0Gate(nn.Module):
    """Hard-concrete gates of a given shape."""

    def __init__(self, shape, drop_rate: float, temperature: float, stretch):
        super().__init__()
        self.temperature = float(temperature)
        self.lo, self.hi = float(stretch[0]), float(stretch[1])
        init = math.log(1.0 - drop_rate) - math.log(drop_rate)
        self.log_alpha = nn.Parameter(torch.full(tuple(shape), init))

    def sample(self, batch_shape=(), generator: torch.Generator | None = None) -> torch.Tensor:
        shape = (*batch_shape, *self.log_alpha.shape)
        u = torch.rand(shape, generator=generator, device=self.log_alpha.device)
        u = u.clamp(EPS, 1.0 - EPS)
        s = torch.sigmoid((torch.log(u) - torch.log1p(-u) + self.log_alpha) / self.temperature)
        return (s * (self.hi - self.lo) + self.lo).clamp(0.0, 1.0)

    def deterministic(self) -> torch.Tensor:
        return (torch.sigmoid(self.log_alpha) * (self.hi - self.lo) + self.lo).clamp(0.0, 1.0)

    def prob_nonzero(self) -> torch.Tensor:
        return torch.sigmoid(self.log_alpha - self.temperature * math.log(-self.lo / self.hi))

    def expected_l0(self) -> torch.Tensor:
        return self.prob_nonzero().sum()


class PolyL0Actor(nn.Module):
    """Deterministic sparse polynomial policy, an "ensemble" of one: obs (B, n) -> (1, B, act_dim).

    Output is the pre-tanh action (the agent applies tanh). `forward(obs)` uses the test-time
    gate; `forward(obs, sample=True, generator=g)` samples one gate mask for the whole batch
    (training).
    """

    def __init__(self, n: int, obs_dim: int, out_dim: int, spec: dict, *, generator=None):
        super().__init__()
        if n != 1:
            raise ValueError(f"a poly actor is a single network, got ensemble size {n}")
        self.n = 1
        self.features = PolyFeatures(obs_dim, int(spec["degree"]))
        f = self.features.n_features
        self.weight = nn.Parameter(torch.empty(f, out_dim))
        with torch.no_grad():
            bound = 1.0 / math.sqrt(f)
            self.weight.uniform_(-bound, bound, generator=generator)
        self.gate = L0Gate((f, out_dim), spec["drop_rate"], spec["temperature"], spec["stretch"])
        self.l0_weight_decay = float(spec["l0_weight_decay"])
        self.l0_penalty = float(spec["l0_penalty"])

    def forward(self, obs: torch.Tensor, idx: slice | None = None, *, sample: bool = False,
                generator: torch.Generator | None = None) -> torch.Tensor:
        phi = self.features(obs)
        if sample:
            gates = self.gate.sample((), generator)  # (F, A), shared across the batch
        else:
            gates = self.gate.deterministic()
        out = phi @ (self.weight * gates)
        return out.unsqueeze(0)

    def regularization(self) -> torch.Tensor:
        """l0_penalty * (expected L0 + gate-weighted 0.5 * l0_weight_decay * Xi^2)."""
        p = self.gate.prob_nonzero()
        return self.l0_penalty * (p * (1.0 + 0.5 * self.l0_weight_decay * self.weight.pow(2))).sum()

    def expected_l0(self) -> torch.Tensor:
        return self.gate.expected_l0()
