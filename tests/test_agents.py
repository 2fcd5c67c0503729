"""Agents: API, formulas on constructed ensembles, checkpoints, bad input."""
from __future__ import annotations

import io
import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch

from hypember import agents, runtime
from hypember.agents import select

OBS = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
ACT = gym.spaces.Box(np.array([0.0, -1.0], np.float32), np.array([3.0, 1.0], np.float32))

NETS = {
    "td3": ({"type": "mlp", "hidden": [16, 16]}, {"type": "mlp", "hidden": [16, 16]}),
    "hyperl": ({"type": "hyper", "trunk": [16], "blocks": 1, "generated": [8]},
               {"type": "hyper", "trunk": [16], "blocks": 1, "generated": [8]}),
    "polyl0_td3": ({"type": "poly", "degree": 2, "drop_rate": 0.2, "temperature": 2 / 3,
                    "stretch": [-0.1, 1.1], "l0_weight_decay": 1e-5, "l0_penalty": 1e-3,
                    "adamw_weight_decay": 0.01},
                   {"type": "mlp", "hidden": [16, 16]}),
    "sunrise": ({"type": "mlp", "hidden": [16, 16]}, {"type": "mlp", "hidden": [16, 16]}),
    "hypember": ({"type": "hyper", "trunk": [16, 24], "blocks": 1, "generated": [8]},
                 {"type": "hyper", "trunk": [16, 24], "blocks": 1, "generated": [8]}),
}


def hparams(name, **extra):
    actor, critic = NETS[name]
    hp = {"gamma": 0.99, "tau": 0.005, "policy_delay": 2, "obs_squash": None, "actor": actor,
          "critic": critic, "critic_loss": "huber", "actor_lr": 1e-3, "critic_lr": 1e-3}
    if not agents.is_ensemble(name):
        hp.update(family="td3", explore_noise=0.1, target_noise=0.2, noise_clip=0.5)
    else:
        hp.update(family="sunrise", target_delay=2, ensemble_size=3, alpha_lr=1e-4, init_alpha=0.1,
                  log_std_bounds=[-10.0, 2.0], ucb_eta=5.0, bellman_temperature=20.0)
    hp.update(extra)
    return hp


def make(name, **extra):
    return agents.make(name, OBS, ACT, **hparams(name, **extra))


def batch(b=32, seed=0):
    rng = np.random.default_rng(seed)
    return {"obs": rng.normal(size=(b, 3)).astype(np.float32),
            "action": rng.uniform(ACT.low, ACT.high, (b, 2)).astype(np.float32),
            "reward": rng.normal(size=b).astype(np.float32),
            "next_obs": rng.normal(size=(b, 3)).astype(np.float32),
            "terminated": (rng.uniform(size=b) < 0.1).astype(np.float32)}


# ------------------------------------------------------------------ formulas
def test_bellman_weight_hand_values():
    std = torch.tensor([0.0, 0.05, 1.0, 100.0])
    w = select.bellman_weight(std, 20.0)
    # sigmoid(0) + .5 = 1; sigmoid(-1) + .5 = 0.7689414; sigmoid(-20) + .5 ~ 0.5
    torch.testing.assert_close(w, torch.tensor([1.0, 0.7689414, 0.5000000021, 0.5]))


def test_ensemble_std_is_population_std():
    q = torch.tensor([[1.0], [2.0], [3.0]])
    torch.testing.assert_close(select.ensemble_std(q), torch.tensor([math.sqrt(2 / 3)]))


def test_huber_and_mse_losses_hand_values():
    agent = make("hypember")
    q = torch.tensor([[0.5, 3.0], [0.0, -2.0]])
    y = torch.zeros(2, 2)
    w = torch.tensor([[1.0, 0.5], [0.5, 1.0]])
    # huber(0.5)=0.125, huber(3)=2.5, huber(0)=0, huber(2)=1.5; member means then sum
    want = (1.0 * 0.125 + 0.5 * 2.5) / 2 + (0.5 * 0.0 + 1.0 * 1.5) / 2
    assert agent.critic_loss(q, y, w).item() == pytest.approx(want)
    mse = make("sunrise", critic_loss="mse")
    assert mse.critic_loss(q, y).item() == pytest.approx((0.25 + 9) / 2 + (0 + 4) / 2)


