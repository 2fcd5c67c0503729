"""Per-rule wall time of a scale's run, from the rules' `benchmark:` files.

    python workflow/scripts/wall_times.py [--scale quick] [--run DIR] [--clock wall|cpu]

Reads results/<scale> (your run), or where that has no timings the committed reference/<scale>;
--run names the run folder.

Prints a markdown table: jobs, total, mean and longest job per rule (seconds of each job's own
wall clock; with --cores 2 two jobs run at once, so the run's wall time is about half the sum).
--clock cpu sums the jobs' CPU seconds instead (snakemake's `cpu_time`), which neither a paused
run (SIGSTOP, a resumed session) nor other load on the machine inflates.
"""
from __future__ import annotations

import argparse
import os
from collections import defaultdict
from pathlib import Path

import pandas as pd

from hypember import config as hc
from hypember import layout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="quick")
    parser.add_argument("--run", type=Path, help="the run folder (default results/<scale>, else reference/<scale>)")
    parser.add_argument("--clock", choices=["wall", "cpu"], default="wall")
    args = parser.parse_args()
    scale = args.scale
    column, unit = {"wall": ("s", "s"), "cpu": ("cpu_time", "CPU s")}[args.clock]
    os.chdir(hc.project_root())
    run = args.run or next((Path(d) for d in (layout.run_dir(scale), layout.evidence_dir(scale))
                            if (Path(d) / "benchmarks").is_dir()), Path(layout.run_dir(scale)))
    root = run / "benchmarks"
    print(f"{run}:\n")
    seconds: dict[str, list[float]] = defaultdict(list)
    for tsv in sorted(root.rglob("*.tsv")):
        rel = tsv.relative_to(root)
        rule = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        if rule in ("train", "sweep"):
            rule = f"{rule} {rel.parts[1]} {rel.parts[2]}"  # per environment and algorithm
        seconds[rule].append(float(pd.read_csv(tsv, sep="\t")[column].iloc[-1]))
    if not seconds:
        raise SystemExit(f"no benchmark files under {root}: run the {scale} scale first")
    print(f"| rule | jobs | total {unit} | mean {unit} | longest {unit} |\n|---|---|---|---|---|")
    total = 0.0
    for rule, s in seconds.items():
        total += sum(s)
        print(f"| {rule} | {len(s)} | {sum(s):.0f} | {sum(s) / len(s):.0f} | {max(s):.0f} |")
    print(f"| all | {sum(map(len, seconds.values()))} | {total:.0f} | | |")
    cube = run / "cubes" / "training.nc"
    if cube.exists() and args.clock == "wall":  # the evaluation during training (wall seconds)
        import xarray as xr

        spent = float(xr.load_dataset(cube, engine="h5netcdf")["eval_wall_time"].sum())
        print(f"\nEvaluation during training: {spent:.0f} s of the train jobs' time, "
              f"{100 * spent / total:.1f} % of all job time.")


if __name__ == "__main__":
    main()
