"""The whole ensemble update under torch.compile, against the eager update (not run in CI).

    python benchmarks/compile_update.py [--agents sunrise,hypember] [--rounds 3]

`runtime.compile` compiles each network on its own (bench_agents.py's "compiled" column). Here,
instead, each of the update's two steps is one graph: the Bellman targets, the N x N target
evaluation and the critic loss; the actor and entropy losses. AOTAutograd compiles their
backward too, so inductor can fuse elementwise work across networks, targets and losses. The
noise is drawn outside the graphs (the same draws, in the same order, as SunriseAgent.update),
the fused Adam steps and the soft update stay as they are. This mirrors SunriseAgent.update step
for step (a measurement, not a second implementation): it checks that one update moves the
critic's weights as the eager one does (to rounding) before it times both in interleaved rounds,
quick sizes, one thread, batch 256, CPU time.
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

from hypember import agents, cube  # noqa: E402
from hypember import config as hc  # noqa: E402
from hypember.agents import select  # noqa: E402
from hypember.agents.common import set_requires_grad, soft_update  # noqa: E402
from hypember.agents.sunrise import squashed_gaussian  # noqa: E402


def compiled_update(ag):
    """SunriseAgent.update with its two loss computations compiled as whole graphs."""
    hp, bounds = ag.hparams, ag.hparams["log_std_bounds"]

    def critic_step(obs, act, rew, nobs, term, noise, log_alpha):
        alpha = log_alpha.detach().exp()
        with torch.no_grad():
            na, nlogp, _ = squashed_gaussian(ag.actor(nobs), bounds, noise)
            tq_all = ag.critic_target(nobs, na[None])
            w = select.bellman_weight(select.ensemble_std(tq_all, 0), hp["bellman_temperature"])
            tq = torch.diagonal(tq_all, dim1=0, dim2=1).T
            y = rew + hp["gamma"] * (1.0 - term) * (tq - alpha[:, None] * nlogp)
        q = ag.critic(obs, act[None, None])[:, 0]
        return ag.critic_loss(q, y, w)

    def actor_step(obs, noise, log_alpha):
        alpha = log_alpha.detach().exp()
        pa, logp, _ = squashed_gaussian(ag.actor(obs), bounds, noise)
        aloss = (alpha[:, None] * logp - ag.critic(obs, pa[:, None])[:, 0]).mean(-1).sum()
        alpha_loss = -(log_alpha[:, None] * (logp.detach() + ag.target_entropy)).mean(-1).sum()
        return aloss + alpha_loss  # disjoint parameters: one backward gives both gradients

    critic_step, actor_step = torch.compile(critic_step), torch.compile(actor_step)

    def update(batch):
        obs, act, rew, nobs, term = ag._batch(batch)
        closs = critic_step(obs, act, rew, nobs, term, ag.randn(ag.n, obs.shape[0], ag.act_dim),
                            ag.log_alpha)
        ag.critic_opt.zero_grad(set_to_none=True)
        closs.backward()
        ag.critic_opt.step()
        ag.updates += 1
        if ag.updates % hp["policy_delay"] == 0:
            set_requires_grad(ag.critic, False)
            loss = actor_step(obs, ag.randn(ag.n, obs.shape[0], ag.act_dim), ag.log_alpha)
            ag.actor_opt.zero_grad(set_to_none=True)
            ag.alpha_opt.zero_grad(set_to_none=True)
            loss.backward()
            ag.actor_opt.step()
            ag.alpha_opt.step()
            set_requires_grad(ag.critic, True)
        if ag.updates % hp["target_delay"] == 0:
            soft_update(ag.critic_target, ag.critic, hp["tau"])

    return update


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
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    config = hc.load(ROOT / "config.yaml", scale="quick")
    spaces = (gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32),
              gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32))
    batch = make_batch(256)
    print(f"CPU {cube.cpu_model()}, torch {torch.__version__}, capability "
          f"{torch.backends.cpu.get_cpu_capability()}; quick sizes, one thread, batch 256, CPU time")
    for name in args.agents.split(","):
        hp = {**hc.agent_hparams(config, name, seed=0, env="ks"), "device": "cpu", "threads": 1}
        eager, whole = agents.make(name, *spaces, **hp), agents.make(name, *spaces, **hp)
        update = compiled_update(whole)
        t = time.perf_counter()
        eager.update(batch)
        update(batch)  # compiles the critic step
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
