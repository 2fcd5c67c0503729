"""Every agent learns a small parametrised control task within seconds.

Task: x' = x + dt (mu x + u) (dt 0.2, x clipped to [-5, 5]), observation [x, mu], reward
-x^2 - 0.1 u^2, 50-step episodes (time limit = truncated), x0 ~ U(-1, 1) and mu ~ U(-1, 1) drawn
per episode, u in the Box [-2, 2] (exercises the rescaling from the tanh range). Over the same 10
evaluation episodes a uniform random policy earns about -309, zero action about -300; the agents
reach -1 to -6 (seeds 0, 1, 2 measured), a margin of 50x.
The loop (collect with act("explore"), ReplayBuffer, update) is written here; it does not use
hypember.train.

Robust to float rounding (other CPUs, thread counts, bf16): the asserted return, a twentieth of
random's, lies far beyond what one seed reaches (margins 5x to 15x), except for PolyL0-TD3
(about 2.5x), which is scored by the median over three seeds. The environment variables
HYPEMBER_TEST_THREADS (torch threads, default 1) and HYPEMBER_TEST_PRECISION (fp32 | bf16,
default fp32) rerun every test under other rounding.
"""
from __future__ import annotations

import os
import statistics
import time

import gymnasium as gym
import numpy as np
import pytest

from hypember import agents
from hypember.replay import ReplayBuffer


class ParamLinearEnv(gym.Env):
    """x' = x + dt (mu x + u); obs [x, mu]; reward -x^2 - 0.1 u^2; 50 steps then truncated."""

    def __init__(self, dt: float = 0.2, steps: int = 50):
        self.dt, self.steps = dt, steps
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (2,), np.float32)
        self.action_space = gym.spaces.Box(-2.0, 2.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = self.np_random.uniform(-1, 1)
        self.mu = self.np_random.uniform(-1, 1)
        self.t = 0
        return self._obs(), {}

    def _obs(self):
        return np.array([self.x, self.mu], np.float32)

    def step(self, action):
        u = float(np.clip(action[0], -2, 2))
        reward = -(self.x ** 2) - 0.1 * u ** 2
        self.x = float(np.clip(self.x + self.dt * (self.mu * self.x + u), -5, 5))
        self.t += 1
        return self._obs(), reward, False, self.t >= self.steps, {}


SMALL = {
    "td3": {"actor": {"type": "mlp", "hidden": [64, 64]},
            "critic": {"type": "mlp", "hidden": [64, 64]}},
    "hyperl": {"actor": {"type": "hyper", "trunk": [64], "blocks": 0, "generated": [32]},
               "critic": {"type": "hyper", "trunk": [64], "blocks": 0, "generated": [32]},
               "actor_lr": 1e-3, "critic_lr": 1e-3},
    "polyl0_td3": {"critic": {"type": "mlp", "hidden": [64, 64]}},
    "sunrise": {"ensemble_size": 3, "actor": {"type": "mlp", "hidden": [64, 64]},
                "critic": {"type": "mlp", "hidden": [64, 64]}, "actor_lr": 1e-3,
                "critic_lr": 1e-3, "alpha_lr": 1e-3},
    "hypember": {"ensemble_size": 3,
                 "actor": {"type": "hyper", "trunk": [64], "blocks": 0, "generated": [32]},
                 "critic": {"type": "hyper", "trunk": [64], "blocks": 0, "generated": [32]},
                 "actor_lr": 1e-3, "critic_lr": 1e-3, "alpha_lr": 1e-3},
}
BASE = {
    "td3": {"family": "td3", "critic_loss": "mse", "actor_lr": 1e-3, "critic_lr": 1e-3,
            "explore_noise": 0.1, "target_noise": 0.0, "noise_clip": 0.0},
    # actor every 2nd update (as the quick scale: compute), targets every 2nd (the paper)
    "sunrise": {"family": "sunrise", "target_delay": 2, "critic_loss": "huber", "actor_lr": 1e-3,
                "critic_lr": 1e-3,
                "alpha_lr": 1e-3, "init_alpha": 0.1, "log_std_bounds": [-10.0, 2.0],
                "ucb_eta": 5.0, "bellman_temperature": 20.0},
}
POLY = {"type": "poly", "degree": 2, "drop_rate": 0.2, "temperature": 2 / 3,
        "stretch": [-0.1, 1.1], "l0_weight_decay": 1e-5, "l0_penalty": 1e-3,
        "adamw_weight_decay": 0.01}
THREADS = int(os.environ.get("HYPEMBER_TEST_THREADS", "1"))
PRECISION = os.environ.get("HYPEMBER_TEST_PRECISION", "fp32")
SEEDS = {"polyl0_td3": (0, 1, 2)}  # the narrowest margin: median over seeds; others seed 0


def hparams(name: str, **extra) -> dict:
    family = agents.AGENTS[name].family
    hp = {"gamma": 0.95, "tau": 0.01, "policy_delay": 2, "obs_squash": None, **BASE[family]}
    if name == "polyl0_td3":
        hp["actor"] = dict(POLY)
    hp.update(SMALL[name])
    hp.update(seed=0, threads=THREADS, device="cpu", precision=PRECISION)
    hp.update(extra)
    return hp


def evaluate(env, policy, episodes: int = 10, seed: int = 1000) -> float:
    total = 0.0
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        done = False
        while not done:
            obs, r, term, trunc, _ = env.step(policy(obs))
            total += r
            done = term or trunc
    return total / episodes


def train(agent, env, episodes: int, warmup: int, updates_per_step: int = 1, batch: int = 128,
          seed: int = 0) -> None:
    buf = ReplayBuffer(20_000, env.observation_space.shape[0], env.action_space.shape[0], seed)
    rng = np.random.default_rng(seed)
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed * 10_000 + ep)
        done = False
        while not done:
            if ep < warmup:
                a = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
            else:
                a = agent.act(obs, mode="explore")
            nobs, r, term, trunc, _ = env.step(a)
            buf.add(obs, a, r, nobs, term, trunc)
            obs, done = nobs, term or trunc
            if ep >= warmup:
                for _ in range(updates_per_step):
                    agent.update(buf.sample(batch))


