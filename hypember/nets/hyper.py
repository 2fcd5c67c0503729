"""Hypernetworks (PROTOCOL section 3), ensemble-vectorised.

The hypernetwork maps the whole observation z = [s, mu] through a trunk

    z -> Linear(w1) -> `blocks` residual blocks -> Linear(w2) -> blocks -> ...

(block: x + Linear(ReLU(Linear(ReLU(x))))) to an embedding e, as the authors' Meta_Embedding does:
each stage's Linear output goes to the blocks as a pre-activation (the block's own first ReLU is
its activation) and the embedding is the last block's output. With `blocks: 0` (only our smaller
scales; the authors' trunk always has blocks) every trunk Linear is followed by a ReLU instead, so
the trunk stays non-linear rather than collapsing into one affine map. Trunk weights (blocks
included) U(+-1/(2 sqrt(fan_in))) as in the authors' init_layers, trunk biases as
torch.nn.Linear (U(+-1/sqrt(fan_in))). One head per generated layer
maps e to that layer's weight W (out*in), bias b (out) and scale s = 1 + Linear(e) (out). The
generated network applies y = s * (W x) + b per sample, ReLU between generated layers; its input
is z (plus the action for a critic). Head weights U(+-0.05) for every generated layer but the last
(the paper/code: the first layer; middle layers, if any, are our choice), U(+-0.008) for the last,
head biases zero.

All N members of an ensemble are one computation over stacked (N, ...) parameters; the generated
layer is a batched matrix product over the N*B samples.
"""
from __future__ import annotations

import math

import torch
from torch import nn

from .mlp import EnsembleLinear

HEAD_BOUND_FIRST = 0.05
HEAD_BOUND_LAST = 0.008


def _trunk_bound(fan_in: int) -> float:
    """The authors' trunk weight init: U(+-1/(2 sqrt(fan_in)))."""
    return 0.5 / math.sqrt(fan_in)


class ResidualBlock(nn.Module):
    def __init__(self, n: int, width: int, *, generator=None):
        super().__init__()
        # weights as the authors' trunk, biases torch.nn.Linear's default (bias_bound None)
        self.fc1 = EnsembleLinear(n, width, width, generator=generator, bound=_trunk_bound(width))
        self.fc2 = EnsembleLinear(n, width, width, generator=generator, bound=_trunk_bound(width))

    def forward(self, x, idx=None):
        return x + self.fc2(torch.relu_(self.fc1(torch.relu(x), idx)), idx)  # x itself is kept


class HyperNet(nn.Module):
    """N hypernetworks z (B, z_dim) -> parameters of N generated nets x_dim -> generated -> out_dim."""

    def __init__(self, n: int, z_dim: int, x_dim: int, out_dim: int, spec: dict, *,
                 generator: torch.Generator | None = None):
        super().__init__()
        self.n, self.z_dim, self.x_dim, self.out_dim = n, z_dim, x_dim, out_dim
        trunk, blocks, generated = list(spec["trunk"]), int(spec["blocks"]), list(spec["generated"])
        layers = []
        width_in = z_dim
        for width in trunk:
            stage = nn.ModuleList([EnsembleLinear(n, width_in, width, generator=generator,
                                                  bound=_trunk_bound(width_in))])
            stage.extend(ResidualBlock(n, width, generator=generator) for _ in range(blocks))
            layers.append(stage)
            width_in = width
        self.trunk = nn.ModuleList(layers)
        self.embed_dim = width_in
        widths = [x_dim, *generated, out_dim]
        self.shapes = list(zip(widths[1:], widths[:-1]))  # (out, in) of every generated layer
        heads = []
        for i, (o, k) in enumerate(self.shapes):
            last = i == len(self.shapes) - 1
            bound = HEAD_BOUND_LAST if last else HEAD_BOUND_FIRST
            heads.append(EnsembleLinear(n, self.embed_dim, o * k + 2 * o, generator=generator,
                                        bound=bound, bias_bound=0.0))
        self.heads = nn.ModuleList(heads)

    def embed(self, z: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        x = z
        for stage in self.trunk:
            x = stage[0](x, idx)
            if len(stage) == 1:  # blocks: 0 (see the module docstring)
                x = torch.relu_(x)  # in place, as EnsembleMLP
            for block in stage[1:]:
                x = block(x, idx)
        return x

    def generate(self, z: torch.Tensor, idx: slice | None = None):
        """[(W (N,B,out,in), b (N,B,out), s (N,B,out)) per generated layer]."""
        e = self.embed(z, idx)
        params = []
        for (o, k), head in zip(self.shapes, self.heads):
            # split (one concatenation in backward), not slicing (a zero-filled full-size
            # gradient per slice)
            w, b, s = head(e, idx).split([o * k, o, o], dim=-1)
            params.append((w.unflatten(-1, (o, k)), b, 1.0 + s))
        return params

    @staticmethod
    def apply_generated(params, x: torch.Tensor) -> torch.Tensor:
        """x (N, B, K, x_dim): K inputs per sample -> (N, B, K, out_dim)."""
        last = len(params) - 1
        for i, (w, b, s) in enumerate(params):
            n, bsz, o, k = w.shape
            kk = x.shape[2]
            if kk == 1 or o <= 4:  # matrix-vector products: elementwise is faster than bmm
                wx = (w.unsqueeze(2) * x.unsqueeze(3)).sum(-1)
            else:
                wx = torch.bmm(x.reshape(n * bsz, kk, k),
                               w.reshape(n * bsz, o, k).transpose(1, 2)).view(n, bsz, kk, o)
            x = s.unsqueeze(2) * wx + b.unsqueeze(2)
            if i < last:
                x = torch.relu_(x)
        return x


class HyperActor(nn.Module):
    """obs (B, obs_dim) -> raw outputs (N, B, out_dim); hypernetwork input and generated input: z."""

    def __init__(self, n: int, obs_dim: int, out_dim: int, spec: dict, *, generator=None):
        super().__init__()
        self.n = n
        self.net = HyperNet(n, obs_dim, obs_dim, out_dim, spec, generator=generator)

    def forward(self, obs: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        params = self.net.generate(obs, idx)
        n = params[0][0].shape[0]
        x = obs.expand(n, *obs.shape).unsqueeze(2)
        return self.net.apply_generated(params, x).squeeze(2)


class HyperCritic(nn.Module):
    """Q_n(z, a): the hypernetwork sees z, the generated net sees [z, a].

    `act` (N or 1, K, B, act_dim) -> (N, K, B). The weights are generated once per member and
    observation, so evaluating K candidate actions costs only K passes of the small generated net.
    """

    def __init__(self, n: int, obs_dim: int, act_dim: int, spec: dict, *, generator=None):
        super().__init__()
        self.n, self.obs_dim, self.act_dim = n, obs_dim, act_dim
        self.net = HyperNet(n, obs_dim, obs_dim + act_dim, 1, spec, generator=generator)

    def forward(self, obs: torch.Tensor, act: torch.Tensor, idx: slice | None = None) -> torch.Tensor:
        params = self.net.generate(obs, idx)
        n = params[0][0].shape[0]
        _, k, b, _ = act.shape
        act = act.expand(n, k, b, self.act_dim).transpose(1, 2)  # (N, B, K, A)
        x = torch.cat([obs.unsqueeze(1).expand(n, b, k, self.obs_dim), act], dim=-1)
        return self.net.apply_generated(params, x).squeeze(-1).transpose(1, 2)
