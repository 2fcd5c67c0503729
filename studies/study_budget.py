"""Return against CPU-seconds for a few training settings per agent (the gyre's budget study; not in CI).

    python studies/study_budget.py [--env ks] [--agents td3,hyperl,sunrise]
                                      [--updates-per-episode 25,100,250]
                                      [--runs td3:25,td3:100:agent.explore_noise=0.3;agent.gamma=0.995,...]
                                      [--seeds 0,1,2] [--updates 15000] [--jobs 2] [--name _explore]

Each run is the quick scale's training job (seed 0, or each of --seeds) with its updates per
episode changed and, after a second colon, any keys of the job slice set (agent.<hparam>,
env_kwargs.<kwarg>, ...). The updates per episode are the update-to-data ratio (25 is quick's KS
setting, 250 one update per environment step of its 250-step training episodes); a run lasts as
many episodes as `--updates` updates need (at least quick's). Every sixth of the run the
deterministic policy is evaluated on the training evaluation's 10 pinned full-length episodes (the
`mean` selection), and the classical controller and zero action once on the same episodes. Prints
and writes (studies/results/study_budget_<env><name>.md and .json) each run's evaluation curve
against its training CPU-seconds (one thread per run, `--jobs` runs at a time), so settings compare
at equal cost.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]


def override(job: dict, setting: str) -> dict:
    """`job` with `key.sub=value;...` set (keys of the job slice, e.g. agent.gamma=0.995,
    env_kwargs.max_steps=801); values are YAML."""
    import yaml

    for item in filter(None, setting.split(";")):
        key, value = item.split("=", 1)
        *path, last = key.split(".")
        node = job
        for k in path:
            node = node[k]
        if last not in node:
            raise KeyError(f"{key}: not a key of the job slice")
        node[last] = yaml.safe_load(value)
    return job


def run(env_name: str, algo: str, updates_per_episode: int, updates: int, setting: str = "",
        seed: int = 0) -> dict:
    import gymnasium as gym
    import torch

    from hypember import agents, envs, jobs, train
    from hypember import config as hc

    torch.set_num_threads(1)
    config = hc.load(ROOT / "config.yaml", scale="quick")
    job = override(hc.train_job(config, env_name, algo, seed=seed), setting)
    episodes = max(job["episodes"], math.ceil(updates / updates_per_episode) + job["warmup_episodes"])
    env = gym.make(envs.register(env_name, job["env_class"]).gym_id, **job["env_kwargs"])
    agent = agents.make(algo, env.observation_space, env.action_space, **job["agent"])
    started = time.process_time()
    log = train.run(env, agent, episodes=episodes, warmup_episodes=job["warmup_episodes"],
                    updates_per_episode=updates_per_episode, batch_size=job["batch_size"],
                    replay_size=job["replay_size"], seed=seed, log_every=10**9, progress=False,
                    evaluator=jobs.evaluator(job), eval_every=max(1, episodes // 6))
    curve = log["eval_return"].sel(selection="mean")
    success = log["eval_success"].sel(selection="mean") if "eval_success" in log else curve * math.nan
    return {"env": env_name, "algo": algo, "updates_per_episode": updates_per_episode,
            "setting": setting, "seed": seed,
            "episodes": episodes, "cpu_s": time.process_time() - started,
            "train_cpu_s": [float(x) for x in log["eval_train_wall_time"].values],
            "updates": [int(x) for x in log["eval_updates"].values],
            "return": [float(x) for x in curve.values],
            "success": [float(x) for x in success.values],
            # a diverging critic shows here first: its loss and mean Q per tenth of the episodes
            "critic_loss": tenths(log["critic_loss"].values),
            "q_mean": tenths(log["q_mean"].values) if "q_mean" in log else []}


def tenths(x) -> list[float]:
    """Means over each tenth of the episodes (NaN episodes, e.g. warm-up, left out)."""
    return [float(np.nanmean(part)) if np.isfinite(part).any() else math.nan
            for part in np.array_split(np.asarray(x, float), 10)]


def references(env_name: str) -> dict:
    from hypember import config as hc
    from hypember import jobs

    config = hc.load(ROOT / "config.yaml", scale="quick")
    out = {}
    for ref in hc.references(config):
        job = hc.reference_eval_job(config, env_name, ref)
        point = jobs.evaluator(job)(jobs.policy({**job, "env_kwargs": job["eval_env_kwargs"]}))
        out[ref] = float(point["eval_return"][0])
        if "eval_success" in point:
            out[ref + "_success"] = float(point["eval_success"][0])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="ks")
    ap.add_argument("--agents", default="td3,hyperl,sunrise")
    ap.add_argument("--updates-per-episode", default="25,100,250")
    ap.add_argument("--runs", help="agent:updates_per_episode[:key=value;...],... instead of every "
                    "agent x setting (keys of the job slice, e.g. td3:100:agent.gamma=0.995)")
    ap.add_argument("--seeds", default="0", help="training seeds of every run")
    ap.add_argument("--updates", type=int, default=15000, help="updates of every run (at least quick's episodes)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--name", default="", help="suffix of the output files (study_budget_<env><name>)")
    args = ap.parse_args(argv)
    settings = [(a, u, "") for a in args.agents.split(",") for u in args.updates_per_episode.split(",")]
    if args.runs:
        settings = [(*r.split(":", 2), "")[:3] for r in args.runs.split(",")]
    seeds = [int(x) for x in args.seeds.split(",")]
    refs = references(args.env)
    with ProcessPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(run, args.env, a, int(u), args.updates, o, seed)
                   for a, u, o in settings for seed in seeds]
        runs = [f.result() for f in futures]

    def success(ref):
        return f" (success {refs[ref + '_success']:.0%})" if ref + "_success" in refs else ""

    command = " ".join(["python studies/study_budget.py", *(argv if argv is not None else sys.argv[1:])])
    lines = [f"Return against training seconds (one core per run) on {args.env} (`{command}`): the quick "
             f"scale's training job with its updates per episode (and the setting shown) changed, evaluated "
             f"on the training evaluation's "
             f"10 pinned full-length episodes (mean selection). "
             f"On these episodes classical control earns {refs['classical']:.1f}{success('classical')} "
             f"and zero action {refs['zero']:.1f}{success('zero')}; 2 x classical is {2 * refs['classical']:.1f}.", "",
             "| agent | setting | seed | updates / episode | episodes | CPU-s at the evaluations "
             "| return at the evaluations | success at the evaluations | best | last "
             "| critic loss per tenth of the episodes |", "|---" * 11 + "|"]
    for r in runs:
        lines.append(f"| {r['algo']} | {r['setting'] or 'quick'} | {r['seed']} | {r['updates_per_episode']} | "
                     f"{r['episodes']} | "
                     f"{', '.join(f'{s:.0f}' for s in r['train_cpu_s'])} | "
                     f"{', '.join(f'{x:.0f}' for x in r['return'])} | "
                     f"{', '.join(f'{x:.1f}' for x in r['success'])} | {max(r['return']):.0f} | "
                     f"{r['return'][-1]:.0f} | "
                     f"{', '.join(f'{x:.2g}' for x in r['critic_loss'])} |")
    text = "\n".join(lines) + "\n"
    print(text)
    out = ROOT / "studies" / "results" / f"study_budget_{args.env}{args.name}"
    out.with_suffix(".md").write_text(text)
    out.with_suffix(".json").write_text(json.dumps({"references": refs, "runs": runs}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
