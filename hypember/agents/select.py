"""Ensemble formulas: action selection (mean / UCB / UA) and the weighted-Bellman confidence.

Standard deviations over the ensemble are population standard deviations (divide by N), as in
the SUNRISE code (var = mean((Q - mean Q)^2)).
"""
from __future__ import annotations

import torch


def ensemble_std(q: torch.Tensor, dim: int = 0) -> torch.Tensor:
    return q.std(dim=dim, correction=0)


def bellman_weight(q_std: torch.Tensor, temperature: float) -> torch.Tensor:
    """SUNRISE confidence weight w = sigmoid(-std * T) + 0.5, in (0.5, 1]."""
    return torch.sigmoid(-q_std * temperature) + 0.5


def score(q: torch.Tensor, coef: float) -> torch.Tensor:
    """q (members, K, B) -> mean_members + coef * std_members, (K, B)."""
    return q.mean(0) + coef * ensemble_std(q, 0)


def pick(candidates: torch.Tensor, scores: torch.Tensor) -> torch.Tensor:
    """candidates (K, B, A), scores (K, B) -> the best candidate per observation, (B, A)."""
    best = scores.argmax(0)  # (B,)
    return candidates[best, torch.arange(candidates.shape[1], device=candidates.device)]


def ucb_select(candidates: torch.Tensor, q: torch.Tensor, eta: float) -> torch.Tensor:
    """argmax over the K candidates of Q_mean + eta * Q_std (SUNRISE exploration)."""
    return pick(candidates, score(q, eta))


def ua_select(candidates: torch.Tensor, q: torch.Tensor, lam: float) -> torch.Tensor:
    """argmax over the K candidates of Q_mean - lam * Q_std (HypEMBER's uncertainty-aware pick)."""
    return pick(candidates, score(q, -lam))


def mean_select(candidates: torch.Tensor) -> torch.Tensor:
    """Average of the candidates (SUNRISE's evaluation action: the mean of the actors' means)."""
    return candidates.mean(0)
