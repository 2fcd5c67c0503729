"""Seconds per training episode (collection + updates) of every agent at a scale, on one thread.

    python benchmarks/bench_training.py [--scale quick] [--episodes 3]

Used to size the `quick` scale (README: "Scales") and to estimate the `paper` scale's CPU time:
prints per agent and environment the seconds of one episode after warm-up, and the projected
CPU hours of the scale's whole training stage (episodes x seeds).
"""
import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402

from hypember import agents, config as hc, train  # noqa: E402
from hypember.envs import vec_class  # noqa: E402


def seconds_per_episode(config, env_name, algo, episodes):
    job = hc.train_job(config, env_name, algo, seed=0)
    env = gym.make(vec_class(env_name).gym_id, **job["env_kwargs"])
    agent = agents.make(algo, env.observation_space, env.action_space, **job["agent"])
    run = dict(updates_per_episode=job["updates_per_episode"], batch_size=job["batch_size"],
               replay_size=job["replay_size"], seed=0, log_every=10**9)
    train.run(env, agent, episodes=1, warmup_episodes=1, **run)  # fill the buffer a little
    started = time.process_time()
    train.run(env, agent, episodes=episodes, warmup_episodes=0, **run)
    return (time.process_time() - started) / episodes


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="quick")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--algos", nargs="*")
    args = parser.parse_args()
    config = hc.load(scale=args.scale)
    seeds = len(config["training"]["seeds"])
    total = 0.0
    print(f"scale {args.scale}: CPU seconds per training episode (one thread)")
    for env_name in config["envs"]:
        n_episodes = config["training"]["episodes"][env_name]
        for algo in args.algos or config["algorithms"]:
            s = seconds_per_episode(config, env_name, algo, args.episodes)
            total += s * n_episodes * seeds
            print(f"  {env_name:5s} {algo:11s} {s:8.2f} s/episode -> {s * n_episodes * seeds / 3600:7.2f} "
                  f"CPU h for {seeds} seeds x {n_episodes} episodes", flush=True)
    print(f"training stage: {total / 3600:.2f} CPU h ({total / 3600 / 2:.2f} h on 2 cores)")


if __name__ == "__main__":
    main()