class FakeActor(torch.nn.Module):
    """N actors with fixed tanh-means `means` (N,) for a 1-D action, log-std at its minimum."""

    def __init__(self, means):
        super().__init__()
        self.means = torch.tensor(means)

    def forward(self, obs, idx=None):
        n, b = len(self.means), obs.shape[0]
        mean = torch.atanh(self.means).view(n, 1, 1).expand(n, b, 1)
        return torch.cat([mean, torch.full_like(mean, -100.0)], -1)


class FakeCritic(torch.nn.Module):
    """Q_j(s, a) = k_j a + c_j."""

    def __init__(self, k, c):
        super().__init__()
        self.k, self.c = torch.tensor(k), torch.tensor(c)

    def forward(self, obs, act, idx=None):
        return self.k.view(-1, 1, 1) * act[..., 0] + self.c.view(-1, 1, 1)


SPACE1 = gym.spaces.Box(-2.0, 2.0, (1,), np.float32)


def constructed_agent(c):
    hp = hparams("sunrise", bellman_temperature=1.0, gamma=0.5)
    agent = agents.make("sunrise", gym.spaces.Box(-1, 1, (1,), np.float32), SPACE1, **hp)
    agent.actor = FakeActor([0.5, -0.2, 0.9])
    agent.critic = agent.critic_target = FakeCritic([1.0, 2.0, 3.0], c)
    return agent


def test_ucb_and_ua_selection_constructed_ensemble():
    """Candidates a = (0.5, -0.2, 0.9); Q_j = k_j a + c_j with k = (1, 2, 3), so Q_mean = 2a + mean c.

    c = (1, 0, -1): Q_std = |a - 1| sqrt(2/3) = (0.408, 0.980, 0.082): mean + 5 std picks -0.2,
    mean + 0 std picks 0.9.  c = (-1, 0, 1): Q_std = |a + 1| sqrt(2/3) = (1.225, 0.653, 1.551):
    mean - 0 std picks 0.9, mean - 2 std picks 0.9 (-1.303 vs -1.449, -1.706), mean - 3 std
    picks -0.2 (-2.360 vs -2.674, -2.854)."""
    cands = torch.tensor([0.5, -0.2, 0.9]).view(3, 1, 1)
    ucb_q = FakeCritic([1.0, 2.0, 3.0], [1.0, 0.0, -1.0])(None, cands[None])
    assert select.ucb_select(cands, ucb_q, 5.0).item() == pytest.approx(-0.2)
    assert select.ucb_select(cands, ucb_q, 0.0).item() == pytest.approx(0.9)
    ua_q = FakeCritic([1.0, 2.0, 3.0], [-1.0, 0.0, 1.0])(None, cands[None])
    assert select.ua_select(cands, ua_q, 0.0).item() == pytest.approx(0.9)
    assert select.ua_select(cands, ua_q, 2.0).item() == pytest.approx(0.9)
    assert select.ua_select(cands, ua_q, 3.0).item() == pytest.approx(-0.2)
    assert select.mean_select(cands).item() == pytest.approx(0.4)

    obs = np.zeros((4, 1), np.float32)  # actions come back rescaled to the Box [-2, 2]
    ucb = constructed_agent([1.0, 0.0, -1.0])
    np.testing.assert_allclose(ucb.act(obs, "explore"), np.full((4, 1), -0.4), atol=1e-3)
    ucb.ucb_eta = 0.0
    np.testing.assert_allclose(ucb.act(obs, "explore"), np.full((4, 1), 1.8), atol=1e-3)
    ua = constructed_agent([-1.0, 0.0, 1.0])
    np.testing.assert_allclose(ua.act(obs, "ua", lam=0.0), np.full((4, 1), 1.8), atol=1e-5)
    np.testing.assert_allclose(ua.act(obs, "ua", lam=2.0), np.full((4, 1), 1.8), atol=1e-5)
    np.testing.assert_allclose(ua.act(obs, "ua", lam=3.0), np.full((4, 1), -0.4), atol=1e-5)
    np.testing.assert_allclose(ua.act(obs, "mean"), np.full((4, 1), 0.8), atol=1e-5)


