"""The page's number formats and its markdown table."""
from __future__ import annotations

import numpy as np

from hypember.stats import stratified_bootstrap

from .paper import ENV_NAME


def num(x: float, digits: int = 1) -> str:
    if not np.isfinite(x):
        return "-"
    return f"{x:,.0f}" if abs(x) >= 10_000 else f"{x:,.{digits}f}"


def signed(x: float, digits: int = 1) -> str:
    if not np.isfinite(x):
        return "-"
    return f"{x:+,.0f}" if abs(x) >= 10_000 else f"{x:+,.{digits}f}"


def lr(x) -> str:
    return f"{x:.0e}".replace("e-0", "e-")


def squash(value) -> str:
    """An obs_squash setting: off, one number, or per environment."""
    if not value:
        return "off"
    if isinstance(value, dict):
        return ", ".join(f"{ENV_NAME.get(k, k)} {v:g}" for k, v in value.items() if v) or "off"
    return f"{value:g}"


def pct(levels) -> str:
    levels = [round(100 * float(v)) for v in levels]
    return f"{levels[0]} %" if len(levels) == 1 else f"{levels[0]}-{levels[-1]} %"


def table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def interval(values) -> str:
    m, lo, hi = stratified_bootstrap(values)
    return f"{num(m)} [{num(lo)}, {num(hi)}]"