EPISODES, WARMUP = 40, 8


def random_return(env) -> float:
    rng = np.random.default_rng(0)
    return evaluate(env, lambda o: rng.uniform(-2, 2, 1).astype(np.float32))


def learned_returns(name: str, **extra) -> list[float]:
    """The trained deterministic policy's return, one per seed of SEEDS (default: seed 0)."""
    env, out = ParamLinearEnv(), []
    for seed in SEEDS.get(name, (0,)):
        agent = agents.make(name, env.observation_space, env.action_space,
                            **hparams(name, seed=seed, **extra))
        train(agent, env, EPISODES, WARMUP, seed=seed)
        out.append(evaluate(env, lambda o, agent=agent: agent.act(o, mode="mean")))
    return out


@pytest.mark.parametrize("name", agents.NAMES)
def test_agent_beats_random(name):
    env = ParamLinearEnv()
    start = time.perf_counter()
    learned = learned_returns(name)
    rand = random_return(env)
    zero = evaluate(env, lambda o: np.zeros(1, np.float32))
    elapsed = time.perf_counter() - start
    print(f"{name} ({THREADS} threads, {PRECISION}): learned {[round(x, 2) for x in learned]} "
          f"random {rand:.2f} zero {zero:.2f} ({elapsed:.1f} s)")
    # random about -309, zero action about -300, the trained agents -1 to -6
    mid = statistics.median(learned)
    # no time bound: speed is benchmarks/bench_agents.py's, and on a CPU that emulates bf16 this
    # test takes several times as long (docs/performance.md)
    assert mid > 0.05 * rand and mid > 0.05 * zero, (name, learned, rand, zero)


@pytest.mark.slow  # minutes where the CPU emulates bf16
@pytest.mark.parametrize("name", ["td3", "hypember"])
def test_agent_learns_in_bf16(name):
    """precision: bf16 (autocast of the networks) keeps the learning quality on this task."""
    learned = learned_returns(name, precision="bf16")
    print(f"{name} bf16: learned {[round(x, 2) for x in learned]}")
    assert statistics.median(learned) > 0.05 * random_return(ParamLinearEnv()), (name, learned)


if __name__ == "__main__":  # tuning aid: python tests/test_learning.py [names...] [--bf16]
    import sys

    names = [a for a in sys.argv[1:] if not a.startswith("--")] or list(agents.NAMES)
    extra = {"precision": "bf16"} if "--bf16" in sys.argv else {}
    env = ParamLinearEnv()
    print("random", random_return(env), "zero", evaluate(env, lambda o: np.zeros(1, np.float32)))
    for name in names:
        t = time.perf_counter()
        agent = agents.make(name, env.observation_space, env.action_space, **hparams(name, **extra))
        train(agent, env, EPISODES, WARMUP)
        res = {m: evaluate(env, lambda o, m=m, agent=agent: agent.act(o, mode=m, lam=0.25 if m == "ua" else None))
               for m in (["mean", "ua"] if agent.ensemble else ["mean"])}
        print(name, res, f"{time.perf_counter() - t:.1f} s", flush=True)
