"""Seconds per training episode (collection + updates) of every agent at a scale, on one thread.

    python benchmarks/bench_training.py [--scale quick] [--episodes 3] [--bound]

Used to size the `quick` scale (README: "Scales") and to estimate the `paper` scale's CPU time:
prints per agent and environment the seconds of one episode after the job's warm-up (wall
time of the run's own per-episode log: run it on an otherwise idle machine), and the projected
CPU hours of the scale's whole training stage (episodes x seeds). Beside them the updates' share
of an episode, and with --bound the episode and the stage if every update cost only its matrix
products (benchmarks/gemm_bound.py, on a batch of the run's own replay): less time than any
faster update of the same networks and products could bring training to.
"""
import argparse
import contextlib
import io
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from hypember import agents, config as hc, train  # noqa: E402
from hypember.envs import vec_class  # noqa: E402


def seconds_per_episode(config, env_name, algo, episodes, bound=False):
    """(seconds per episode, of them in agent.update, and with `bound` the same episode with
    every update at its matrix products' time, else None): the last `episodes` episodes of one
    run that begins with the job's warm-up, so that each timed episode updates as in the job."""
    job = hc.train_job(config, env_name, algo, seed=0)
    env = gym.make(vec_class(env_name).gym_id, **job["env_kwargs"])
    agent = agents.make(algo, env.observation_space, env.action_space, **job["agent"])
    update, spent, last = agent.update, [], {}

    def timed_update(batch):
        t0 = time.perf_counter()
        out = update(batch)
        spent.append(time.perf_counter() - t0)
        last["batch"] = batch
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
    if not bound:
        return total, updates, None
    import gemm_bound

    r = gemm_bound.measure(agent, last["batch"])
    return total, updates, total - updates * (1 - 1 / r["bound"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="quick")
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--algos", nargs="*")
    parser.add_argument("--bound", action="store_true",
                        help="also the episode with every update at its matrix products' time")
    args = parser.parse_args()
    config = hc.load(scale=args.scale)
    seeds = len(config["training"]["seeds"])
    total = at_bound = 0.0
    print(f"scale {args.scale}: seconds per training episode (one thread)")
    for env_name in config["envs"]:
        n_episodes = config["training"]["episodes"][env_name]
        for algo in args.algos or config["algorithms"]:
            s, upd, best = seconds_per_episode(config, env_name, algo, args.episodes, args.bound)
            total += s * n_episodes * seeds
            line = (f"  {env_name:5s} {algo:11s} {s:8.2f} s/episode ({upd / s:4.0%} updates) -> "
                    f"{s * n_episodes * seeds / 3600:7.2f} CPU h for {seeds} seeds x {n_episodes} episodes")
            if best is not None:
                at_bound += best * n_episodes * seeds
                line += f"; updates at their products' time: {best:.2f} s/episode ({s / best:.2f}x)"
            print(line, flush=True)
    print(f"training stage: {total / 3600:.2f} CPU h ({total / 3600 / 2:.2f} h on 2 cores)")
    if args.bound:
        print(f"with every update at its matrix products' time: {at_bound / 3600:.2f} CPU h "
              f"({at_bound / 3600 / 2:.2f} h on 2 cores), {total / at_bound:.2f}x less")


if __name__ == "__main__":
    main()
