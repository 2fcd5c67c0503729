"""The paper's claims against a run's cubes: paper.yaml (the paper's numbers and claims, each typed
once), verdict (a comparison, the verdict rule and its words), run (a run's cubes, from a folder or
from datasets), claims (each claim as a function of a Run, the registry) and render (the markdown
of REPRODUCTION.md, whose blocks workflow/scripts/reproduction.py gives to cog)."""
from .claims import CLAIMS, PROJECT_CLAIMS, Claim, Versus, results
from .run import Run
from .verdict import WORD, Comparison, Result, judge, per_env, summary

__all__ = ["CLAIMS", "PROJECT_CLAIMS", "WORD", "Claim", "Comparison", "Result", "Run", "Versus", "judge",
           "per_env", "results", "summary"]
