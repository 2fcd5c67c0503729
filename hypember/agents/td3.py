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
        self.explore_noise = hp["explore_noise"]
        self.target_noise, self.noise_clip = hp["target_noise"], hp["noise_clip"]
        self.is_poly = hp["actor"]["type"] == "poly"
        init = self.init_generator
        self.actor = make_actor(hp["actor"], 1, self.obs_dim, self.act_dim, init).to(self.device)
        self.critic = make_critic(hp["critic"], 2, self.obs_dim, self.act_dim, init).to(self.device)
        self.actor_target = copy.deepcopy(self.actor)
        self.critic_target = copy.deepcopy(self.critic)
        set_requires_grad(self.actor_target, False)
        set_requires_grad(self.critic_target, False)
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
            action = self._pi(self.actor, o)
        if mode == "explore":
            action = (action + self.explore_noise * self.randn(*action.shape)).clamp(-1.0, 1.0)
        out = self.to_env(action)
        return out[0] if single else out

    @torch.no_grad()
    def targets(self, reward, next_obs, terminated):
        """TD3 targets y (B,): twin-min over the target critics with target policy smoothing."""
        with self.autocast():
            next_action = self._pi(self.actor_target, next_obs)
            if self.target_noise > 0:  # 0: no smoothing, and no draw from the generator
                noise = (self.target_noise * self.randn(*next_action.shape)).clamp(
                    -self.noise_clip, self.noise_clip)
                next_action = (next_action + noise).clamp(-1.0, 1.0)
            qf_next_target = self.q(self.critic_target, next_obs, next_action)  # (2, B)
            min_qf_next_target = qf_next_target.min(0).values
        return reward + self.gamma * (1.0 - terminated) * min_qf_next_target

    def update(self, batch: dict) -> dict:
        obs, action, reward, next_obs, terminated = self._batch(batch)
        next_q_value = self.targets(reward, next_obs, terminated)
        with self.autocast():
            qf_values = self.q(self.critic, obs, action)                       # (2, B): Q_1, Q_2
        qf_loss = self.critic_loss(qf_values, next_q_value.expand_as(qf_values))
        self.critic_opt.zero_grad(set_to_none=True)
        qf_loss.backward()
        self.critic_opt.step()
        self.updates += 1
        info = {"critic_loss": qf_loss.detach(), "q_mean": qf_values.detach().mean()}
        if self.updates % self.policy_delay == 0:
            info |= self._actor_step(obs)
            soft_update(self.actor_target, self.actor, self.tau)
            soft_update(self.critic_target, self.critic, self.tau)
        return info

    def _actor_step(self, obs) -> dict:
        """One step on -mean Q_1(s, pi(s)) (+ a poly actor's L0 regulariser), no critic weight
        gradients; its losses."""
        info = {}
        set_requires_grad(self.critic, False)
        try:
            with self.autocast():
                pi = self._pi(self.actor, obs, sample=self.is_poly)
                qf1_pi = self.q(self.critic, obs, pi, idx=slice(0, 1))
            actor_loss = -qf1_pi.mean()
            if self.is_poly:
                l0_reg = self.actor.regularization()
                info["l0"] = self.actor.expected_l0().detach()
                info["l0_reg"] = l0_reg.detach()
                actor_loss = actor_loss + l0_reg
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_opt.step()
        finally:
            set_requires_grad(self.critic, True)
        info["actor_loss"] = actor_loss.detach()
        return info
