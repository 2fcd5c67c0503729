"""The whole ensemble update under torch.compile, against the eager update (not run in CI).

    python benchmarks/compile_update.py [--agents sunrise,hypember] [--rounds 3] [--scale quick]

`runtime.compile` compiles each network on its own (bench_agents.py's "compiled" column). Here,
instead, the agent's own update runs with its two objectives compiled as whole graphs:
`critic_objective` (the Bellman targets, the N x N target evaluation and the weighted critic loss)
and `actor_objective` (the actors' loss). AOTAutograd compiles their backward too, so inductor
can fuse elementwise work across networks, targets and losses. SunriseAgent.update draws the
noise outside the graphs and passes it in; the optimiser steps, the entropy coefficients' loss
(N numbers) and the soft update stay eager. It checks that one update moves the critic's weights
as the eager one does (to rounding) before it times both in interleaved rounds, one thread,
batch 256, CPU time.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_agents import ACT_DIM, OBS_DIM, make_batch  # noqa: E402

from hypember import agents, runtime  # noqa: E402
from hypember import config as hc  # noqa: E402


def compile_objectives(agent):
    """`agent` (an ensemble) with its update's two objectives compiled as whole graphs, in place."""
    agent.critic_objective = torch.compile(agent.critic_objective)
    agent.actor_objective = torch.compile(agent.actor_objective)
    return agent


def seconds_per_update(update, batch, n: int) -> float:
    t = time.process_time()
    for _ in range(n):
        update(batch)
    return (time.process_time() - t) / n


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--agents", default="sunrise,hypember")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=2.0, help="per variant and round")
    ap.add_argument("--scale", default="quick", help="whose network sizes")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    config = hc.load(ROOT / "config.yaml", scale=args.scale)
    spaces = (gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32),
              gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32))
    batch = make_batch(256)
    print(f"CPU {runtime.cpu_model()}, torch {torch.__version__}, capability "
          f"{runtime.cpu_capability()}; {args.scale} sizes, one thread, batch 256, CPU time")
    for name in args.agents.split(","):
        hp = {**hc.agent_hparams(config, name, seed=0, env="ks"), "device": "cpu", "threads": 1}
        eager, whole = agents.make(name, *spaces, **hp), agents.make(name, *spaces, **hp)
        update = compile_objectives(whole).update
        t = time.perf_counter()
        eager.update(batch)
        update(batch)  # compiles the critic objective
        for a, b in zip(eager.critic.parameters(), whole.critic.parameters()):
            if not torch.allclose(a, b, rtol=1e-4, atol=1e-6):
                raise SystemExit(f"{name}: the compiled update moved the critic otherwise than eager")
        for _ in range(2 * hp["policy_delay"]):  # every branch compiled
            update(batch)
            eager.update(batch)
        first = time.perf_counter() - t
        per = seconds_per_update(eager.update, batch, 2)
        n = max(2, int(args.seconds / per))
        best = {"eager": math.inf, "whole": math.inf}
        for _ in range(args.rounds):
            best["eager"] = min(best["eager"], seconds_per_update(eager.update, batch, n))
            best["whole"] = min(best["whole"], seconds_per_update(update, batch, n))
        print(f"{name:9} eager {1 / best['eager']:6.1f} updates/s, whole update compiled "
              f"{1 / best['whole']:6.1f}: {best['eager'] / best['whole']:.2f}x "
              f"(first updates, compiling included: {first:.0f} s wall)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
