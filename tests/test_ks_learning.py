"""TD3 and HypEMBER improve on the KS environment itself in a short run (100-step episodes).

The score is the deterministic policy's mean return over 8 fixed evaluation episodes (the
sweep's common random numbers), before and after training, against zero action on the same
episodes (about -170 over 100 steps).
"""
import gymnasium as gym
import numpy as np
import pytest

from hypember import agents, config as hc, evaluate, train
from hypember.envs import make_vec

EVAL_SEED, EVAL_EPISODES = 99, 8
SMALL = {
    "td3": {"actor": {"type": "mlp", "hidden": [64, 64]}, "critic": {"type": "mlp", "hidden": [64, 64]}},
    "hypember": {"actor": {"type": "hyper", "trunk": [64], "blocks": 0, "generated": [32]},
                 "critic": {"type": "hyper", "trunk": [64], "blocks": 0, "generated": [32]},
                 "actor_lr": 3e-4, "critic_lr": 1e-3},
}


@pytest.fixture(scope="module")
def ks_kwargs():
    config = hc.load(scale="smoke")
    return {**hc.eval_env_kwargs(config, "ks"), "max_steps": 100, "burn_in": 20.0}


def score(agent, kwargs):
    ds = evaluate.sweep(agent, "ks", kwargs, scenario="measurement", levels=[0.0], selections=["mean"],
                        episodes=EVAL_EPISODES, seed=EVAL_SEED)
    return float(ds["return"].mean())


def zero_action_score(kwargs):
    venv = make_vec("ks", EVAL_EPISODES, **kwargs)
    venv.reset(seed=EVAL_SEED)
    total = np.zeros(EVAL_EPISODES)
    for _ in range(kwargs["max_steps"]):
        total += venv.step(np.zeros((EVAL_EPISODES, 8)))[1]
    return total.mean()


@pytest.mark.slow
@pytest.mark.parametrize("algo, episodes", [("td3", 40), ("hypember", 30)])
def test_agent_improves_on_ks(algo, episodes, ks_kwargs):
    config = hc.load(scale="smoke")
    config["algorithms"][algo].update(SMALL[algo])
    env = gym.make("hypember/KS-v0", **ks_kwargs)
    agent = agents.make(algo, env.observation_space, env.action_space, **hc.agent_hparams(config, algo, 0))
    before = score(agent, ks_kwargs)
    train.run(env, agent, episodes=episodes, warmup_episodes=2, updates_per_episode=100, batch_size=128,
              seed=0, replay_size=100_000, log_every=10**6)
    after, zero = score(agent, ks_kwargs), zero_action_score(ks_kwargs)
    print(f"{algo}: untrained {before:.1f}, trained {after:.1f}, zero action {zero:.1f}")
    assert after > before + 0.2 * abs(before), (before, after)
    assert after > zero, (after, zero)
