"""Names of the evaluation action selections, the one place they are spelled.

    "mean"        the deterministic policy: act(mode="mean") (an ensemble averages its actors)
    "ua_<lambda>" uncertainty-aware: act(mode="ua", lam=lambda), argmax Q_mean - lambda Q_std
"""
from __future__ import annotations

MEAN = "mean"
UA_PREFIX = "ua_"


def ua(lam: float) -> str:
    """The name of the UA selection with this lambda (0.25 -> "ua_0.25")."""
    return f"{UA_PREFIX}{lam:g}"


def is_ua(name: str) -> bool:
    return name.startswith(UA_PREFIX)


def act_kwargs(name: str) -> dict:
    """The act() arguments of selection `name`: "mean" -> mode mean; "ua_<lam>" -> mode ua, lam."""
    if name == MEAN:
        return {"mode": "mean"}
    if is_ua(name):
        try:
            return {"mode": "ua", "lam": float(name[len(UA_PREFIX):])}
        except ValueError:
            pass
    raise ValueError(f"selection={name!r} is invalid: must be {MEAN!r} or '{UA_PREFIX}<lambda>'")
