"""Ensemble SAC (SUNRISE, Lee et al. 2021) with a network factory: SUNRISE and HypEMBER.

The two agents differ only in their networks: sunrise mlp/mlp, hypember hyper/hyper. N actors
(tanh-Gaussian), N critics (one Q each) with N target critics, N entropy coefficients, all N
members one batched computation over stacked parameters.

One update, on a batch (s, a, r, s', terminated), actions in the tanh range:
  a'_i ~ pi_i(s'), with log-prob l'_i;
  Qbar_j(s', a'_i) for every target critic j and every member's next action i (N x N; for a
  hypernetwork the weights are generated once per critic and observation);
  w_i = sigmoid(-std_j Qbar_j(s', a'_i) * T) + 0.5 (population std over the N target critics,
  at (s', a'_i): PROTOCOL's reading of the paper; the authors' code took it at (s, a));
  y_i = r + gamma (1 - terminated) (Qbar_i(s', a'_i) - alpha_i l'_i);
  critic loss sum_i mean_b w_i (Q_i(s, a) - y_i)^2 (or Huber, delta 1).
  Every `policy_delay` updates (1 in the paper's Algorithm 1 and the authors' code: every
  update): actor loss sum_i mean_b (alpha_i log pi_i(a_i|s) - Q_i(s, a_i)), a_i ~ pi_i(s)
  reparametrised (no critic weight gradients); entropy loss
  sum_i mean_b -log alpha_i (log pi_i + target_entropy), target_entropy = -act_dim, with Adam
  betas (0.5, 0.999) as in the authors' code. Every `target_delay` updates (2: the paper's
  "target delay"): soft update of the target critics with `tau`. No bootstrap masks: every
  member trains on every transition of the batch.
  `update` returns detached 0-dim tensors on the agent's device (no host synchronisation). It
  draws the SAC noise and hands it to its two pieces, `critic_objective` and `actor_objective`
  (so that torch.compile can compile each as one graph).
Acting: explore = per observation, among the N actors' samples the one maximising
Q_mean + ucb_eta Q_std over the N critics (UCB); mean = average of the actors' tanh-means;
ua = among the actors' tanh-means the one maximising Q_mean - lam Q_std.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import torch
import torch.nn.functional as F

from ..nets import make_actor, make_critic
from . import select
from .common import AgentBase, make_adam, set_requires_grad, soft_update

LOG_2PI = math.log(2 * math.pi)
LOG_2 = math.log(2.0)
ALPHA_BETAS = (0.5, 0.999)  # the entropy coefficients' Adam betas in the authors' code


def squashed_gaussian(out: torch.Tensor, log_std_bounds, noise: torch.Tensor | None):
    """Raw actor outputs (..., 2A) -> (tanh action, log-prob (...), tanh mean).

    log-std = lo + 0.5 (hi - lo)(tanh(x) + 1); u = mean + std * noise; a = tanh(u);
    log pi(a) = log N(u) - sum log(1 - tanh(u)^2), the latter as 2 (log 2 - u - softplus(-2u)).
    With noise None only the tanh mean is returned (action = mean, log-prob None).
    """
    out = out.float()
    mean, raw = out.chunk(2, dim=-1)
    if noise is None:
        t = torch.tanh(mean)
        return t, None, t
    lo, hi = log_std_bounds
    log_std = lo + 0.5 * (hi - lo) * (torch.tanh(raw) + 1.0)
    u = mean + log_std.exp() * noise
    a = torch.tanh(u)
    logp = (-0.5 * noise.pow(2) - log_std - 0.5 * LOG_2PI).sum(-1)
    logp = logp - (2.0 * (LOG_2 - u - F.softplus(-2.0 * u))).sum(-1)
    return a, logp, torch.tanh(mean)


class SunriseAgent(AgentBase):
    family = "sunrise"
    ensemble = True

    def __init__(self, name, observation_space, action_space, hparams):
        super().__init__(name, observation_space, action_space, hparams)
        hp = self.hparams
        self.n_members, self.target_delay = hp["ensemble_size"], hp["target_delay"]
        self.log_std_bounds = tuple(hp["log_std_bounds"])
        self.ucb_eta, self.bellman_temperature = hp["ucb_eta"], hp["bellman_temperature"]
        self.target_entropy = -float(self.act_dim)
        n_members, init = self.n_members, self.init_generator
        self.actor = make_actor(hp["actor"], n_members, self.obs_dim, 2 * self.act_dim,
                                init).to(self.device)
        self.critic = make_critic(hp["critic"], n_members, self.obs_dim, self.act_dim,
                                  init).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)
        set_requires_grad(self.critic_target, False)
        self.log_alpha = torch.full((n_members,), math.log(hp["init_alpha"]), device=self.device,
                                    requires_grad=True)
        self.actor_opt = make_adam(self.actor.parameters(), hp["actor_lr"], self.device)
        self.critic_opt = make_adam(self.critic.parameters(), hp["critic_lr"], self.device)
        self.alpha_opt = make_adam([self.log_alpha], hp["alpha_lr"], self.device,
                                   betas=ALPHA_BETAS)
        self.compile_networks(self.actor, self.critic, self.critic_target)

    def _parts(self):
        return {"actor": self.actor, "critic": self.critic, "critic_target": self.critic_target,
                "actor_opt": self.actor_opt, "critic_opt": self.critic_opt,
                "log_alpha": self.log_alpha, "alpha_opt": self.alpha_opt}

    def policy_noise(self, batch_size: int) -> torch.Tensor:
        """The standard-normal draws of every actor's reparametrised sample, (N, B, A)."""
        return self.randn(self.n_members, batch_size, self.act_dim)

    def _policy(self, obs, noise):
        """Every actor's sample at obs for these draws: actions (N, B, A), log-probs (N, B)."""
        action, log_prob, _ = squashed_gaussian(self.actor(obs), self.log_std_bounds, noise)
        return action, log_prob

    def _means(self, obs):
        return squashed_gaussian(self.actor(obs), self.log_std_bounds, None)[0]

    @torch.no_grad()
    def act(self, obs, mode: str = "explore", lam: float | None = None) -> np.ndarray:
        o, single = self._obs(obs)
        with self.autocast():
            if mode == "explore":
                candidates = self._policy(o, self.policy_noise(o.shape[0]))[0]
                qf = self.q_of_every_action(self.critic, o, candidates)
                action = select.ucb_select(candidates, qf, self.ucb_eta)
            elif mode == "mean":
                action = select.mean_select(self._means(o))
            elif mode == "ua":
                if not isinstance(lam, (int, float)) or isinstance(lam, bool) or lam < 0:
                    raise ValueError(f"agent {self.name!r}: act mode 'ua' needs lam, a number >= 0 "
                                     f"(config.yaml: robustness.lambdas), got {lam!r}")
                candidates = self._means(o)
                qf = self.q_of_every_action(self.critic, o, candidates)
                action = select.ua_select(candidates, qf, float(lam))
            else:
                raise ValueError(f"agent {self.name!r}: act mode must be 'explore', 'mean' or "
                                 f"'ua', got {mode!r}")
        out = self.to_env(action)
        return out[0] if single else out

    @torch.no_grad()
    def targets(self, reward, next_obs, terminated, noise):
        """Bellman targets y (N, B) and confidence weights w (N, B) of a batch, for the next
        actions drawn with `noise` (N, B, A)."""
        alpha = self.log_alpha.detach().exp()
        with self.autocast():
            next_action, next_log_prob = self._policy(next_obs, noise)          # (N,B,A), (N,B)
            qf_next_target = self.q_of_every_action(self.critic_target, next_obs, next_action)
        weight = select.bellman_weight(select.ensemble_std(qf_next_target, 0),  # std over critics
                                       self.bellman_temperature)
        qf_own_next_target = torch.diagonal(qf_next_target, dim1=0, dim2=1).T  # Qbar_i(s', a'_i)
        soft_value = qf_own_next_target - alpha[:, None] * next_log_prob
        return reward + self.gamma * (1.0 - terminated) * soft_value, weight

    def critic_objective(self, obs, action, reward, next_obs, terminated, noise):
        """The weighted Bellman loss sum_i mean_b w_i (Q_i(s, a) - y_i)^2, Q_i(s, a) (N, B) and w."""
        next_q_value, weight = self.targets(reward, next_obs, terminated, noise)
        with self.autocast():
            qf_values = self.q(self.critic, obs, action)                          # (N, B)
        return self.critic_loss(qf_values, next_q_value, weight), qf_values, weight

    def actor_objective(self, obs, noise, alpha):
        """sum_i mean_b (alpha_i log pi_i(a_i|s) - Q_i(s, a_i)) with a_i ~ pi_i(s) reparametrised
        by `noise`; and log pi_i(a_i|s) (N, B)."""
        with self.autocast():
            pi, log_pi = self._policy(obs, noise)
            qf_pi = self.q(self.critic, obs, pi)                                  # Q_i(s, a_i)
        return (alpha[:, None] * log_pi - qf_pi).mean(-1).sum(), log_pi

    def update(self, batch: dict) -> dict:
        obs, action, reward, next_obs, terminated = self._batch(batch)
        alpha = self.log_alpha.detach().exp()
        qf_loss, qf_values, weight = self.critic_objective(
            obs, action, reward, next_obs, terminated, self.policy_noise(obs.shape[0]))
        self.critic_opt.zero_grad(set_to_none=True)
        qf_loss.backward()
        self.critic_opt.step()
        self.updates += 1
        qf_values = qf_values.detach()
        info = {"critic_loss": qf_loss.detach(), "q_mean": qf_values.mean(),
                "q_std": qf_values.std(0, correction=0).mean(), "bellman_weight": weight.mean()}
        if self.updates % self.policy_delay == 0:
            info |= self._actor_and_alpha_step(obs, alpha)
        if self.updates % self.target_delay == 0:
            soft_update(self.critic_target, self.critic, self.tau)
        return info

    def _actor_and_alpha_step(self, obs, alpha) -> dict:
        """One step of the actors (no critic weight gradients), then of the entropy coefficients
        on sum_i mean_b -log alpha_i (log pi_i + target_entropy); their losses."""
        set_requires_grad(self.critic, False)
        try:
            actor_loss, log_pi = self.actor_objective(obs, self.policy_noise(obs.shape[0]), alpha)
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_opt.step()
        finally:
            set_requires_grad(self.critic, True)
        log_pi = log_pi.detach()
        alpha_loss = -(self.log_alpha[:, None] * (log_pi + self.target_entropy)).mean(-1).sum()
        self.alpha_opt.zero_grad(set_to_none=True)
        alpha_loss.backward()
        self.alpha_opt.step()
        return {"actor_loss": actor_loss.detach(), "alpha_loss": alpha_loss.detach(),
                "alpha": self.log_alpha.detach().exp().mean(), "entropy": -log_pi.mean()}
