"""Networks: formulas against hand computations, vectorised ensembles against per-member loops."""
from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F

from hypember.nets import (
    EnsembleMLP,
    HyperActor,
    HyperCritic,
    HyperNet,
    L0Gate,
    MLPCritic,
    PolyFeatures,
    PolyL0Actor,
    check_spec,
    make_actor,
    make_critic,
    n_features,
)

torch.set_default_dtype(torch.float32)
TOL = dict(atol=1e-5, rtol=1e-5)


def gen(seed=0):
    return torch.Generator().manual_seed(seed)


# ---------------------------------------------------------------- per-member reference loops
def ref_linear(layer, n, x):
    """One member's affine map with its own leaf copies of the parameters."""
    return F.linear(x, layer[0].T, layer[1][0])


def member_params(module, n):
    """Per-member leaf copies of an ensemble module's parameters: {name: tensor}."""
    return {name: p[n].detach().clone().requires_grad_(True) for name, p in module.named_parameters()}


def ref_mlp(params, prefix, n_layers, x):
    for i in range(n_layers):
        w, b = params[f"{prefix}layers.{i}.weight"], params[f"{prefix}layers.{i}.bias"]
        x = F.linear(x, w.T, b[0])
        if i < n_layers - 1:
            x = torch.relu(x)
    return x


def ref_hyper(params, net: HyperNet, z, x):
    """One member of a hypernetwork, sample by sample: y = s * (W x) + b."""
    def lin(name, v):
        return F.linear(v, params[f"{name}.weight"].T, params[f"{name}.bias"][0])

    e = z
    for si, stage in enumerate(net.trunk):
        e = lin(f"trunk.{si}.0", e)  # a pre-activation, as in the authors' trunk ...
        if len(stage) == 1:
            e = torch.relu(e)  # ... except without blocks (ours: else the trunk is affine)
        for bi in range(1, len(stage)):
            p = f"trunk.{si}.{bi}"
            e = e + lin(f"{p}.fc2", torch.relu(lin(f"{p}.fc1", torch.relu(e))))
    outs = []
    for j in range(z.shape[0]):
        h = x[j]
        for li, (o, k) in enumerate(net.shapes):
            head = lin(f"heads.{li}", e[j])
            w = head[: o * k].reshape(o, k)
            b = head[o * k: o * k + o]
            s = 1.0 + head[o * k + o:]
            h = s * (w @ h) + b
            if li < len(net.shapes) - 1:
                h = torch.relu(h)
        outs.append(h)
    return torch.stack(outs)


def grads_of(module):
    return {name: p.grad.clone() for name, p in module.named_parameters()}


# ---------------------------------------------------------------- tests
def test_ensemble_mlp_matches_member_loop_forward_and_gradients():
    n, b, d, hidden, out = 4, 7, 5, [16, 12], 3
    net = EnsembleMLP(n, d, hidden, out, generator=gen())
    x = torch.randn(b, d)
    coef = torch.randn(n, b, out)
    y = net(x)
    (y * coef).sum().backward()
    g = grads_of(net)
    for m in range(n):
        params = member_params(net, m)
        ym = ref_mlp(params, "", 3, x)
        torch.testing.assert_close(y[m], ym, **TOL)
        (ym * coef[m]).sum().backward()
        for name, p in params.items():
            torch.testing.assert_close(g[name][m], p.grad, **TOL)


def test_mlp_critic_candidates_and_member_slice():
    n, b, od, ad, k = 3, 6, 4, 2, 5
    crit = MLPCritic(n, od, ad, {"hidden": [8, 8]}, generator=gen())
    obs, act = torch.randn(b, od), torch.randn(1, k, b, ad)
    q = crit(obs, act)
    assert q.shape == (n, k, b)
    for m in range(n):
        params = member_params(crit, m)
        for c in range(k):
            ref = ref_mlp(params, "net.", 3, torch.cat([obs, act[0, c]], -1))[:, 0]
            torch.testing.assert_close(q[m, c], ref, **TOL)
    torch.testing.assert_close(crit(obs, act, idx=slice(0, 1)), q[:1], **TOL)


