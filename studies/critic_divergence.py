"""Which training runs' critics blew up, and what came just before (seconds, no training).

    python studies/critic_divergence.py [--scale long] [--env gyre] [--out FILE]
        [--from-jobs] [--results DIR]

Reads a scale's training cube (results/<scale>/cubes/training.nc; with --from-jobs the per-job
training files results/<scale>/train/<env>/<algo>/seed<k>.nc that exist, so a run still in
progress can be read; --results names another results folder, e.g. a worktree's) and prints, per
agent and seed:
- the escapes (gyre): training episodes whose mean cost per step exceeds the most that any step
  inside the domain [0, 2] x [0, 1] can cost (the distance from the farthest target to the far
  corner, squared, plus the action cost of |a|^2 = 2), so the particle certainly left the box,
  where the flow formula grows without bound (such an episode costs thousands where hovering costs
  tens);
- the biggest jump of the critics' disagreement (q_std, ensembles) or of the critic loss (TD3's
  twins have no q_std), as the ratio of the mean over the 5 episodes after an episode to the mean
  over the 5 before it, with that episode's return: an escape there says that its transitions
  set the jump off;
- the critic loss over the last tenth of the episodes against its median over the first half;
- whether the run diverged: its critics' mean Q over the last tenth above the most any value can
  be. Every reward is at most 0, and a soft value's entropy bonus is worth at most alpha log 4 per
  step (the uniform distribution's entropy on the 2-D action box), so Q <= alpha log 4 / (1 -
  gamma), 0 for the TD3 family.
With --extrapolation (gyre; needs the trained models, results/<scale>/train/gyre/<algo>/seed<k>.pt)
it adds what each critic makes of states outside the box: the median of Q(s, pi(s)) over 256
states with the particle moved D to the right of the box (x = 2 + D; targets, flow parameters,
times and y drawn as in the episodes), beside -d^2, the cost of the step from there, above which no
Q can be (every later reward is at most 0; a soft critic may add its entropy bonus, the bound of
the first table), and the share of those states outside the box (D > 0) where Q is above it. An
escaped particle's transitions bootstrap from such states.
Writes markdown to --out (default studies/results/critic_divergence_<scale>_<env>.md).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import xarray as xr

ROOT = Path(__file__).resolve().parents[1]
WINDOW = 5
DISTANCES = (0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)  # to the right of the box's edge x = 2; 0: inside it
LOG4 = float(np.log(4.0))


def in_box_cost_bound(env_kwargs: dict) -> float:
    """The most one gyre step inside [0, 2] x [0, 1] can cost: d^2 to the farthest target plus the
    action cost of |a|^2 = 2 (a in [-1, 1]^2)."""
    (x_lo, x_hi), (y_lo, y_hi) = env_kwargs["x_range"], env_kwargs["y_range"]
    dx, dy = max(x_hi, 2.0 - x_lo), max(y_hi, 1.0 - y_lo)
    return dx**2 + dy**2 + 2.0 * env_kwargs["action_cost"]


def jump(x: np.ndarray) -> tuple[float, int]:
    """(largest ratio of the next WINDOW episodes' mean to the previous WINDOW's, its episode)."""
    best, at = 1.0, -1
    for e in range(WINDOW, len(x) - WINDOW):
        before, after = np.nanmean(x[e - WINDOW:e]), np.nanmean(x[e + 1:e + 1 + WINDOW])
        if before > 0 and after / before > best:
            best, at = after / before, e
    return best, at


def report(ds: xr.Dataset, config: dict, env: str) -> list[str]:
    train = ds.sel(env=env)
    bound = in_box_cost_bound(config["envs"]["gyre"]["kwargs"]) if env == "gyre" else np.inf
    lines = ["| agent | seed | escapes (first episodes) | biggest jump: signal, x, at episode (its "
             "return) | critic loss, last tenth / first half | mean Q, last tenth (bound) | diverged |",
             "|---|---|---|---|---|---|---|"]
    for algo in train["algo"].values:
        run = train.sel(algo=algo)
        if np.isnan(run["critic_loss"].values).all():
            continue  # a reference controller
        for seed in run["seed"].values:
            r = run.sel(seed=seed)
            ret, length = r["return"].values, r["length"].values
            keep = ~np.isnan(ret)
            if not keep.any():
                continue  # a seed not trained (yet: --from-jobs reads a run in progress)
            ret, length = ret[keep], length[keep]
            loss, qm = r["critic_loss"].values[keep], r["q_mean"].values[keep]
            qs = r["q_std"].values[keep] if "q_std" in r else np.full_like(ret, np.nan)
            signal, x = ("q_std", qs) if not np.isnan(qs).all() else ("critic loss", loss)
            escapes = np.where(-ret > bound * length)[0]
            ratio, at = jump(x)
            n = len(ret)
            late, early = np.nanmean(loss[-n // 10:]), np.nanmedian(loss[:n // 2])
            q_late = float(np.nanmean(qm[-n // 10:]))
            alpha = r["alpha"].values[keep] if "alpha" in r else np.zeros_like(ret)
            gamma = config["agent_defaults"]["gamma"]
            q_bound = float(np.nanmax(np.nan_to_num(alpha[-n // 10:]))) * LOG4 / (1 - gamma)
            diverged = q_late > q_bound
            listed = ", ".join(str(e) for e in escapes[:8]) + (", ..." if len(escapes) > 8 else "")
            lines.append(f"| {algo} | {seed} | {len(escapes)} ({listed or '-'}) | {signal} {ratio:.1f}x at "
                         f"{at} ({ret[at]:.0f}) | {late / early:.1f} | {q_late:.1f} ({q_bound:.1f}) | "
                         f"{'**yes**' if diverged else 'no'} |")
    return lines


def extrapolation(models: Path, config: dict, states: int = 256) -> list[str]:
    """Every gyre agent's Q(s, pi(s)) with the particle D to the right of the box (see the module doc)."""
    import torch

    from hypember import agents
    from hypember.envs import make_vec
    from hypember.envs.gyre import observation

    torch.set_num_threads(1)
    kw, steps = config["envs"]["gyre"]["kwargs"], config["envs"]["gyre"]["eval_kwargs"]["max_steps"]
    rng = np.random.default_rng(0)
    target = np.column_stack([rng.uniform(*kw["x_range"], states), rng.uniform(*kw["y_range"], states)])
    mu = np.column_stack([rng.uniform(*kw["beta_range"], states), rng.uniform(*kw["omega_range"], states)])
    t, y, x_in = rng.uniform(0, steps * kw["dt"], states), rng.uniform(0, 1, states), rng.uniform(0, 2, states)
    obs, bound = [], []
    for d in DISTANCES:
        pos = np.column_stack([x_in if d == 0 else np.full(states, 2.0 + d), y])
        obs.append(observation(pos, target, t, mu, mu, kw["A"]))
        bound.append(-np.sum((target - pos) ** 2, axis=1))
    venv = make_vec("gyre", 1)
    spaces = venv.single_observation_space, venv.single_action_space
    head = " | ".join(f"D = {d:g}" for d in DISTANCES)
    lines = [f"| agent | seed | {head} | outside, above the bound |", "|---|---|" + "---|" * (len(DISTANCES) + 1),
             "| bound: -d^2 | | " + " | ".join(f"{np.median(b):,.0f}" for b in bound) + " | |"]
    for path in sorted(models.glob("*/seed*.pt")):
        agent = agents.load(path, *spaces)
        q = [agent.q_values(o, agent.act(o, mode="mean")).mean(0) for o in obs]
        above = np.mean([qd > b for qd, b, d in zip(q, bound, DISTANCES) if d > 0])
        lines.append(f"| {path.parent.name} | {path.stem[4:]} | "
                     + " | ".join(f"{np.median(v):,.0f}" for v in q) + f" | {100 * above:.0f} % |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", default="long")
    ap.add_argument("--env", default="gyre")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--from-jobs", action="store_true", help="read the per-job training files")
    ap.add_argument("--results", type=Path, default=ROOT / "results")
    ap.add_argument("--extrapolation", action="store_true", help="Q outside the box (gyre; reads the models)")
    args = ap.parse_args(argv)
    if args.extrapolation and args.env != "gyre":
        ap.error("--extrapolation: the gyre only (the KS state has no outside)")
    from hypember import config as hc
    from hypember import cube

    config = hc.load(ROOT / "config.yaml", scale=args.scale)
    if args.from_jobs:
        files = sorted((args.results / args.scale / "train" / args.env).glob("*/seed*.nc"))
        if not files:
            ap.error(f"no training files under {args.results / args.scale / 'train' / args.env}")
        ds = cube.merge(files)  # as the pipeline's merge_training does
    else:
        ds = xr.load_dataset(args.results / args.scale / "cubes" / "training.nc", engine="h5netcdf")
    command = " ".join(["python studies/critic_divergence.py", *(argv if argv is not None else sys.argv[1:])])
    text = "\n".join([
        f"Training runs' critics on {args.env} at scale `{args.scale}` (`{command}`; cubes of git "
        f"{ds.attrs.get('git_commit', '?')[:7]}). Escape: a training episode whose mean cost per step "
        f"exceeds the most a step inside the domain can cost; Q's bound: alpha log 4 / (1 - gamma).", "",
        *report(ds, config, args.env), ""])
    if args.extrapolation:
        text += "\n".join([
            "", "Q(s, pi(s)), median over 256 states, with the particle D to the right of the box (the "
            "mean of the critics; bound: -d^2, the step's cost, above which no Q can be):", "",
            *extrapolation(args.results / args.scale / "train" / "gyre", config), ""])
    out = args.out or ROOT / f"studies/results/critic_divergence_{args.scale}_{args.env}.md"
    out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
