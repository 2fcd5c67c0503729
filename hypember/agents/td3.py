"""TD3 (Fujimoto et al. 2018) with a network factory: TD3, HypeRL and PolyL0-TD3.

The three agents differ only in their networks (config `actor` / `critic` specs):
td3 mlp/mlp, hyperl hyper/hyper, polyl0_td3 poly/mlp.

One update, on a batch (s, a, r, s', terminated) with actions in the tanh range [-1, 1]:
  critic: a' = clip(pi_targ(s') + clip(N(0, target_noise), -noise_clip, noise_clip), -1, 1),
          y = r + gamma (1 - terminated) min_j Qtarg_j(s', a'); loss sum_j mean (Q_j(s, a) - y)^2
          (or Huber, delta 1). Only `terminated` stops the bootstrap: time limits bootstrap.
          With target_noise 0 (the paper's target and the authors' code: no smoothing) no noise
          is drawn at all, so the agent's random stream is the same at every update.
  every `policy_delay` updates: actor loss -mean Q_1(s, pi(s)) (+ the L0 regulariser of a poly
          actor, with one gate mask sampled per batch and shared by its samples, as the
          authors' L0Dense does), then soft updates of actor and critic targets with `tau`. The
          actor step computes no critic weight gradients.
A poly actor is optimised with AdamW (decoupled weight decay `actor.adamw_weight_decay`, on all
its parameters, gates included: the authors' torch.optim.AdamW defaults lr 1e-3, decay 0.01);
every other network with Adam.
The twin critics are one 2-member ensemble (stacked parameters).
`update` returns detached 0-dim tensors on the agent's device (no host synchronisation).
Acting: explore = clip(pi(s) + N(0, explore_noise), -1, 1); mean = pi(s) (a poly actor uses its
test-time gate for both); the result is rescaled to the action Box.
"""
from __future__ import annotations

import copy

import numpy as np
import torch

from ..nets import make_actor, make_critic
from .common import AgentBase, make_adam, set_requires_grad, soft_update


class TD3Agent(AgentBase):
    family = "td3"
    ensemble = False

    def __init__(self, name, observation_space, action_space, hparams):
        super().__init__(name, observation_space, action_space, hparams)
        hp = self.hparams
        g = self.init_generator
        self.actor = make_actor(hp["actor"], 1, self.obs_dim, self.act_dim, g).to(self.device)
        self.critic = make_critic(hp["critic"], 2, self.obs_dim, self.act_dim, g).to(self.device)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        set_requires_grad(self.actor_target, False)
        set_requires_grad(self.critic_target, False)
        self.is_poly = hp["actor"]["type"] == "poly"
        decay = hp["actor"]["adamw_weight_decay"] if self.is_poly else None
        self.actor_opt = make_adam(self.actor.parameters(), hp["actor_lr"], self.device,
                                   weight_decay=decay)
        self.critic_opt = make_adam(self.critic.parameters(), hp["critic_lr"], self.device)
        self.compile_networks(self.actor, self.critic, self.actor_target, self.critic_target)

    def _parts(self):
        return {"actor": self.actor, "critic": self.critic, "actor_target": self.actor_target,
                "critic_target": self.critic_target, "actor_opt": self.actor_opt,
                "critic_opt": self.critic_opt}

    def _pi(self, net, obs, sample=False):
        """Deterministic tanh action (B, A) of a 1-member actor."""
        if sample:
            out = net(obs, sample=True, generator=self.generator)
        else:
            out = net(obs)
        return torch.tanh(out[0].float())

    @torch.no_grad()
    def act(self, obs, mode: str = "explore", lam: float | None = None) -> np.ndarray:
        if mode not in ("explore", "mean"):
            raise ValueError(f"agent {self.name!r}: act mode must be 'explore' or 'mean' "
                             f"(mode {mode!r}: 'ua' needs an ensemble), got {mode!r}")
        o, single = self._obs(obs)
        with self.autocast():
            a = self._pi(self.actor, o)
        if mode == "explore":
            a = (a + self.hparams["explore_noise"] * self.randn(*a.shape)).clamp(-1.0, 1.0)
        out = self.to_env(a)
        return out[0] if single else out

    @torch.no_grad()
    def targets(self, rew, nobs, term):
        """TD3 targets y (B,): twin-min over the target critics with target policy smoothing."""
        hp = self.hparams
        with self.autocast():
            na = self._pi(self.actor_target, nobs)
            if hp["target_noise"] > 0:  # 0: no smoothing, and no draw from the generator
                noise = (hp["target_noise"] * self.randn(*na.shape)).clamp(-hp["noise_clip"],
                                                                           hp["noise_clip"])
                na = (na + noise).clamp(-1.0, 1.0)
            tq = self.critic_target(nobs, na[None, None])[:, 0].float().min(0).values
        return rew + hp["gamma"] * (1.0 - term) * tq

    def update(self, batch: dict) -> dict:
        hp = self.hparams
        obs, act, rew, nobs, term = self._batch(batch)
        y = self.targets(rew, nobs, term)
        with self.autocast():
            q = self.critic(obs, act[None, None])[:, 0].float()
        closs = self.critic_loss(q, y.expand_as(q))
        self.critic_opt.zero_grad(set_to_none=True)
        closs.backward()
        self.critic_opt.step()
        self.updates += 1
        info = {"critic_loss": closs.detach(), "q_mean": q.detach().mean()}
        if self.updates % hp["policy_delay"] == 0:
            set_requires_grad(self.critic, False)
            try:
                with self.autocast():
                    pa = self._pi(self.actor, obs, sample=self.is_poly)
                    q1 = self.critic(obs, pa[None, None], idx=slice(0, 1)).float()
                aloss = -q1.mean()
                if self.is_poly:
                    reg = self.actor.regularization()
                    info["l0"] = self.actor.expected_l0().detach()
                    info["l0_reg"] = reg.detach()
                    aloss = aloss + reg
                self.actor_opt.zero_grad(set_to_none=True)
                aloss.backward()
                self.actor_opt.step()
            finally:
                set_requires_grad(self.critic, True)
            soft_update(self.actor_target, self.actor, hp["tau"])
            soft_update(self.critic_target, self.critic, hp["tau"])
            info["actor_loss"] = aloss.detach()
        return info
