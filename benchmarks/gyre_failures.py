"""Where the trained gyre agents lose their return (issue 13; not in CI, seconds on one core).

    python benchmarks/gyre_failures.py [--scale quick] [--algos hyperl,td3] [--seeds 0,1,2]

Rolls out each trained agent of a scale (results/<scale>/train/gyre/<algo>/seed<k>.pt, the
deterministic `mean` selection), the classical controller and zero action on the training
evaluation's pinned full-length episodes, and prints per policy: the return split into its
distance part (sum of d^2) and its action part (sum of 0.4 |a|^2), the success rate, and for the
episodes that end more than the target radius away, the mean distance to the target and the mean
|a| over their last 100 steps (|a| = 1 is full speed along an axis, sqrt 2 the box's corner), and
for an agent the mean over its critics of Q(s, pi(s)) in those hovering states beside what hovering
forever costs, the mean per-step cost there over (1 - gamma). Writes
benchmarks/results/gyre_failures_<scale>.md.
"""
from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def rollout(venv, options, policy, tail: int = 100):
    """Every pinned episode to its end: distance and action parts of the return, success, and the
    mean distance and |a| over the last `tail` steps of each episode."""
    obs, _ = venv.reset(seed=0, options=options)
    n = obs.shape[0]
    live, success = np.ones(n, bool), np.zeros(n, bool)
    dist_part, act_part = np.zeros(n), np.zeros(n)
    dists, speeds, states, costs = [], [], [], []
    cost = venv.action_cost
    while live.any():
        a = np.clip(policy(obs), -1.0, 1.0)
        d = np.sqrt(np.sum(obs[:, :2] ** 2, axis=1))  # obs = [dx, dy, zeta, beta, omega]
        step_cost = d**2 + cost * np.sum(a**2, axis=1)
        dist_part += live * d**2
        act_part += live * cost * np.sum(a**2, axis=1)
        dists.append(np.where(live, d, np.nan))
        speeds.append(np.where(live, np.sqrt(np.sum(a**2, axis=1)), np.nan))
        states.append(obs.copy())
        costs.append(np.where(live, step_cost, np.nan))
        obs, _, terminated, truncated, _ = venv.step(a)
        success |= live & terminated
        live &= ~(terminated | truncated)
    dists, speeds = np.array(dists)[-tail:], np.array(speeds)[-tail:]
    failed = ~success
    hovering = np.array(states)[-tail:][:, failed].reshape(-1, obs.shape[1])  # failed: live to the end
    with warnings.catch_warnings():  # episodes that ended before the tail have no tail mean
        warnings.simplefilter("ignore", RuntimeWarning)
        return (dist_part, act_part, success, np.nanmean(dists, axis=0), np.nanmean(speeds, axis=0),
                hovering, float(np.nanmean(np.array(costs)[-tail:][:, failed])) if failed.any() else np.nan)


def main() -> None:
    from hypember import agents, config as hc, controllers, evaluate
    from hypember.envs import make_vec

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", default="quick")
    ap.add_argument("--algos", default="hyperl,td3")
    ap.add_argument("--seeds", default="0,1,2")
    args = ap.parse_args()
    os.chdir(ROOT)
    import torch

    torch.set_num_threads(1)
    job = hc.train_job(hc.load(scale=args.scale), "gyre", args.algos.split(",")[0], 0)
    episodes = job["eval_episodes"]
    options, kwargs = evaluate.episode_options("gyre", job["eval_env_kwargs"], episodes=episodes,
                                               seed=job["eval_seed"])
    venv = make_vec("gyre", episodes, **kwargs)
    obs_space, act_space = venv.single_observation_space, venv.single_action_space
    policies = {"classical": (controllers.make("classical", "gyre", act_space).act, None),
                "zero": (lambda o: np.zeros((o.shape[0], 2)), None)}
    for algo in args.algos.split(","):
        for seed in map(int, args.seeds.split(",")):
            agent = agents.load(f"results/{args.scale}/train/gyre/{algo}/seed{seed}.pt", obs_space, act_space)
            policies[f"{algo} seed {seed}"] = (lambda o, agent=agent: agent.act(o, mode="mean"), agent)

    lines = [f"Gyre, scale `{args.scale}`, the training evaluation's {episodes} pinned full-length "
             f"episodes (`python benchmarks/gyre_failures.py --scale {args.scale} --algos {args.algos} "
             f"--seeds {args.seeds}`). Failed: the episodes that never reach the target; their "
             "distance and |a| are means over their last 100 steps.", "",
             "| policy | return | distance part | action part | success | failed: distance to target | "
             "failed: mean abs(a) | failed: Q(s, pi(s)) | failed: hovering forever |",
             "|---|---|---|---|---|---|---|---|---|"]
    gamma = job["agent"]["gamma"]
    for name, (policy, agent) in policies.items():
        dist_part, act_part, success, d_tail, a_tail, hovering, step_cost = rollout(venv, options, policy)
        failed = ~success
        q = forever = "-"
        if agent is not None and len(hovering):
            q = f"{agent.q_values(hovering, policy(hovering)).mean():.1f}"
            forever = f"{-step_cost / (1 - gamma):.1f}"
        lines.append(f"| {name} | {-(dist_part + act_part).mean():.1f} | {-dist_part.mean():.1f} | "
                     f"{-act_part.mean():.1f} | {success.mean():.1f} | "
                     f"{' '.join(f'{x:.2f}' for x in d_tail[failed]) or '-'} | "
                     f"{' '.join(f'{x:.2f}' for x in a_tail[failed]) or '-'} | {q} | {forever} |")
    text = "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "benchmarks" / "results" / f"gyre_failures_{args.scale}.md"
    out.write_text(text)


if __name__ == "__main__":
    main()
