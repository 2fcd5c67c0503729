"""The KS proportional gain of the `classical` reference, chosen by a grid on training-like episodes.

    python studies/tune_classical.py [--episodes 20] [--seed 2026] > studies/results/tune_classical.md

Episodes are drawn like training episodes (mu from the training grid, the training initial
fields) but run to the evaluation length, from a seed of their own: never the sweeps' or the
training evaluation's episodes. Prints the mean return per gain; config.yaml's
references.classical.ks.gain is set to the best one.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from hypember import config as hc
from hypember import controllers
from hypember.envs import make_vec
from hypember.evaluate import episode_options

GAINS = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)


def mean_returns(gains, episodes, seed, scale="paper"):
    config = hc.load(scale=scale)
    kwargs = {**config["envs"]["ks"]["kwargs"],
              "max_steps": hc.eval_env_kwargs(config, "ks")["max_steps"]}  # training draws, full length
    # the same episodes for every gain: drawn once, pinned into each gain's block
    options, kwargs = episode_options("ks", kwargs, episodes=episodes, seed=seed)
    venv = make_vec("ks", len(gains) * episodes, **kwargs)
    obs, _ = venv.reset(seed=seed, options={k: np.tile(v, (len(gains),) + (1,) * (v.ndim - 1))
                                            for k, v in options.items()})
    policies = [controllers.make("classical", "ks", venv.single_action_space, gain=g) for g in gains]
    ret, done = np.zeros(venv.num_envs), np.zeros(venv.num_envs, dtype=bool)
    while not done.all():
        blocks = obs.reshape(len(gains), episodes, -1)
        action = np.concatenate([p.act(b) for p, b in zip(policies, blocks)])
        obs, reward, terminated, truncated, _ = venv.step(action)
        ret += np.where(done, 0.0, reward)
        done |= terminated | truncated
    return ret.reshape(len(gains), episodes).mean(1), ret.reshape(len(gains), episodes).std(1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    means, stds = mean_returns(GAINS, args.episodes, args.seed)
    command = " ".join(["python studies/tune_classical.py", *sys.argv[1:]])
    print(f"KS proportional feedback a = clip(-k * sensors, -1, 1): {args.episodes} training-like "
          f"episodes (mu on the training grid, 999 steps), seed {args.seed} (`{command}`)\n")
    print("| gain k | mean return | std over episodes |\n|---|---|---|")
    for g, m, s in zip(GAINS, means, stds):
        print(f"| {g:g} | {m:.1f} | {s:.1f} |")
    print(f"\nbest: k = {GAINS[int(np.argmax(means))]:g}")


if __name__ == "__main__":
    main()
