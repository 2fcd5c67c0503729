"""The evaluation curves of finished training jobs, one row per job: what a candidate setting did.

    python studies/training_curves.py results/long/train/gyre/{sunrise,hypember}/seed0.nc \
        --out studies/results/long_gyre_seed0.md

Per job: the evaluation returns (and success) of each selection at each evaluation point, the
critic loss over the run (means of its tenths) and the last tenth's training return, read from
the job's own file (hypember.cube.read), with the commit, CPU and CPU seconds it recorded.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hypember import cube


def tenths(values: np.ndarray) -> list[float]:
    return [float(np.nanmean(part)) for part in np.array_split(values, 10)]


def row(path: Path) -> list[str]:
    ds = cube.read(path).squeeze()
    selections = [str(s) for s in np.atleast_1d(ds["selection"].values)]
    curves = []
    for sel in selections:
        one = ds.sel(selection=sel) if "selection" in ds.dims else ds
        returns = np.atleast_1d(one["eval_return"].values)
        if "eval_success" in one:  # an environment with a target (the gyre)
            points = [f"{r:,.1f} ({s:.0%})" for r, s in zip(returns, np.atleast_1d(one["eval_success"].values))]
        else:
            points = [f"{r:,.1f}" for r in returns]
        curves.append(f"{sel}: " + ", ".join(points))
    returns = ds["return"].values
    last = float(np.nanmean(returns[-max(1, len(returns) // 10):]))
    critic = ", ".join(f"{c:.3g}" for c in tenths(ds["critic_loss"].values))
    episodes = [int(e) for e in np.atleast_1d(ds["eval_episode"].values)]
    return [f"`{path}`", ds.attrs.get("git_commit", "?")[:7], ds.attrs.get("cpu_model", "?"),
            f"{ds['wall_time'].sum().item():,.0f}", " / ".join(map(str, episodes)), "<br>".join(curves),
            critic, f"{last:,.1f}"]


def markdown(columns: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(columns) + " |", "|---" * len(columns) + "|",
            *("| " + " | ".join(row) + " |" for row in rows)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="+", type=Path, help="per-job training files (results/<scale>/train/...)")
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args()
    lines = [f"`python studies/training_curves.py {' '.join(map(str, args.files))}`", "",
             *markdown(["job", "commit", "CPU", "episodes' wall s", "evaluated after episodes",
                        "evaluation return (success) per selection", "critic loss, tenths of the run",
                        "training return, last tenth"], [row(path) for path in args.files])]
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
