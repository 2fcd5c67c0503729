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
  `update` returns detached 0-dim tensors on the agent's device (no host synchronisation).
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
        n, g = hp["ensemble_size"], self.init_generator
        self.n = n
        self.actor = make_actor(hp["actor"], n, self.obs_dim, 2 * self.act_dim, g).to(self.device)
        self.critic = make_critic(hp["critic"], n, self.obs_dim, self.act_dim, g).to(self.device)
        self.critic_target = copy.deepcopy(self.critic)
        set_requires_grad(self.critic_target, False)
        self.log_alpha = torch.full((n,), math.log(hp["init_alpha"]), device=self.device,
                                    requires_grad=True)
        self.actor_opt = make_adam(self.actor.parameters(), hp["actor_lr"], self.device)
        self.critic_opt = make_adam(self.critic.parameters(), hp["critic_lr"], self.device)
        self.alpha_opt = make_adam([self.log_alpha], hp["alpha_lr"], self.device,
                                   betas=ALPHA_BETAS)
        self.target_entropy = -float(self.act_dim)
        self.compile_networks(self.actor, self.critic, self.critic_target)

    def _parts(self):
        return {"actor": self.actor, "critic": self.critic, "critic_target": self.critic_target,
                "actor_opt": self.actor_opt, "critic_opt": self.critic_opt,
                "log_alpha": self.log_alpha, "alpha_opt": self.alpha_opt}

    def _sample(self, obs):
        """Every actor's reparametrised sample at obs: actions (N, B, A), log-probs (N, B)."""
        out = self.actor(obs)
        noise = self.randn(self.n, obs.shape[0], self.act_dim)
        a, logp, _ = squashed_gaussian(out, self.hparams["log_std_bounds"], noise)
        return a, logp

    def _means(self, obs):
        return squashed_gaussian(self.actor(obs), self.hparams["log_std_bounds"], None)[0]

    @torch.no_grad()
    def act(self, obs, mode: str = "explore", lam: float | None = None) -> np.ndarray:
        o, single = self._obs(obs)
        with self.autocast():
            if mode == "explore":
                cands, _ = self._sample(o)
                a = select.ucb_select(cands, self.critic(o, cands[None]).float(),
                                      self.hparams["ucb_eta"])
            elif mode == "mean":
                a = select.mean_select(self._means(o))
            elif mode == "ua":
                if not isinstance(lam, (int, float)) or isinstance(lam, bool) or lam < 0:
                    raise ValueError(f"agent {self.name!r}: act mode 'ua' needs lam, a number >= 0 "
                                     f"(config.yaml: robustness.lambdas), got {lam!r}")
                cands = self._means(o)
                a = select.ua_select(cands, self.critic(o, cands[None]).float(), float(lam))
            else:
                raise ValueError(f"agent {self.name!r}: act mode must be 'explore', 'mean' or "
                                 f"'ua', got {mode!r}")
        out = self.to_env(a)
        return out[0] if single else out

    @torch.no_grad()
    def targets(self, rew, nobs, term):
        """Bellman targets y (N, B) and confidence weights w (N, B) of a batch (tensors)."""
        hp = self.hparams
        alpha = self.log_alpha.detach().exp()
        with self.autocast():
            na, nlogp = self._sample(nobs)                                # (N,B,A), (N,B)
            tq_all = self.critic_target(nobs, na[None]).float()          # (N critics, N acts, B)
        std = select.ensemble_std(tq_all, 0)                             # (N acts, B)
        w = select.bellman_weight(std, hp["bellman_temperature"])
        tq = torch.diagonal(tq_all, dim1=0, dim2=1).T                    # (N, B): Qbar_i(s', a'_i)
        y = rew + hp["gamma"] * (1.0 - term) * (tq - alpha[:, None] * nlogp)
        return y, w

    def update(self, batch: dict) -> dict:
        hp = self.hparams
        obs, act, rew, nobs, term = self._batch(batch)
        alpha = self.log_alpha.detach().exp()
        y, w = self.targets(rew, nobs, term)
        with self.autocast():
            q = self.critic(obs, act[None, None])[:, 0].float()          # (N, B)
        closs = self.critic_loss(q, y, w)
        self.critic_opt.zero_grad(set_to_none=True)
        closs.backward()
        self.critic_opt.step()
        self.updates += 1
        qd = q.detach()
        info = {"critic_loss": closs.detach(), "q_mean": qd.mean(),
                "q_std": qd.std(0, correction=0).mean(), "bellman_weight": w.mean()}
        if self.updates % hp["policy_delay"] == 0:
            set_requires_grad(self.critic, False)
            try:
                with self.autocast():
                    pa, logp = self._sample(obs)
                    qp = self.critic(obs, pa[:, None])[:, 0].float()      # Q_i(s, a_i)
                aloss = (alpha[:, None] * logp - qp).mean(-1).sum()
                self.actor_opt.zero_grad(set_to_none=True)
                aloss.backward()
                self.actor_opt.step()
            finally:
                set_requires_grad(self.critic, True)
            entropy_gap = (logp.detach() + self.target_entropy)
            alpha_loss = -(self.log_alpha[:, None] * entropy_gap).mean(-1).sum()
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()
            info.update(actor_loss=aloss.detach(), alpha_loss=alpha_loss.detach(),
                        alpha=self.log_alpha.detach().exp().mean(),
                        entropy=-logp.detach().mean())
        if self.updates % hp["target_delay"] == 0:
            soft_update(self.critic_target, self.critic, hp["tau"])
        return info
