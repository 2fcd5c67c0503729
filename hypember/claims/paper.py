"""The paper's numbers and claims, read from paper.yaml (package data): each number typed once."""
from __future__ import annotations

from importlib import resources

import yaml

DATA = yaml.safe_load(resources.files(__package__).joinpath("paper.yaml").read_text())

AGENTS = tuple(DATA["agents"])  # the paper's tables' order
ENSEMBLES = tuple(DATA["ensembles"])
SCENARIOS = tuple(DATA["scenarios"])
CONDITIONS = tuple(DATA["conditions"])
ENVS = tuple(DATA["envs"])
ENV_NAME = {env: e["name"] for env, e in DATA["envs"].items()}
TRAINING_TABLE = {env: e["training_table"] for env, e in DATA["envs"].items()}
CASE_LEVELS = {env: e["case_levels"] for env, e in DATA["envs"].items()}
PAPER_SEEDS = DATA["training"]["seeds"]
PAPER = {"training": {env: {a: tuple(v) for a, v in DATA["training"][env].items()} for env in ENVS},
         "cases": {env: DATA["cases"][env] for env in ENVS}}


def training_order(env: str) -> list[str]:
    """The agents in the order of their paper training reward, best first."""
    return sorted(PAPER["training"][env], key=lambda a: -PAPER["training"][env][a][0])


def case_best(env: str, condition: str) -> str:
    """The agent with the paper's best fixed-case return of `env` under `condition`."""
    paper = PAPER["cases"][env]
    return max(paper, key=lambda a: paper[a][condition])


def paper_text(template: str) -> str:
    """A claim's `paper` text, its format fields filled from the numbers above."""
    from hypember.figures import label

    training = "; ".join(f"{ENV_NAME[env]} " + ", ".join(f"{label(a)} {PAPER['training'][env][a][0]:.1f}"
                                                        for a in training_order(env)) for env in ENVS)
    cases = "; ".join(f"{ENV_NAME[env]} best: " + ", ".join(label(case_best(env, c)) for c in CONDITIONS)
                      for env in ENVS)
    return template.format(training=f"{training} ({PAPER_SEEDS} seeds)",
                           cases_best=f"{cases} ({', '.join(CONDITIONS)})", case=PAPER["cases"])