@pytest.mark.parametrize("blocks,trunk,generated", [(0, [16], [8]), (2, [8, 12], [6, 5])])
def test_hyper_ensemble_matches_member_loop_forward_and_gradients(blocks, trunk, generated):
    n, b, zd, ad = 3, 4, 5, 2
    spec = {"trunk": trunk, "blocks": blocks, "generated": generated}
    crit = HyperCritic(n, zd, ad, spec, generator=gen(1))
    with torch.no_grad():  # make every bias non-zero so the test sees them
        for p in crit.parameters():
            p.add_(0.01 * torch.randn_like(p))
    z, a = torch.randn(b, zd), torch.randn(n, 1, b, ad)
    coef = torch.randn(n, 1, b)
    q = crit(z, a)
    (q * coef).sum().backward()
    g = grads_of(crit)
    for m in range(n):
        params = {k[len("net."):]: v for k, v in member_params(crit, m).items()}
        qm = ref_hyper(params, crit.net, z, torch.cat([z, a[m, 0]], -1))[:, 0]
        torch.testing.assert_close(q[m, 0], qm, **TOL)
        (qm * coef[m, 0]).sum().backward()
        for name, p in params.items():
            torch.testing.assert_close(g["net." + name][m], p.grad, **TOL)


def test_hyper_actor_matches_member_loop():
    n, b, zd, out = 2, 5, 4, 6
    actor = HyperActor(n, zd, out, {"trunk": [8, 8], "blocks": 1, "generated": [7]}, generator=gen())
    z = torch.randn(b, zd)
    y = actor(z)
    for m in range(n):
        params = {k[len("net."):]: v for k, v in member_params(actor, m).items()}
        torch.testing.assert_close(y[m], ref_hyper(params, actor.net, z, z), **TOL)


def test_hyper_critic_candidates_equal_separate_calls():
    crit = HyperCritic(3, 4, 2, {"trunk": [8], "blocks": 0, "generated": [8]}, generator=gen())
    obs, act = torch.randn(5, 4), torch.randn(1, 4, 5, 2)
    q = crit(obs, act)
    for c in range(4):
        torch.testing.assert_close(q[:, c], crit(obs, act[:, c:c + 1])[:, 0], **TOL)


def test_generated_layer_is_s_times_Wx_plus_b():
    """One generated layer (generated: []): y = s * (W x) + b with W, b, s read off the head."""
    net = HyperNet(1, 3, 3, 2, {"trunk": [4], "blocks": 0, "generated": []}, generator=gen())
    with torch.no_grad():
        net.heads[0].bias.copy_(torch.randn_like(net.heads[0].bias))
    z = torch.tensor([[0.5, -1.0, 2.0]])
    e = torch.relu(z @ net.trunk[0][0].weight[0] + net.trunk[0][0].bias[0])
    h = (e @ net.heads[0].weight[0] + net.heads[0].bias[0])[0]  # 2*3 + 2 + 2 outputs
    w, b, s = h[:6].reshape(2, 3), h[6:8], 1.0 + h[8:10]
    want = s * (w @ z[0]) + b
    y = net.apply_generated(net.generate(z), z[None, :, None, :])[0, 0, 0]
    torch.testing.assert_close(y, want, **TOL)
    hand = torch.stack([s[i] * sum(w[i, j] * z[0, j] for j in range(3)) + b[i] for i in range(2)])
    torch.testing.assert_close(y, hand, **TOL)


def test_hyper_trunk_feeds_the_pre_activation_to_the_blocks():
    """The authors' Meta_Embedding: Linear -> ResBlocks (each starting with a ReLU) -> Linear ...,
    no ReLU after a Linear; so a negative pre-activation reaches the embedding through the skip."""
    net = HyperNet(1, 2, 2, 1, {"trunk": [3], "blocks": 1, "generated": []}, generator=gen())
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
        net.trunk[0][0].bias.copy_(torch.tensor([[-1.0, 2.0, -3.0]]))
    torch.testing.assert_close(net.embed(torch.zeros(4, 2))[0], torch.tensor([[-1.0, 2.0, -3.0]] * 4))
    flat = HyperNet(1, 2, 2, 1, {"trunk": [3], "blocks": 0, "generated": []}, generator=gen())
    with torch.no_grad():
        for p in flat.parameters():
            p.zero_()
        flat.trunk[0][0].bias.copy_(torch.tensor([[-1.0, 2.0, -3.0]]))
    torch.testing.assert_close(flat.embed(torch.zeros(1, 2))[0], torch.tensor([[0.0, 2.0, 0.0]]))


