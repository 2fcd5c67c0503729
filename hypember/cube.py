"""Result schema and atomic netCDF I/O.

Every result file the pipeline writes goes through `write`, so each carries CF attributes and the
provenance needed to trace it back to a config and a commit. Per-run files are labelled by scalar
coordinates (or attributes) named like the cube dimensions (`env`, `algo`, `seed`, `scenario`);
`merge` turns those labels into dimensions and combines the runs into one cube.
"""

from __future__ import annotations

import datetime
import functools
import importlib.metadata
import json
import subprocess
from pathlib import Path

import numpy as np
import torch
import xarray as xr

from hypember import atomic, layout, runtime
from hypember.digest import digest

ENGINE = "h5netcdf"
ROOT = Path(__file__).resolve().parents[1]

# Labels of a per-run file that become cube dimensions, and the canonical dimension order.
IDENTITY = ("env", "algo", "seed", "scenario")
PROVENANCE = ("source", "hypember_version", "git_commit", "torch_version", "numpy_version", "config",
              "config_hash", "scale", "device", "precision", "compile", "cpu_model", "cpu_capability",
              "cpu_matrix_units", "torch_threads", "wall_time_s")
ORDER = ("env", "algo", "seed", "scenario", "level", "selection", "episode", "step", "x")
# What each job recorded of its code and machine, kept per job in a merged cube (whose attributes
# are the merge job's own): one cube's jobs may span sittings, commits and CPUs.
JOB_PROVENANCE = ("git_commit", "cpu_model", "cpu_capability", "torch_threads", "precision")

# long_name and units (CF: "1" for dimensionless quantities and counts) of known variables.
KNOWN = {
    "return": ("episode return (undiscounted sum of rewards)", "1"),
    "length": ("episode length in RL steps", "1"),
    "success": ("target reached before the time limit (1) or not (0)", "1"),
    "terminated": ("episode ended by termination rather than the time limit (1) or not (0)", "1"),
    "final_distance": ("distance to the target at the end of the episode", "1"),
    "critic_loss": ("critic loss, mean over the episode's updates", "1"),
    "actor_loss": ("actor loss, mean over the episode's updates", "1"),
    "alpha_loss": ("entropy-coefficient loss, mean over the episode's updates", "1"),
    "wall_time": ("wall-clock time of the episode (collection and updates)", "s"),
    "updates": ("agent updates done by the end of the episode", "1"),
    "eval_return": ("mean return of the deterministic policy on the evaluation episodes", "1"),
    "eval_success": ("fraction of the evaluation episodes that reach the target", "1"),
    "eval_episode": ("training episodes completed at the evaluation", "1"),
    "eval_updates": ("agent updates done at the evaluation", "1"),
    "eval_wall_time": ("wall-clock time of the evaluation", "s"),
    "eval_train_wall_time": ("wall-clock training time (episodes' collection and updates) before the evaluation", "s"),
    "sensors": ("observed sensor values", "1"),
    "obs": ("observation seen by the agent", "1"),
    "action": ("action", "1"),
    "actions": ("action", "1"),
    "reward": ("reward", "1"),
    "q_mean": ("ensemble mean of Q of the chosen action", "1"),
    "q_std": ("ensemble standard deviation of Q of the chosen action", "1"),
    **{f"job_{k}": (f"{k} recorded by the job that made this entry", None) for k in JOB_PROVENANCE},
    "mu": ("system parameter", "1"),
    "env": ("environment", ""),
    "algo": ("algorithm", ""),
    "seed": ("training seed", "1"),
    "episode": ("episode index", "1"),
    "scenario": ("perturbation scenario", ""),
    "level": ("perturbation level (fraction of the signal)", "1"),
    "selection": ("action selection at evaluation", ""),
    "step": ("RL step", "1"),
    "x": ("position", "1"),
}


@functools.cache
def git_commit() -> str:
    """Commit of the project checkout, with "-dirty" for uncommitted changes to tracked files
    outside reference/ (evidence being added is not code); "unknown" without git."""
    if not (ROOT / ".git").exists():
        return "unknown"
    git = ["git", "-C", str(ROOT)]
    try:
        head = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10)
        changed = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no", "--", ".",
                                  f":(exclude){layout.EVIDENCE}"],
                                 capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if head.returncode or not head.stdout.strip():
        return "unknown"
    dirty = "-dirty" if changed.returncode or changed.stdout.strip() else ""
    return head.stdout.strip() + dirty


def version() -> str:
    try:
        return importlib.metadata.version("hypember")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def config_hash(config) -> str:
    """First 16 hex digits of the sha256 of the sorted-key JSON of `config` (= config.digest)."""
    return digest(config)


def provenance(config=None, *, scale=None, device=None, wall_time_s=None) -> dict:
    """Global attributes that say which code, config and machine produced a file."""
    attrs = {
        "source": f"hypember {version()} (git {git_commit()})",
        "hypember_version": version(),
        "git_commit": git_commit(),
        "torch_version": str(torch.__version__),
        "numpy_version": np.__version__,
        # bit-identity holds per CPU kind: another CPU rounds differently from the first update on
        "cpu_model": runtime.cpu_model(),
        "cpu_capability": runtime.cpu_capability(),
        "cpu_matrix_units": runtime.cpu_matrix_units(),
        "torch_threads": torch.get_num_threads(),
    }
    if config is not None:
        attrs["config"] = json.dumps(config, sort_keys=True, default=str)
        attrs["config_hash"] = config_hash(config)
        scale = scale if scale is not None else config.get("scale")
        settings = config.get("runtime", config.get("agent", {}))  # a train job's runtime is in its agent
        device = device if device is not None else settings.get("device")
        for key in ("precision", "compile"):
            if settings.get(key) is not None:
                attrs[key] = str(settings[key])
    if device == "auto":  # record what "auto" meant on this machine
        device = f"auto ({runtime.resolve_device('auto').type})"
    for key, value in (("scale", scale), ("device", device), ("wall_time_s", wall_time_s)):
        if value is not None:
            attrs[key] = value if isinstance(value, (int, float)) else str(value)
    return attrs


