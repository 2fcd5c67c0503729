"""The verdict rule: a claim's paired comparisons, each resolved where its interval excludes zero,
and the one word the claim takes from them."""
from __future__ import annotations

from dataclasses import dataclass, field

from hypember.stats import paired, probability_of_improvement

from .fmt import signed
from .paper import ENV_NAME


@dataclass
class Comparison:
    """One paired difference, signed so that above zero is the claim's way."""
    what: str
    mean: float
    low: float
    high: float
    above: int
    seeds: int
    env: str = ""
    poi: float = float("nan")  # the probability of improvement over seeds (rliable's)
    norm: float = float("nan")  # a competence check's agent on the scale 0 = zero action, 1 = classical

    @classmethod
    def of(cls, what, a, b):
        d = paired(a, b)
        return cls(what, d["mean"], d["low"], d["high"], d["above"], d["seeds"], poi=probability_of_improvement(a, b))

    @property
    def word(self) -> str:
        if self.low > 0:
            return "holds"
        if self.high < 0:
            return "against"
        return "not resolved"

    def text(self) -> str:
        return (f"{signed(self.mean)} [{signed(self.low)}, {signed(self.high)}] "
                f"{self.above}/{self.seeds}")


@dataclass
class Result:
    """A claim at one scale: its cell, its word and every comparison it made."""
    cell: str
    word: str
    comparisons: list = field(default_factory=list)


def judge(comparisons) -> str:
    """holds: every comparison resolved the claim's way; against: some resolved against it and none
    its way; partly / mixed; not resolved: none resolved. A comparison may be given as its word."""
    words = [c if isinstance(c, str) else c.word for c in comparisons]
    held, against = words.count("holds"), words.count("against")
    if held == len(words):
        return "holds"
    if held and against:
        return "mixed"
    if held:
        return "partly"
    return "against" if against else "not resolved"


def summary(env, comparisons) -> str:
    """One environment's part of a cell: the weakest comparison (lowest mean) and the counts."""
    weakest = min(comparisons, key=lambda c: c.mean)
    if len(comparisons) == 1:
        return f"{ENV_NAME[env]} {weakest.what}: {weakest.text()}"
    words = [c.word for c in comparisons]
    return (f"{ENV_NAME[env]} {words.count('holds')} of {len(words)} hold, {words.count('against')} against; "
            f"weakest {weakest.what}: {weakest.text()}")


def per_env(parts: dict) -> Result:
    """A claim tested per environment: {env: [Comparison]} -> one Result."""
    for env, cs in parts.items():
        for c in cs:
            c.env = env
    comparisons = [c for cs in parts.values() for c in cs]
    return Result("; ".join(summary(env, cs) for env, cs in parts.items()), judge(comparisons), comparisons)


# one word per cell of the verdict table
WORD = {"holds": "holds", "partly": "partly", "mixed": "mixed", "against": "against",
        "not resolved": "unresolved", "not testable": "untestable", "seen, one seed": "seen",
        "not seen, one seed": "unseen"}