def test_hyper_trunk_initialisation_is_the_authors():
    """Trunk and block weights U(+-1/(2 sqrt(fan_in))), biases U(+-1/sqrt(fan_in))."""
    net = HyperNet(4, 9, 9, 2, {"trunk": [64, 128], "blocks": 1, "generated": [8]}, generator=gen())
    for layer, fan_in in [(net.trunk[0][0], 9), (net.trunk[0][1].fc1, 64), (net.trunk[1][0], 64),
                          (net.trunk[1][1].fc2, 128)]:
        bound = 0.5 / math.sqrt(fan_in)
        assert 0.9 * bound < layer.weight.abs().max() <= bound
        assert layer.bias.abs().max() > bound  # the default bias bound is twice as wide
        assert layer.bias.abs().max() <= 2 * bound


def test_hyper_head_initialisation():
    net = HyperNet(2, 9, 17, 1, {"trunk": [64], "blocks": 0, "generated": [32]}, generator=gen())
    first, last = net.heads
    assert first.weight.abs().max() <= 0.05 and first.weight.abs().max() > 0.045
    assert last.weight.abs().max() <= 0.008 and last.weight.abs().max() > 0.007
    assert torch.all(first.bias == 0) and torch.all(last.bias == 0)
    assert first.weight.shape == (2, 64, 32 * 17 + 2 * 32)
    _, _, s = net.generate(torch.zeros(1, 9))[0]
    assert s.shape == (2, 1, 32)


def test_poly_feature_count_and_values():
    assert n_features(9, 2) == 55
    feats = PolyFeatures(9, 2)
    assert feats.n_features == 55
    z = torch.arange(1.0, 10.0)
    phi = feats(z[None])[0]
    assert phi.shape == (55,)
    assert phi[0] == 1 and torch.equal(phi[1:10], z)
    # degree 2, i <= j: z0z0, z0z1, ..., z0z8, z1z1, ...
    assert phi[10] == 1 * 1 and phi[11] == 1 * 2 and phi[18] == 1 * 9 and phi[19] == 2 * 2
    assert phi[-1] == 81
    assert PolyFeatures(5, 2).n_features == 21 and PolyFeatures(2, 3).n_features == 10
    names = feats.names([f"s{i}" for i in range(8)] + ["mu"])
    assert names[:2] == ["1", "s0"] and names[-1] == "mu*mu"


def test_l0_gate_test_time_and_expected_l0():
    gate = L0Gate((5,), drop_rate=0.2, temperature=2 / 3, stretch=(-0.1, 1.1))
    # initial log_alpha = log(0.8 / 0.2): test-time gate sigmoid(.)*1.2 - 0.1 = 0.8*1.2 - 0.1
    assert torch.allclose(gate.log_alpha, torch.full((5,), math.log(4.0)))
    torch.testing.assert_close(gate.deterministic(), torch.full((5,), 0.86))
    with torch.no_grad():
        gate.log_alpha.copy_(torch.tensor([-5.0, 0.0, 0.5, 5.0, math.log(4.0)]))
    torch.testing.assert_close(gate.deterministic(),
                               torch.tensor([0.0, 0.5, 0.6469512, 1.0, 0.86]), **TOL)
    # P(gate != 0) = sigmoid(log_alpha - beta log(-lo/hi))
    p = torch.tensor([0.0322516, 0.8318222, 0.8907667, 0.9986396, 0.9518869])
    torch.testing.assert_close(gate.prob_nonzero(), p, **TOL)
    torch.testing.assert_close(gate.expected_l0(), p.sum(), **TOL)


def test_l0_gate_training_samples():
    gate = L0Gate((3,), drop_rate=0.2, temperature=2 / 3, stretch=(-0.1, 1.1))
    s = gate.sample((20000,), gen())
    assert s.shape == (20000, 3) and s.min() == 0 and s.max() == 1
    # the fraction of exact zeros is 1 - P(gate != 0)
    frac_zero = (s == 0).float().mean().item()
    assert abs(frac_zero - (1 - gate.prob_nonzero()[0].item())) < 0.01
    assert torch.equal(gate.sample((4,), gen(3)), gate.sample((4,), gen(3)))


POLY_SPEC = {"degree": 2, "drop_rate": 0.2, "temperature": 2 / 3, "stretch": [-0.1, 1.1],
             "l0_weight_decay": 1e-5, "l0_penalty": 1e-3, "adamw_weight_decay": 0.01}


