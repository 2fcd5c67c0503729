"""Seconds per training episode (collection + updates) of every agent at a scale, on one thread.

    python benchmarks/bench_training.py [--scale quick] [--episodes 3]

Used to size the `quick` scale (README: "Scales") and to estimate the `paper` scale's CPU time:
prints per agent and environment the seconds of one episode after the job's warm-up (wall
time of the run's own per-episode log: run it on an otherwise idle machine), and the projected
CPU hours of the scale's whole training stage (episodes x seeds). Beside them the updates' share
of an episode.
"""
import argparse
import contextlib
import io
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
from common import command, machine  # noqa: E402

from hypember import agents, runtime, train  # noqa: E402
from hypember import config as hc
from hypember.envs import vec_class  # noqa: E402


def seconds_per_episode(config, env_name, algo, episodes):
    """(seconds per episode, of them in agent.update): the last `episodes` episodes of one run
    that begins with the job's warm-up, so that each timed episode updates as in the job."""
    job = hc.train_job(config, env_name, algo, seed=0)
    env = gym.make(vec_class(env_name).gym_id, **job["env_kwargs"])
    agent = agents.make(algo, env.observation_space, env.action_space, **job["agent"])
    update, spent = agent.update, []

    def timed_update(batch):
        t0 = time.perf_counter()
        out = update(batch)
        spent.append(time.perf_counter() - t0)
        return out

    agent.update = timed_update
    warm = job["warmup_episodes"]
    with contextlib.redirect_stdout(io.StringIO()):  # the run's closing log line
        log = train.run(env, agent, episodes=warm + episodes, warmup_episodes=warm, seed=0,
                        updates_per_episode=job["updates_per_episode"], batch_size=job["batch_size"],
                        replay_size=job["replay_size"], progress=False)
    agent.update = update
    total = float(log["wall_time"][-episodes:].sum()) / episodes
    updates = sum(spent[-episodes * job["updates_per_episode"]:]) / episodes
    return total, updates


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="quick")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--algos", nargs="*")
    args = parser.parse_args()
    runtime.tune_allocator()  # as the pipeline's jobs do
    config = hc.load(scale=args.scale)
    seeds = len(config["training"]["seeds"])
    total = 0.0
    print(f"`{command('bench_training.py')}`; {machine()}")
    print(f"scale {args.scale}: seconds per training episode (one thread)")
    for env_name in config["envs"]:
        n_episodes = config["training"]["episodes"][env_name]
        for algo in args.algos or config["algorithms"]:
            s, upd = seconds_per_episode(config, env_name, algo, args.episodes)
            total += s * n_episodes * seeds
            print(f"  {env_name:5s} {algo:11s} {s:8.2f} s/episode ({upd / s:4.0%} updates) -> "
                  f"{s * n_episodes * seeds / 3600:7.2f} CPU h for {seeds} seeds x {n_episodes} episodes",
                  flush=True)
    print(f"training stage: {total / 3600:.2f} CPU h ({total / 3600 / 2:.2f} h on 2 cores)")


if __name__ == "__main__":
    main()