def test_weighted_bellman_target_constructed_ensemble():
    """Next actions a'_i = (0.5, -0.2, 0.9) (the SAC noise set to 0), c = (1, 0, -1):
    std_j Qbar_j(s', a'_i) = |a'_i - 1| sqrt(2/3); w_i = sigmoid(-std_i * 1) + 0.5;
    y_i = r + gamma (1 - term) (Qbar_i(s', a'_i) - alpha_i log pi_i)."""
    agent = constructed_agent([1.0, 0.0, -1.0])
    rew, term = torch.tensor([1.0, 2.0]), torch.tensor([0.0, 1.0])
    y, w = agent.targets(rew, torch.zeros(2, 1), term, noise=torch.zeros(3, 2, 1))  # at the means
    a = torch.tensor([0.5, -0.2, 0.9])
    std = (a - 1).abs() * math.sqrt(2 / 3)
    torch.testing.assert_close(w, (torch.sigmoid(-std) + 0.5)[:, None].expand(3, 2))
    qbar = torch.tensor([1.0, 2.0, 3.0]) * a + torch.tensor([1.0, 0.0, -1.0])
    # log pi of a tanh-Gaussian with log-std -10 at its mean: -(-10 + 0.5 log 2 pi) - log(1 - a^2)
    logp = -(-10 + 0.5 * math.log(2 * math.pi)) - torch.log(1 - a ** 2)
    want0 = 1.0 + 0.5 * (qbar - 0.1 * logp)
    torch.testing.assert_close(y[:, 0], want0, atol=1e-4, rtol=1e-5)
    torch.testing.assert_close(y[:, 1], torch.full((3,), 2.0))  # terminated: no bootstrap


def test_td3_target_twin_min_and_termination():
    agent = make("td3", target_noise=0.0, gamma=0.5)

    class Const(torch.nn.Module):
        def forward(self, obs, idx=None):
            return torch.full((1, obs.shape[0], 2), math.atanh(0.5))

    agent.actor_target = Const()
    # FakeCritic reads the first action dimension, 0.5: Q1 = 0.7, Q2 = 1.0
    agent.critic_target = FakeCritic([1.0, 3.0], [0.2, -0.5])  # Q1 = 0.7, Q2 = 1.0 -> min 0.7
    y = agent.targets(torch.tensor([1.0, 1.0]), torch.zeros(2, 3), torch.tensor([0.0, 1.0]))
    torch.testing.assert_close(y, torch.tensor([1.0 + 0.5 * 0.7, 1.0]))


# ------------------------------------------------------------------ API
@pytest.mark.parametrize("name", agents.NAMES)
def test_api_shapes_bounds_and_update(name):
    agent = make(name)
    obs = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    modes = ["explore", "mean"] + (["ua"] if agent.ensemble else [])
    for mode in modes:
        lam = 0.25 if mode == "ua" else None
        a = agent.act(obs, mode=mode, lam=lam)
        assert a.shape == (5, 2) and a.dtype == np.float32
        assert np.all(a >= ACT.low) and np.all(a <= ACT.high)
        one = agent.act(obs[0], mode=mode, lam=lam)
        assert one.shape == (2,) and one.dtype == np.float32
    q = agent.q_values(obs, agent.act(obs, "mean"))
    assert q.shape == ((3 if agent.ensemble else 2), 5)
    info = {}
    for _ in range(2):
        info.update(agent.update(batch()))
    assert "critic_loss" in info and "actor_loss" in info
    # detached 0-dim tensors on the agent's device: the caller fetches them when it wants
    assert all(isinstance(v, torch.Tensor) and v.dim() == 0 and not v.requires_grad
               and v.device == agent.device and v.dtype == torch.float32
               and math.isfinite(float(v)) for v in info.values())
    assert agent.updates == 2
    torch_batch = {k: torch.as_tensor(v) for k, v in batch().items()}
    torch_batch["terminated"] = torch_batch["terminated"].bool()
    agent.update(torch_batch)


