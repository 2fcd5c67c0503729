"""Ensembles of linear layers and MLPs over stacked parameters.

An ensemble of N members is one batched computation: every layer holds its weights as one
(N, in, out) tensor and applies them with `torch.baddbmm`, never a Python loop over members.
A single network (a TD3 actor) is simply an ensemble of one; TD3's twin critics are an ensemble
of two.

Shapes: inputs are (N, B, in) (one input per member) or (B, in) (shared by all members, expanded
without a copy); outputs are (N, B, out). `idx` (a slice) restricts a call to some members, e.g.
TD3's actor step evaluates only the first twin critic.
"""
from __future__ import annotations

import math

import torch
from torch import nn


class EnsembleLinear(nn.Module):
    """N independent affine maps y_n = x_n W_n + b_n, stored as (N, in, out) and (N, 1, out).

    Initialisation per member as torch.nn.Linear (U(+-1/sqrt(in)) for weight and bias), unless
    `bound`/`bias_bound` are given (the hypernetwork heads).
    """

    def __init__(self, n: int, in_features: int, out_features: int, *,
                 generator: torch.Generator | None = None,
                 bound: float | None = None, bias_bound: float | None = None):
        super().__init__()
        self.n, self.in_features, self.out_features = n, in_features, out_features
        self.weight = nn.Parameter(torch.empty(n, in_features, out_features))
        self.bias = nn.Parameter(torch.empty(n, 1, out_features))
        default = 1.0 / math.sqrt(in_features) if in_features > 0 else 0.0
        bound = default if bound is None else bound
        bias_bound = default if bias_bound is None else bias_bound
        with torch.no_grad():
            self.weight.uniform_(-bound, bound, generator=generator)
            if bias_bound > 0:
                self.bias.uniform_(-bias_bound, bias_bound, generator=generator)
            else:
                self.bias.zero_()

    def forward(self, x: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        w, b = (self.weight, self.bias) if idx is None else (self.weight[idx], self.bias[idx])
        if x.dim() == 2:
            x = x.unsqueeze(0).expand(w.shape[0], *x.shape)
        if self.out_features == 1:  # a critic's output layer: bmm with one column is slow on CPU
            return (x * w.transpose(1, 2)).sum(-1, keepdim=True) + b
        return torch.baddbmm(b, x, w)

    def extra_repr(self) -> str:
        return f"n={self.n}, in={self.in_features}, out={self.out_features}"


class EnsembleMLP(nn.Module):
    """N MLPs in -> hidden... -> out with ReLU between layers (no output activation)."""

    def __init__(self, n: int, in_dim: int, hidden: list[int], out_dim: int, *,
                 generator: torch.Generator | None = None,
                 last_bound: float | None = None):
        super().__init__()
        self.n, self.in_dim, self.out_dim, self.hidden = n, in_dim, out_dim, list(hidden)
        widths = [in_dim, *hidden, out_dim]
        layers = []
        for i, (a, b) in enumerate(zip(widths[:-1], widths[1:])):
            last = i == len(widths) - 2
            layers.append(EnsembleLinear(n, a, b, generator=generator,
                                         bound=last_bound if last else None,
                                         bias_bound=last_bound if last else None))
        self.layers = nn.ModuleList(layers)

    def forward(self, x: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        last = len(self.layers) - 1
        for i, layer in enumerate(self.layers):
            x = layer(x, idx)
            if i < last:
                x = torch.relu_(x)  # in place: the output is fresh; its backward needs only inputs
        return x


class MLPActor(nn.Module):
    """Ensemble actor: obs (B, obs_dim) -> raw outputs (N, B, out_dim)."""

    def __init__(self, n: int, obs_dim: int, out_dim: int, spec: dict, *,
                 generator: torch.Generator | None = None):
        super().__init__()
        self.n = n
        self.net = EnsembleMLP(n, obs_dim, spec["hidden"], out_dim, generator=generator)

    def forward(self, obs: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        return self.net(obs, idx)


class MLPCritic(nn.Module):
    """Ensemble critic Q_n(obs, a).

    `obs` (B, obs_dim) shared by the members; `act` (N or 1, K, B, act_dim): K candidate actions
    per observation, one set per member (or one set broadcast to all members). Returns (N, K, B).
    """

    def __init__(self, n: int, obs_dim: int, act_dim: int, spec: dict, *,
                 generator: torch.Generator | None = None):
        super().__init__()
        self.n, self.obs_dim, self.act_dim = n, obs_dim, act_dim
        self.net = EnsembleMLP(n, obs_dim + act_dim, spec["hidden"], 1, generator=generator)

    def forward(self, obs: torch.Tensor, act: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        n = self.n if idx is None else len(range(self.n)[idx])
        _, k, b, _ = act.shape
        act = act.expand(n, k, b, self.act_dim)
        x = torch.cat([obs.expand(n, k, b, self.obs_dim), act], dim=-1)
        return self.net(x.reshape(n, k * b, -1), idx).view(n, k, b)