def test_poly_actor_gates_and_regularizer():
    spec = dict(POLY_SPEC, l0_weight_decay=0.5, l0_penalty=2e-3)
    actor = PolyL0Actor(1, 3, 2, spec, generator=gen())
    obs = torch.randn(6, 3)
    phi = PolyFeatures(3, 2)(obs)
    torch.testing.assert_close(actor(obs)[0], phi @ (actor.weight * 0.86), **TOL)
    assert actor(obs, sample=True, generator=gen()).shape == (1, 6, 2)
    p = actor.gate.prob_nonzero()
    # the authors' L0Dense: reg_coeff * sum P(gate != 0) (lamba 1 + 0.5 weight_decay Xi^2),
    # so the L2 term is scaled by the penalty coefficient too
    want = 2e-3 * (p * (1.0 + 0.5 * 0.5 * actor.weight ** 2)).sum()
    torch.testing.assert_close(actor.regularization(), want)
    assert actor.regularization().item() != pytest.approx(
        (p * (2e-3 + 0.5 * 0.5 * actor.weight ** 2)).sum().item(), rel=1e-3)


def test_poly_gate_mask_is_shared_across_the_batch():
    """Training (sample=True): one mask per call for the whole batch (the authors' L0Dense with
    local_rep=False), so equal observations give equal actions, and the action is
    Theta(z) (Xi * Z) with the Z a same-seeded gate draw gives."""
    actor = PolyL0Actor(1, 3, 2, POLY_SPEC, generator=gen())
    obs = torch.randn(1, 3).expand(64, 3)
    out = actor(obs, sample=True, generator=gen(7))[0]
    assert torch.equal(out, out[:1].expand_as(out))
    mask = actor.gate.sample((), gen(7))
    assert mask.shape == (10, 2) and not torch.all(mask == mask[0, 0])
    torch.testing.assert_close(out, PolyFeatures(3, 2)(obs) @ (actor.weight * mask), **TOL)
    other = actor(obs, sample=True, generator=gen(8))[0]
    assert not torch.equal(out, other)  # another call, another mask
    with pytest.raises(ValueError, match="single network"):
        PolyL0Actor(2, 3, 2, POLY_SPEC)


def test_factory_and_spec_errors():
    a = make_actor({"type": "mlp", "hidden": [8]}, 2, 3, 4, gen())
    assert a(torch.zeros(5, 3)).shape == (2, 5, 4)
    c = make_critic({"type": "hyper", "trunk": [8], "blocks": 0, "generated": [4]}, 2, 3, 1, gen())
    assert c(torch.zeros(5, 3), torch.zeros(2, 1, 5, 1)).shape == (2, 1, 5)
    with pytest.raises(ValueError, match=r"critic\.type"):
        make_critic({"type": "poly"}, 2, 3, 1)
    with pytest.raises(ValueError, match=r"actor\.hidden"):
        check_spec({"type": "mlp", "hidden": [8, 0]}, "actor", ("mlp",))
    with pytest.raises(ValueError, match=r"'actor': 'trunk' is a required property"):
        check_spec({"type": "hyper", "blocks": 0, "generated": []}, "actor", ("hyper",))
    with pytest.raises(ValueError, match=r"'actor': .*'width' was unexpected"):
        check_spec({"type": "mlp", "hidden": [8], "width": 3}, "actor", ("mlp",))
    with pytest.raises(ValueError, match=r"actor\.drop_rate"):
        check_spec({"type": "poly", "degree": 2, "drop_rate": 1.5, "temperature": 0.5,
                    "stretch": [-0.1, 1.1], "l0_weight_decay": 0, "l0_penalty": 0,
                    "adamw_weight_decay": 0.01}, "actor", ("poly",))
    with pytest.raises(ValueError, match=r"actor\.adamw_weight_decay"):
        check_spec({"type": "poly", **{**POLY_SPEC, "adamw_weight_decay": -0.01}}, "actor", ("poly",))
    with pytest.raises(ValueError, match=r"'actor\.stretch\.1': 0.9 is less than or equal to the minimum of 1"):
        check_spec({"type": "poly", **{**POLY_SPEC, "stretch": [-0.1, 0.9]}}, "actor", ("poly",))
