"""The committed runs: read-only evidence in reference/<scale>/, apart from what a run writes.

A run writes only results/<scale>/, which git ignores. The evidence has the same layout: the cubes,
tables and figures, and, for a run made in parts, its per-job results, timings, text logs and
Snakemake's records of them (records/), so that the run can be resumed or extended on any clone.

    python -m hypember.evidence add long [--root DIR]   # a run's results (DIR's) into the evidence
    python -m hypember.evidence resume long             # the evidence into results/long: Snakemake
                                                        # then runs only what the evidence lacks
"""
from __future__ import annotations

import argparse
import base64
import filecmp
import os
import shutil
import sys
import time
from pathlib import Path

from hypember import atomic, layout
from hypember import config as hc

RECORDS = "records"
# What the evidence keeps of a run, per folder: not the models, checkpoints or executed notebooks
# (large, and not needed once a run's sweeps and cases exist).
KEPT = {"train": "*.nc", "sweep": "*.nc", "cases": "*.nc", "benchmarks": "*.tsv", "logs": "*.log",
        "cubes": "*.nc", "tables": "*", "figures": "*"}
METADATA = Path(".snakemake") / "metadata"  # Snakemake's records, one per output file
PER_JOB = ("train", "sweep", "cases", "benchmarks", "logs")  # older than the merges made from them


def reference_dir(scale: str, root: str | Path | None = None) -> Path:
    """The committed evidence of `scale` (it may not exist)."""
    return Path(root or hc.project_root()) / layout.evidence_dir(scale)


def cubes(scale: str, root: str | Path | None = None) -> Path:
    """The folder of the committed merged cubes of `scale`: what the report and notebooks read."""
    return reference_dir(scale, root) / "cubes"


def kept_files(run: Path) -> list[Path]:
    """The files of a run folder (results/<scale> or reference/<scale>) that the evidence keeps,
    relative to it: not the text log of a job still running (whose result is not there yet)."""
    found = []
    for folder, pattern in KEPT.items():
        found += [p.relative_to(run) for p in sorted((run / folder).rglob(pattern)) if p.is_file()]
    return [rel for rel in found if not unfinished_log(run, rel)]


def unfinished_log(run: Path, rel: Path) -> bool:
    """Whether `rel` is the text log of a train, sweep or cases job whose result is missing."""
    if rel.parts[0] != "logs" or len(rel.parts) < 2 or rel.parts[1] not in ("train", "sweep", "cases"):
        return False
    return not (run / Path(*rel.parts[1:]).with_suffix(".nc")).exists()


def record_name(scale: str, rel: Path) -> Path:
    """Snakemake's metadata record of the file `rel` of a run of `scale`: the base64 name of its
    path, split into folders marked "@" where it is longer than a file name may be."""
    path = f"{layout.run_dir(scale)}/{rel.as_posix()}"
    b64 = base64.urlsafe_b64encode(path.encode()).decode()
    parts = [b64[i:i + 254] for i in range(0, len(b64), 254)]
    return Path(*["@" + p for p in parts[:-1]], parts[-1])


def copy_missing_or_changed(src: Path, dest: Path, overwrite: bool) -> str:
    """Copy `src` to `dest`; "new", "changed" or "same" (with `overwrite` False a file there stays)."""
    if dest.exists() and (not overwrite or filecmp.cmp(src, dest, shallow=False)):
        return "same"
    state = "changed" if dest.exists() else "new"
    with atomic.write(dest) as tmp:
        shutil.copy2(src, tmp)
    return state


def add(scale: str, root: str | Path | None = None, project: str | Path | None = None) -> dict:
    """Copy what the evidence keeps of `root`'s results/<scale> (default: this project's), with
    Snakemake's records of it, into reference/<scale>; files already there that the run lacks stay
    (a run in parts adds a sitting at a time). Returns the counts of new, changed and same files."""
    project = Path(project or hc.project_root())
    root = Path(root or project)
    run, dest = root / layout.run_dir(scale), reference_dir(scale, project)
    if not run.is_dir():
        raise FileNotFoundError(f"no run to add: {run} does not exist")
    counts = {"new": 0, "changed": 0, "same": 0}
    for rel in kept_files(run):
        counts[copy_missing_or_changed(run / rel, dest / rel, overwrite=True)] += 1
        record = record_name(scale, rel)
        if (root / METADATA / record).is_file():
            copy_missing_or_changed(root / METADATA / record, dest / RECORDS / record, overwrite=True)
    return counts


def resume(scale: str, project: str | Path | None = None) -> dict:
    """Copy the evidence of `scale` into results/<scale>, and the records of its files into
    .snakemake/, where the run lacks them (a file the run has stays). The copies' times follow the
    DAG (per-job results, then cubes, then tables and figures), so Snakemake sees them up to date and
    runs only what the evidence lacks. Returns the counts of files copied and already there."""
    project = Path(project or hc.project_root())
    source, run = reference_dir(scale, project), project / layout.run_dir(scale)
    if not source.is_dir():
        raise FileNotFoundError(f"no evidence of scale '{scale}': {source} does not exist")
    counts = {"copied": 0, "there": 0}
    now = time.time()
    for rel in kept_files(source):
        state = copy_missing_or_changed(source / rel, run / rel, overwrite=False)
        counts["copied" if state == "new" else "there"] += 1
        if state == "new":
            stamp = now - 2 if rel.parts[0] in PER_JOB else now - 1 if rel.parts[0] == "cubes" else now
            os.utime(run / rel, (stamp, stamp))
        record = record_name(scale, rel)
        if (source / RECORDS / record).is_file():
            copy_missing_or_changed(source / RECORDS / record, project / METADATA / record, overwrite=False)
    return counts


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hypember.evidence", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["add", "resume"])
    ap.add_argument("scale")
    ap.add_argument("--root", type=Path, help="add: the project whose results/<scale> to add "
                    "(default this one; e.g. a worktree pinned at the run's commit)")
    args = ap.parse_args(argv)
    run, evidence = layout.run_dir(args.scale), layout.evidence_dir(args.scale)
    try:
        if args.command == "add":
            counts = add(args.scale, args.root)
            print(f"{evidence}: {counts['new']} new, {counts['changed']} changed, "
                  f"{counts['same']} unchanged files; commit them with `git add {evidence}`")
        else:
            counts = resume(args.scale)
            print(f"{run}: {counts['copied']} files copied from {evidence}, "
                  f"{counts['there']} already there; go on with "
                  f"`snakemake --cores 2 --config scale={args.scale}`")
    except FileNotFoundError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