def _as_str(var: xr.DataArray) -> xr.DataArray:
    if var.dtype == object and var.size and all(isinstance(v, str) for v in np.ravel(var.values)):
        return var.astype(str)
    return var


def _strings(ds: xr.Dataset) -> xr.Dataset:
    """netCDF strings come back as object arrays; give them a str dtype so coords compare and sort."""
    return ds.assign_coords({n: _as_str(ds[n]) for n in ds.coords}).assign(
        {n: _as_str(ds[n]) for n in ds.data_vars})


def _annotate(ds: xr.Dataset) -> xr.Dataset:
    """Fill in CF long_name and units where missing (strings have no units)."""
    ds = ds.copy()
    for name in list(ds.variables):
        var = ds[name]
        long_name, units = KNOWN.get(name, (name.replace("_", " "), "1"))
        var.attrs.setdefault("long_name", long_name)
        if var.dtype.kind not in "USO":
            var.attrs.setdefault("units", units)
    return _strings(ds)


def write(ds: xr.Dataset, path, *, config=None, title="hypember result", scale=None, device=None,
          wall_time_s=None) -> Path:
    """Write `ds` atomically (temporary file in the same folder, then rename) with CF attributes.

    A reader never sees a half-written file, and a killed job leaves the old file or none.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = _annotate(ds.drop_encoding())  # encodings read from a source file may not fit the new data
    stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    history = f"{stamp} written by hypember.cube.write"
    fresh = provenance(config, scale=scale, device=device, wall_time_s=wall_time_s)
    kept = {k: v for k, v in ds.attrs.items()  # provenance of merged inputs is not this file's
            if k not in PROVENANCE and v is not None and not isinstance(v, bool)}
    ds.attrs = {**kept,
                "Conventions": "CF-1.8", "title": title,
                "history": "\n".join(filter(None, [ds.attrs.get("history"), history])), **fresh}
    with atomic.write(path) as tmp:
        ds.to_netcdf(tmp, engine=ENGINE)
    return path


def read(path) -> xr.Dataset:
    """Load a result file fully into memory (never keep a file open that another job may rewrite)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: result file missing; run the job that writes it "
                                f"(snakemake {path})")
    try:
        ds = xr.load_dataset(path, engine=ENGINE)
    except Exception as err:
        raise OSError(f"{path}: unreadable or corrupt netCDF file ({err}); delete it and rerun "
                      f"the job that writes it (snakemake {path})") from err
    return _strings(ds)


def _label_dims(ds: xr.Dataset) -> xr.Dataset:
    """Turn scalar identity coordinates or attributes (env, algo, seed, scenario) into length-1 dims.

    Booleans become 0/1 floats so the outer join can fill missing entries with NaN.
    """
    ds = ds.assign({n: v.astype(float) for n, v in ds.data_vars.items() if v.dtype == bool})
    for key in IDENTITY:
        if key in ds.dims:
            continue
        if key in ds.coords:
            ds = ds.expand_dims(key)
        elif key in ds.attrs:
            ds = ds.expand_dims({key: [ds.attrs[key]]})
        ds.attrs.pop(key, None)
    return ds


def _split_labels(ds: xr.Dataset) -> list[xr.Dataset]:
    """One dataset per combination of identity labels: a file that stands for several seeds (a
    reference controller's one evaluation) becomes one block per seed, so the blocks tile the
    cube's hypercube like the agents' single-seed files."""
    blocks = [ds]
    for key in IDENTITY:
        blocks = [b.isel({key: [i]}) for b in blocks for i in range(b.sizes.get(key, 1))] \
            if ds.sizes.get(key, 1) > 1 else blocks
    return blocks


def merge(paths) -> xr.Dataset:
    """Combine per-run files into one cube over their identity labels.

    The non-identity dimensions (episode, level, selection) are first aligned to their union, so
    `combine_by_coords` concatenates only along the identity dimensions: runs of different lengths
    or TD3 agents that only have the `mean` selection become NaN where they have no entry.
    """
    dsets = [one for p in paths for one in _split_labels(_job_provenance(_label_dims(read(p))))]
    if not dsets:
        raise ValueError("merge: no files given")
    dims = set().union(*(d.dims for d in dsets))
    dsets = xr.align(*dsets, join="outer", exclude=[d for d in dims if d in IDENTITY])
    cube = xr.combine_by_coords(dsets, join="outer", compat="no_conflicts", coords="different",
                                data_vars="all", combine_attrs="drop_conflicts")
    cube = cube.assign({f"job_{k}": cube[f"job_{k}"].fillna("").astype(str) for k in JOB_PROVENANCE})
    return cube.transpose(*[d for d in ORDER if d in cube.dims], ...)


def _job_provenance(ds: xr.Dataset) -> xr.Dataset:
    """A per-job file's provenance attributes as variables over its identity dimensions (a file
    that stands for several seeds stands for them with one provenance), which the merge keeps."""
    dims = [d for d in IDENTITY if d in ds.dims]
    shape = [ds.sizes[d] for d in dims]
    return ds.assign({f"job_{k}": (dims, np.full(shape, str(ds.attrs.get(k, "")), dtype=object))
                      for k in JOB_PROVENANCE})