def test_td3_target_without_smoothing_is_hand_computed_and_draws_nothing():
    """target_noise 0 (the paper's target, the authors' code): y = r + gamma (1 - term)
    min_j Qtarg_j(s', pi_targ(s')), evaluated here member by member through the real networks,
    and the agent's random stream is untouched."""
    agent = make("td3", target_noise=0.0, noise_clip=0.0, gamma=0.9)
    with torch.no_grad():  # targets that differ from the online networks
        for p in list(agent.actor_target.parameters()) + list(agent.critic_target.parameters()):
            p.add_(0.1 * torch.randn_like(p))
    b = batch(b=16, seed=5)
    nobs, rew, term = (torch.as_tensor(b[k]) for k in ("next_obs", "reward", "terminated"))
    layers = agent.actor_target.net.layers
    h = nobs
    for i, layer in enumerate(layers):
        h = h @ layer.weight[0] + layer.bias[0]
        h = torch.relu(h) if i < len(layers) - 1 else torch.tanh(h)
    qs = []
    for j in range(2):
        x = torch.cat([nobs, h], -1)
        clayers = agent.critic_target.net.layers
        for i, layer in enumerate(clayers):
            x = x @ layer.weight[j] + layer.bias[j]
            if i < len(clayers) - 1:
                x = torch.relu(x)
        qs.append(x[:, 0])
    want = rew + 0.9 * (1 - term) * torch.minimum(qs[0], qs[1])
    state = agent.generator.get_state()
    y = agent.targets(rew, nobs, term)
    torch.testing.assert_close(y, want, atol=1e-5, rtol=1e-5)
    assert torch.equal(agent.generator.get_state(), state)
    smoothed = make("td3", target_noise=0.2, noise_clip=0.5)
    smoothed.targets(rew, nobs, term)
    assert not torch.equal(smoothed.generator.get_state(), state)


def _snapshot(module):
    return [p.detach().clone() for p in module.parameters()]


def _changed(before, module):
    return any(not torch.equal(a, b) for a, b in zip(before, module.parameters()))


@pytest.mark.parametrize("name", [n for n in agents.NAMES if agents.is_ensemble(n)])
def test_sunrise_actor_every_update_and_target_every_target_delay(name):
    """policy_delay 1, target_delay 2 (Algorithm 1): actors, entropy coefficients and critics
    change at every update, the target critics only at every 2nd."""
    agent = make(name, policy_delay=1, target_delay=2, alpha_lr=1e-2)
    for i in range(1, 5):
        actor, target, alpha = _snapshot(agent.actor), _snapshot(agent.critic_target), agent.log_alpha.clone()
        critic = _snapshot(agent.critic)
        info = agent.update(batch(seed=i))
        assert "actor_loss" in info and "alpha" in info
        assert _changed(actor, agent.actor) and _changed(critic, agent.critic)
        assert not torch.equal(alpha, agent.log_alpha)
        assert _changed(target, agent.critic_target) == (i % 2 == 0), i


def test_sunrise_actor_delay_and_target_delay_are_independent():
    agent = make("sunrise", policy_delay=2, target_delay=3)
    for i in range(1, 7):
        actor, target = _snapshot(agent.actor), _snapshot(agent.critic_target)
        info = agent.update(batch(seed=i))
        assert _changed(actor, agent.actor) == (i % 2 == 0) == ("actor_loss" in info), i
        assert _changed(target, agent.critic_target) == (i % 3 == 0), i


