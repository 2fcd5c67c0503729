"""What the figure notebooks and the reproduction report share: display names, the paper's order,
the training reward, the plot style and saving. Importing it needs neither torch nor an environment."""
from __future__ import annotations

import math
from pathlib import Path

AGENT_LABELS = {"td3": "TD3", "hyperl": "HypeRL", "polyl0_td3": "PolyL0-TD3", "sunrise": "SUNRISE",
                "hypember": "HypEMBER"}  # in the order of the paper's figures
ENV_LABELS = {"ks": "Kuramoto-Sivashinsky", "gyre": "double gyre"}


def label(algo: str) -> str:
    """An agent's display name (a user's own agent keeps its config name)."""
    return AGENT_LABELS.get(algo, algo)


def in_order(names, order=tuple(AGENT_LABELS)) -> list:
    """`names` in `order`; names not in it (a user's own agent or condition) after, as given."""
    names = [str(n) for n in names]
    return [n for n in order if n in names] + [n for n in names if n not in order]


def algos(ds) -> list:
    """A cube's algorithms in the paper's order."""
    return in_order(ds["algo"].values)


def training_reward(returns, last_fraction: float):
    """Per-seed training reward (Tables 1, 3): the mean return of each seed's last `last_fraction`
    of episodes (rounded half up, at least one). `returns` (..., episode), episodes past the run's
    end dropped. Returns (the rewards, dims of `returns` but episode; the episodes averaged)."""
    last = max(1, math.floor(last_fraction * returns.sizes["episode"] + 0.5))
    return returns.isel(episode=slice(-last, None)).mean("episode"), last


def set_style() -> None:
    """Seaborn's paper style; small inline previews (saved figures use `save`'s dpi)."""
    import matplotlib.pyplot as plt
    import seaborn as sns

    sns.set_theme(style="whitegrid", context="paper")
    plt.rcParams["figure.dpi"] = 60


def save(fig, folder: str | Path, name: str) -> Path:
    """Write `fig` to folder/name.png at 120 dpi, the folder created if needed."""
    path = Path(folder) / f"{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    return path
