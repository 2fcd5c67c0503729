"""What the paper's residual blocks cost at the width step's sizes (docs/studies.md#the-width-step-on-ks).

    python studies/width_blocks.py > studies/results/width_blocks.md

One update of each agent at long's networks and at wide's (config.yaml's scales), the hypernetworks
of wide also with the paper's 2 residual blocks in the trunk; KS dimensions (obs 9, act 8), batch
256, one thread, process CPU time, every variant timed in interleaved rounds (the best counts).
"""
from __future__ import annotations

import copy
import math
import time

import gymnasium as gym
import numpy as np
import torch

from hypember import agents, runtime
from hypember import config as hc

ROUNDS, SECONDS = 3, 2.0


def batch(size: int = 256) -> dict:
    g = torch.Generator().manual_seed(0)
    return {"obs": torch.randn(size, 9, generator=g), "action": torch.rand(size, 8, generator=g) * 2 - 1,
            "reward": torch.randn(size, generator=g), "next_obs": torch.randn(size, 9, generator=g),
            "terminated": torch.zeros(size)}


def main() -> None:
    torch.set_num_threads(1)
    obs = gym.spaces.Box(-np.inf, np.inf, (9,), np.float32)
    act = gym.spaces.Box(-1.0, 1.0, (8,), np.float32)
    variants = {}
    for scale in ("long", "wide"):
        cfg = hc.load(scale=scale)
        for algo in ("hyperl", "hypember", "sunrise"):
            hp = {**hc.agent_hparams(cfg, algo, seed=0, env="ks"), "device": "cpu", "threads": 1}
            variants[f"{algo} {scale}"] = (algo, hp)
            if scale == "wide" and hp["actor"]["type"] == "hyper":
                blocks = copy.deepcopy(hp)
                for net in ("actor", "critic"):
                    blocks[net]["blocks"] = 2
                variants[f"{algo} wide + 2 blocks"] = (algo, blocks)
    built = {k: agents.make(algo, obs, act, **hp) for k, (algo, hp) in variants.items()}
    data = batch()
    for agent in built.values():
        for _ in range(3):
            agent.update(data)
    best = dict.fromkeys(built, math.inf)
    for _ in range(ROUNDS):
        for name, agent in built.items():
            n, start = 0, time.process_time()
            while time.process_time() - start < SECONDS:
                agent.update(data)
                n += 1
            best[name] = min(best[name], (time.process_time() - start) / n)
    print(f"`python studies/width_blocks.py`; CPU: {runtime.cpu_model()}, torch "
          f"{torch.__version__}, 1 thread, batch 256, best of {ROUNDS} interleaved rounds\n")
    print("| agent, networks | ms per update | x long's |\n|---|---|---|")
    for name in built:
        base = best[f"{name.split()[0]} long"]
        print(f"| {name} | {1e3 * best[name]:.1f} | {best[name] / base:.2f} |")


if __name__ == "__main__":
    main()