def test_optimisers_as_in_the_authors_code():
    poly = make("polyl0_td3")
    assert isinstance(poly.actor_opt.optimizer, torch.optim.AdamW)
    assert poly.actor_opt.optimizer.param_groups[0]["weight_decay"] == 0.01
    assert poly.actor_opt.optimizer.param_groups[0]["lr"] == 1e-3
    assert type(poly.critic_opt.optimizer) is torch.optim.Adam
    assert type(make("td3").actor_opt.optimizer) is torch.optim.Adam
    ens = make("hypember")
    assert ens.alpha_opt.optimizer.param_groups[0]["betas"] == (0.5, 0.999)
    assert ens.actor_opt.optimizer.param_groups[0]["betas"] == (0.9, 0.999)


ACT_ONLY = """
import sys
import gymnasium as gym
import numpy as np
from hypember import agents
obs = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)  # OBS and ACT
act = gym.spaces.Box(np.array([0.0, -1.0], np.float32), np.array([3.0, 1.0], np.float32))
agent = agents.load(sys.argv[1], obs, act)
agent.act(np.zeros(3, np.float32), mode="mean")
agents.save(agent, sys.argv[2])
print("torch._dynamo" in sys.modules)
"""


@pytest.mark.parametrize("name", ["td3", "hypember"])
def test_an_agent_that_only_acts_builds_no_optimiser(name, tmp_path):
    """Sweeps and cases load an agent and act: no optimiser is built (building one imports
    torch._dynamo, seconds a job), and the agent saved again keeps the optimiser state it was
    loaded with, which a training run resumed from it then uses."""
    agent = make(name)
    for i in range(3):
        agent.update(batch(seed=i))
    agents.save(agent, tmp_path / "trained.pt")
    done = subprocess.run([sys.executable, "-c", ACT_ONLY, tmp_path / "trained.pt", tmp_path / "again.pt"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split()[-1] == "False", "acting imported torch._dynamo"
    ours, again = agent.state_dict(), torch.load(tmp_path / "again.pt", weights_only=False)
    for key in [k for k in ours if k.endswith("_opt")]:
        assert ours[key]["state"].keys() == again[key]["state"].keys() and ours[key]["state"], key
        for param, state in ours[key]["state"].items():
            for field, value in state.items():
                assert torch.equal(value, again[key]["state"][param][field]), (key, param, field)


@pytest.mark.parametrize("name", agents.NAMES)
def test_update_never_synchronises_with_the_host(name, monkeypatch):
    """No .item() / float() / bool() of a tensor inside update: the caller fetches the dict."""
    agent = make(name, policy_delay=1) if agents.is_ensemble(name) else make(name)
    b = {k: torch.as_tensor(v) for k, v in batch().items()}

    def boom(*args, **kwargs):
        raise AssertionError("host synchronisation inside update")

    for attr in ("item", "__float__", "__int__", "__bool__", "tolist", "numpy"):
        monkeypatch.setattr(torch.Tensor, attr, boom)
    infos = [agent.update(b) for _ in range(2)]
    monkeypatch.undo()
    assert "actor_loss" in infos[1] and all(math.isfinite(float(v)) for v in infos[1].values())


def test_policy_delay_and_alpha_learning():
    agent = make("sunrise", policy_delay=3, alpha_lr=1e-2)
    keys = [set(agent.update(batch(seed=i))) for i in range(3)]
    assert "actor_loss" not in keys[0] and "actor_loss" not in keys[1] and "actor_loss" in keys[2]
    assert agent.log_alpha.shape == (3,)
    assert not torch.allclose(agent.log_alpha, torch.full((3,), math.log(0.1)))


def test_td3_ua_mode_is_an_error_and_bad_mode():
    with pytest.raises(ValueError, match="ua"):
        make("td3").act(np.zeros(3), mode="ua")
    with pytest.raises(ValueError, match="mode"):
        make("sunrise").act(np.zeros(3), mode="greedy")
    with pytest.raises(ValueError, match="'ua' needs lam"):  # no default lambda hidden in code
        make("sunrise").act(np.zeros(3), mode="ua")


def test_same_seed_same_agent_and_reproducible_exploration():
    a, b, c = make("hypember", seed=3), make("hypember", seed=3), make("hypember", seed=4)
    obs = np.ones((2, 3), np.float32)
    np.testing.assert_array_equal(a.act(obs), b.act(obs))
    assert not np.array_equal(a.act(obs, "mean"), c.act(obs, "mean"))


@pytest.mark.parametrize("name,precision", [("td3", "fp32"), ("polyl0_td3", "fp32"),
                                            ("hypember", "fp32"), ("sunrise", "bf16")])
def test_checkpoint_resumes_bit_identically(name, precision):
    agent = make(name, precision=precision)
    for i in range(3):
        agent.update(batch(seed=i))
    buf = io.BytesIO()
    torch.save(agent.state_dict(), buf)
    buf.seek(0)
    sd = torch.load(buf, weights_only=False)
    assert sd["header"] == {"name": name, "obs_dim": 3, "act_dim": 2,
                            "hparams": agent.hparams}
    resumed = make(name, seed=99, precision=precision)  # everything comes from the checkpoint
    resumed.load_state_dict(sd)
    for i in range(3, 6):
        x, y = agent.update(batch(seed=i)), resumed.update(batch(seed=i))
        assert {k: float(v) for k, v in x.items()} == {k: float(v) for k, v in y.items()}
    obs = np.ones((4, 3), np.float32)
    np.testing.assert_array_equal(agent.act(obs), resumed.act(obs))
    for p, q in zip(agent.actor.parameters(), resumed.actor.parameters()):
        assert torch.equal(p, q)


@pytest.mark.skipif(not runtime.cpp_compiler(), reason="torch.compile on the CPU needs a C++ compiler")
def test_compiled_agent_matches_eager_and_shares_its_checkpoints():
    """runtime compile: the same updates as eager (to rounding) through both delay branches,
    the poly actor's sampled gates included, and checkpoints that load either way."""
    eager, compiled = make("polyl0_td3"), make("polyl0_td3", compile=True)
    for i in range(4):
        x, y = eager.update(batch(seed=i)), compiled.update(batch(seed=i))
        assert x.keys() == y.keys()
        for k in x:
            assert float(y[k]) == pytest.approx(float(x[k]), rel=1e-4, abs=1e-6), k
    obs = np.ones((4, 3), np.float32)
    np.testing.assert_allclose(compiled.act(obs, "mean"), eager.act(obs, "mean"), atol=1e-5)
    reloaded = make("polyl0_td3", seed=5)
    reloaded.load_state_dict(compiled.state_dict())
    np.testing.assert_array_equal(reloaded.act(obs, "mean"), compiled.act(obs, "mean"))


# ------------------------------------------------------------------ bad input
def test_unknown_agent_name():
    with pytest.raises(ValueError, match="unknown agent name 'sac'"):
        agents.make("sac", OBS, ACT, **hparams("sunrise"))


@pytest.mark.parametrize("key,value,match", [
    ("gamma", 1.5, "'gamma': 1.5 is greater than the maximum of 1"),
    ("gamma", math.nan, "'gamma': nan is not of type 'number'"),
    ("actor_lr", "3e-4", "'actor_lr': '3e-4' is not of type 'number'"),
    ("policy_delay", 0, "'policy_delay': 0 is less than the minimum of 1"),
    ("policy_delay", 2.0, "'policy_delay': 2.0 is not of type 'integer'"),
    ("critic_loss", "l1", "'critic_loss': 'l1' is not one of"),
    ("family", "sunrise", "'family' must be 'td3'"),
    ("precision", "fp16", "'precision': 'fp16' is not one of"),
    ("device", "tpu", "'device': 'tpu' is not one of"),
    ("compile", "yes", "'compile': 'yes' is not of type 'boolean'"),
    ("seed", -1, "'seed': -1 is not an int"),
    ("threads", 0, "'threads': 0 is not None or an int >= 1"),
    ("explore_noise", -0.1, "'explore_noise'"),
    ("obs_squash", 0.0, "'obs_squash': 0.0 is less than or equal to the minimum of 0"),
    ("actor", {"type": "hyper", "trunk": [8], "blocks": 0, "generated": [4]}, r"'actor\.type': td3 trains a 'mlp'"),
    ("critic", {"type": "mlp", "hidden": "256"}, r"'critic\.hidden': '256' is not of type 'array'"),
])
def test_bad_hyperparameter_td3(key, value, match):
    with pytest.raises(ValueError, match=match):
        make("td3", **{key: value})


@pytest.mark.parametrize("key,value,match", [
    ("ensemble_size", 1, "'ensemble_size': 1 is less than the minimum of 2"),
    ("log_std_bounds", [2.0, -10.0], "'log_std_bounds': .* lo < hi"),
    ("init_alpha", 0.0, "'init_alpha'"),
    ("bellman_temperature", "20", "'bellman_temperature'"),
    ("target_delay", 0, "'target_delay': 0 is less than the minimum of 1"),
    ("policy_delay", 0, "'policy_delay': 0 is less than the minimum of 1"),
])
def test_bad_hyperparameter_sunrise(key, value, match):
    with pytest.raises(ValueError, match=match):
        make("sunrise", **{key: value})


def test_missing_and_unknown_hyperparameters():
    hp = hparams("hypember")
    del hp["ucb_eta"]
    with pytest.raises(ValueError, match="'ucb_eta' is a required property"):
        agents.make("hypember", OBS, ACT, **hp)
    with pytest.raises(ValueError, match="'explore_noise': not a key of this kind"):
        agents.make("hypember", OBS, ACT, **hparams("hypember"), explore_noise=0.1)
    with pytest.raises(ValueError, match="'lr' was unexpected"):
        agents.make("td3", OBS, ACT, **hparams("td3"), lr=1e-3)
    with pytest.raises(ValueError, match="'target_delay': not a key of this kind"):
        agents.make("td3", OBS, ACT, **hparams("td3"), target_delay=2)  # TD3: targets follow the actor
    hp = hparams("sunrise")
    del hp["target_delay"]
    with pytest.raises(ValueError, match="'target_delay' is a required property"):
        agents.make("sunrise", OBS, ACT, **hp)
    hp = hparams("polyl0_td3")
    del hp["actor"]["adamw_weight_decay"]
    with pytest.raises(ValueError, match=r"'actor': 'adamw_weight_decay' is a required property"):
        agents.make("polyl0_td3", OBS, ACT, **hp)


def test_bad_spaces_and_observation_shapes():
    with pytest.raises(ValueError, match="action_space"):
        agents.make("td3", OBS, gym.spaces.Box(-np.inf, np.inf, (2,)), **hparams("td3"))
    with pytest.raises(ValueError, match="action_space"):
        agents.make("td3", OBS, gym.spaces.Discrete(3), **hparams("td3"))
    agent = make("sunrise")
    with pytest.raises(ValueError, match=r"obs must have shape \(batch, 3\), got \(5, 4\)"):
        agent.act(np.zeros((5, 4)))
    with pytest.raises(ValueError, match="obs must have shape"):
        agent.act(np.zeros((2, 2, 3)))
    with pytest.raises(ValueError, match="actions must have shape"):
        agent.q_values(np.zeros((5, 3)), np.zeros((5, 3)))
    bad = batch()
    bad["next_obs"] = bad["next_obs"][:, :2]
    with pytest.raises(ValueError, match="next_obs"):
        agent.update(bad)
    bad = batch()
    del bad["terminated"]
    with pytest.raises(ValueError, match="terminated"):
        agent.update(bad)


def test_checkpoint_from_another_agent_or_shape_is_refused_untouched():
    agent = make("sunrise")
    before = [p.clone() for p in agent.critic.parameters()]
    with pytest.raises(ValueError, match="checkpoint is of agent 'hypember'"):
        agent.load_state_dict(make("hypember").state_dict())
    other_obs = agents.make("sunrise", gym.spaces.Box(-1, 1, (4,)), ACT, **hparams("sunrise"))
    with pytest.raises(ValueError, match="obs_dim is 4"):
        agent.load_state_dict(other_obs.state_dict())
    wider = make("sunrise", critic={"type": "mlp", "hidden": [16, 32]})
    with pytest.raises(ValueError, match=r"hyperparameters differ in \['critic'\]"):
        agent.load_state_dict(wider.state_dict())
    sd = wider.state_dict()
    sd["header"] = agent.state_dict()["header"]  # a forged header: the shapes still disagree
    with pytest.raises(ValueError, match="'critic' has other shapes"):
        agent.load_state_dict(sd)
    with pytest.raises(ValueError, match="not an agent checkpoint"):
        agent.load_state_dict({"actor": {}})
    for p, q in zip(before, agent.critic.parameters()):
        assert torch.equal(p, q)


def test_device_auto_and_threads():
    agent = make("td3", device="auto")
    assert agent.device.type == ("cuda" if torch.cuda.is_available() else "cpu")
    old = torch.get_num_threads()
    try:
        make("td3", threads=1)
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(old)
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="no CUDA"):
            make("td3", device="cuda")


# ------------------------------------------------------------------ obs_squash
@pytest.mark.parametrize("name", ["hyperl", "hypember", "td3"])
def test_obs_squash_bounds_what_the_networks_see_far_outside(name):
    """A hypernetwork's generated weights grow with the observation and multiply it, so far out its
    critic grows like a power of the distance; with obs_squash c every network sees c tanh(o / c),
    so its values there stay those of the box's edge."""
    raw, squashed = make(name, seed=1), make(name, seed=1, obs_squash=2.0)
    base = np.array([1.0, -0.5, 0.3], np.float32)
    far = np.stack([base * d for d in (1.0, 30.0, 300.0, 3000.0)])
    act = np.tile(ACT.sample()[None], (4, 1))
    q_raw, q_sq = raw.q_values(far, act).mean(0), squashed.q_values(far, act).mean(0)
    assert abs(q_sq[3] - q_sq[2]) < 1e-6 * max(1.0, abs(q_sq[2]))  # tanh saturated: the same input
    np.testing.assert_array_equal(squashed.act(far[2], mode="mean"), squashed.act(far[3], mode="mean"))
    if name != "td3":  # the raw hypernetwork critic grows much faster than the distance (x10)
        assert abs(q_raw[3] - q_raw[0]) > 100 * abs(q_raw[2] - q_raw[0])
    b = batch()  # the update sees the squashed batch too: far out is the box's edge
    far_batch = {**b, "obs": b["obs"] * 1e4, "next_obs": b["next_obs"] * 1e4}
    edge_batch = {**b, "obs": b["obs"] * 1e5, "next_obs": b["next_obs"] * 1e5}
    twin = make(name, seed=1, obs_squash=2.0)
    assert float(squashed.update(far_batch)["critic_loss"]) == float(twin.update(edge_batch)["critic_loss"])


def test_agent_files_written_before_obs_squash_load_as_trained(tmp_path):
    agent = make("hyperl", seed=2)
    state = agent.state_dict()
    state["header"]["hparams"].pop("obs_squash")
    torch.save(state, tmp_path / "old.pt")
    loaded = agents.load(tmp_path / "old.pt", OBS, ACT)
    assert loaded.hparams["obs_squash"] is None
    obs = np.array([0.2, -0.1, 0.4], np.float32)
    np.testing.assert_array_equal(loaded.act(obs, mode="mean"), agent.act(obs, mode="mean"))


@pytest.mark.parametrize("kernels", [True, False, None])  # None: this CPU's own answer
def test_bf16_warns_where_the_cpu_emulates_it(kernels, monkeypatch):
    """bf16 without oneDNN's bf16 kernels is emulated (12-25x slower than fp32): the agent says so,
    and only then (an fp32 agent never warns)."""
    if kernels is not None:
        monkeypatch.setattr(runtime, "native_bf16", lambda: kernels)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        make("td3", precision="bf16", device="cpu")
        make("td3", precision="fp32", device="cpu")
    emulated = [w for w in caught if "without oneDNN bf16 kernels" in str(w.message)]
    assert len(emulated) == (0 if runtime.native_bf16() else 1), [str(w.message) for w in caught]
