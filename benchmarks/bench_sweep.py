"""One robustness sweep job, batched, against episode-by-episode evaluation (not run in CI).

    python benchmarks/bench_sweep.py [--scale quick] [--agents td3,hypember] [--sample 6]

For each environment and agent (untrained networks of the scale's sizes: the cost of a policy
does not depend on its weights, and the episodes run to their time limit either way), the sweep
job of the `measurement` scenario as the pipeline runs it (`hypember.evaluate.sweep`: every level
x selection x episode one batched vector env per level) against the same episodes run one at a
time (`hypember.evaluate.rollout`, one env, one observation per act). The one-at-a-time cost is
timed on `--sample` episodes spread over the levels and selections and scaled to the job's
levels x selections x episodes. At level 0 both runs have no noise and the same pinned episodes,
so their returns are compared too (equal up to the float rounding of batched matrix products,
which chaotic KS amplifies). The bound: the same batched sweep run by the `zero` reference
controller (the environments alone, the same episodes, levels and batch), against which no
faster policy can make the batched job cheaper; one at a time over it is the most batching can
gain. Writes benchmarks/results/bench_sweep.md.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from common import Table, command, machine

from hypember import agents, controllers, evaluate, runtime
from hypember import config as hc
from hypember.envs import vec_class
from hypember.envs.perturb import scenario_levels

ROOT = Path(__file__).resolve().parents[1]

SCENARIO = "measurement"


def one_at_a_time(agent, job, pinned, cells):
    """Seconds per episode and the returns of `cells` [(level index, selection, episode)]."""
    options, kwargs = pinned
    returns, started = [], time.process_time()
    for li, selection, e in cells:
        measurement, misspecification = scenario_levels(SCENARIO, job["levels"][li])
        ds = evaluate.rollout(agent, job["env"], kwargs, reset_seed=job["eval_seed"],
                              options={k: v[e:e + 1] for k, v in options.items()},
                              measurement=measurement, misspecification=misspecification,
                              selection=selection, noise_seed=job["eval_seed"], record=("reward",))
        returns.append(float(ds["return"]))
    return (time.process_time() - started) / len(cells), returns


def measure(config, env_name, algo, sample):
    job = hc.sweep_job(config, env_name, algo, 0, SCENARIO)
    env = gym.make(vec_class(env_name).gym_id, **job["env_kwargs"])
    agent = agents.make(algo, env.observation_space, env.action_space,
                        **hc.agent_hparams(config, algo, seed=0, env=env_name))
    levels, selections, episodes = job["levels"], job["selections"], job["episodes"]
    pinned = evaluate.episode_options(env_name, job["env_kwargs"], episodes=episodes,
                                      seed=job["eval_seed"])
    started = time.process_time()
    ds = evaluate.sweep(agent, env_name, job["env_kwargs"], scenario=SCENARIO, levels=levels,
                        selections=selections, episodes=episodes, seed=job["eval_seed"],
                        pinned=pinned)
    batched = time.process_time() - started
    zero = controllers.make("zero", env_name, env.action_space)
    started = time.process_time()
    evaluate.sweep(zero, env_name, job["env_kwargs"], scenario=SCENARIO, levels=levels,
                   selections=["mean"] * len(selections), episodes=episodes, seed=job["eval_seed"],
                   pinned=pinned)
    env_only = time.process_time() - started
    rng = np.random.default_rng(0)
    cells = [(i % len(levels), selections[rng.integers(len(selections))], int(rng.integers(episodes)))
             for i in range(sample)]
    cells[0] = (0, selections[0], 0)  # level 0: comparable with the batched return
    per_episode, returns = one_at_a_time(agent, job, pinned, cells)
    total = len(levels) * len(selections) * episodes
    batched_return = float(ds["return"].isel(level=0, episode=0).sel(selection=selections[0]))
    return {"env": env_name, "algo": algo, "episodes": total, "batched_s": batched,
            "one_at_a_time_s": per_episode * total, "speedup": per_episode * total / batched,
            "env_only_s": env_only, "bound": per_episode * total / env_only,
            "level0_return": (batched_return, returns[0])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale", default="quick")
    ap.add_argument("--agents", default="td3,hypember")
    ap.add_argument("--sample", type=int, default=6, help="episodes timed one at a time")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/bench_sweep.md")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    runtime.tune_allocator()  # as the pipeline's jobs do
    config = hc.load(ROOT / "config.yaml", scale=args.scale)
    table = Table(["env", "agent", "episodes (levels x selections x episodes)", "batched s",
                   "one at a time s", "speed-up", "batched, zero action s", "bound",
                   "level-0 return, batched / one at a time"],
                  preamble=[f"One `{SCENARIO}` sweep job of the {args.scale} scale, batched against "
                            f"episode by episode (`{command('bench_sweep.py', argv)}`; CPU seconds, one "
                            f"thread; {machine()}; one at a time: {args.sample} episodes timed, scaled to "
                            "the job).", ""])
    for env_name in config["envs"]:
        for algo in args.agents.split(","):
            r = measure(config, env_name, algo, args.sample)
            table.add(env_name, algo, r["episodes"], f"{r['batched_s']:.1f}", f"{r['one_at_a_time_s']:.0f}",
                      f"{r['speedup']:.0f}x", f"{r['env_only_s']:.1f}", f"{r['bound']:.0f}x",
                      f"{r['level0_return'][0]:.2f} / {r['level0_return'][1]:.2f}")
    table.write(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
