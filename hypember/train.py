"""Training loop (PROTOCOL section 3) with resumable, atomic checkpoints.

One `seed` drives the warm-up actions, the replay sampling, torch and the environment, so the same
seed gives the same curve. Checkpoints are taken at episode boundaries only: the next `reset`
redraws the whole physical state, so the environment needs nothing but its RNG state to continue,
and a run killed at any moment and restarted ends bit-identical to an uninterrupted one (on the
CPU, with the same thread count).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import torch
import xarray as xr
from tqdm import tqdm  # a text bar on a terminal; notebooks get log lines instead

from hypember import agents
from hypember import config as config_lib
from hypember.envs import make_vec
from hypember.replay import ReplayBuffer

EPISODE_KEYS = ("return", "length", "terminated", "wall_time")
LOSSES = ("critic_loss", "actor_loss")  # always logged (NaN in warm-up), whatever else update returns
CHECKPOINT_FORMAT = 1


RESTART = "delete it to start the run over (in the pipeline: rerun rule train for this run)"


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used for this run; the message names the file."""


def make_agent(name, config, env, *, seed):
    """Agent `name` for `env`, hparams = agent_defaults | algorithms[name] | runtime | seed."""
    return agents.make(name, env.observation_space, env.action_space,
                       **config_lib.agent_hparams(config, name, seed))


def save_agent(agent, path):
    """Write the trained agent's state_dict (its header names the agent and its hparams), atomically."""
    return _save(path, agent.state_dict())


def load_agent(path, env_name, env_kwargs, runtime):
    """Rebuild a saved agent for env `env_name` on this machine's `runtime` (device, precision,
    threads): the agent's name and hyperparameters come from the file itself."""
    if not Path(path).exists():
        raise FileNotFoundError(f"{path}: trained agent missing; run the train job that writes it")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
        head = state["header"]
    except Exception as err:
        raise OSError(f"{path}: unreadable agent file ({err}); delete it and rerun its train job") from err
    venv = make_vec(env_name, 1, **env_kwargs)
    agent = agents.make(head["name"], venv.single_observation_space, venv.single_action_space,
                        **{**head["hparams"], **runtime})
    agent.load_state_dict(state)
    return agent


def _header(env, agent, **run_hparams):
    """What a checkpoint must match to be resumed by this run (the episode budget may grow; the
    agent's own load_state_dict checks its hyperparameters)."""
    spec = getattr(env, "spec", None)
    return {"format": CHECKPOINT_FORMAT, "agent": agent.name,
            "env": getattr(spec, "id", None), "env_kwargs": dict(getattr(spec, "kwargs", None) or {}),
            "obs_dim": int(env.observation_space.shape[0]), "act_dim": int(env.action_space.shape[0]),
            **run_hparams}


def _save(path, state):
    """torch.save to a temporary file beside `path`, then rename: a kill never leaves half a file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        torch.save(state, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _load(path, header):
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:
        raise CheckpointError(f"{path}: unreadable checkpoint ({err}); {RESTART}") from err
    if not isinstance(state, dict) or state.get("header") != header:
        theirs = state.get("header", {}) if isinstance(state, dict) else {}
        diff = sorted(k for k in header if theirs.get(k) != header[k])
        raise CheckpointError(f"{path}: checkpoint belongs to another run (differs in {diff}); "
                              f"{RESTART}")
    return state


def _log_line(row, rows, episodes, elapsed):
    mean10 = np.mean([r["return"] for r in rows[-10:]])
    return (f"episode {row['episode'] + 1}/{episodes}  return {row['return']:.2f}  mean10 {mean10:.2f}  "
            f"critic {row['critic_loss']:.4g}  actor {row['actor_loss']:.4g}  elapsed {elapsed:.0f}s")


def _to_dataset(rows):
    keys = list(dict.fromkeys(k for r in rows for k in r if k != "episode"))
    data = {k: ("episode", np.array([r.get(k, np.nan) for r in rows]),
                {"long_name": f"{k.replace('_', ' ')}, mean over the episode's updates"} if k not in EPISODE_KEYS else {})
            for k in keys}
    return xr.Dataset(data, coords={"episode": np.array([r["episode"] for r in rows], dtype=np.int64)})


def run(env, agent, *, episodes, warmup_episodes, updates_per_episode, batch_size, seed, replay_size,
        checkpoint=None, checkpoint_every=10, log_every=10, progress=None) -> xr.Dataset:
    """Train `agent` on `env` and return the per-episode log as a Dataset over `episode`.

    Variables: return, length, terminated (1 when the episode ended by termination, e.g. the
    gyre's target reached), wall_time, and the mean over the episode's updates of every loss that
    `agent.update` reports (critic_loss and actor_loss always; NaN in warm-up). With `checkpoint`
    a path, the run resumes from it when it exists and rewrites it every `checkpoint_every`
    episodes and at the end.
    """
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    low, high = env.action_space.low, env.action_space.high
    header = _header(env, agent, warmup_episodes=warmup_episodes, updates_per_episode=updates_per_episode,
                     batch_size=batch_size, seed=seed, replay_size=replay_size)
    action_seed, replay_seed = np.random.SeedSequence(seed).spawn(2)  # independent streams
    rng = np.random.default_rng(action_seed)
    torch.manual_seed(seed)
    replay = ReplayBuffer(replay_size, obs_dim, act_dim, seed=int(replay_seed.generate_state(1)[0]))
    rows, start = [], 0
    if checkpoint is not None and Path(checkpoint).exists():
        state = _load(checkpoint, header)
        if state["episode"] > episodes:
            raise CheckpointError(f"{checkpoint}: holds {state['episode']} episodes, more than the "
                                  f"{episodes} asked for; {RESTART}")
        try:
            agent.load_state_dict(state["agent"])
            replay.load_state_dict(state["replay"])
        except (ValueError, KeyError, RuntimeError) as err:
            raise CheckpointError(f"{checkpoint}: does not fit this agent ({err}); {RESTART}") from err
        rng.bit_generator.state = state["rng"]
        torch.set_rng_state(state["torch_rng"])
        env_rng = np.random.default_rng()
        env_rng.bit_generator.state = state["env_rng"]
        env.unwrapped.np_random = env_rng
        rows, start = state["rows"], state["episode"]

    bar = progress if progress is not None else sys.stderr.isatty()
    began = time.perf_counter()
    for episode in tqdm(range(start, episodes), initial=start, total=episodes, disable=not bar, desc="train"):
        t0 = time.perf_counter()
        obs, _ = env.reset(seed=seed) if episode == 0 else env.reset()
        ret, length, done = 0.0, 0, False
        while not done:
            if episode < warmup_episodes:
                action = rng.uniform(low, high).astype(np.float32)
            else:
                action = agent.act(obs[None], mode="explore")[0]
            next_obs, reward, terminated, truncated, _ = env.step(action)
            replay.add(obs, action, reward, next_obs, terminated, truncated)
            obs, ret, length, done = next_obs, ret + float(reward), length + 1, terminated or truncated

        losses = {k: [] for k in LOSSES}
        if episode >= warmup_episodes:
            for _ in range(updates_per_episode):
                for k, v in agent.update(replay.sample(batch_size)).items():
                    losses.setdefault(k, []).append(float(v))
        row = {"episode": episode, "return": ret, "length": length, "terminated": float(terminated),
               "wall_time": time.perf_counter() - t0,
               **{k: float(np.nanmean(v)) if np.isfinite(v).any() else np.nan for k, v in losses.items()}}
        rows.append(row)

        last = episode + 1 == episodes
        if checkpoint is not None and ((episode + 1) % checkpoint_every == 0 or last):
            _save(checkpoint, {"header": header, "episode": episode + 1, "rows": rows,
                               "agent": agent.state_dict(), "replay": replay.state_dict(),
                               "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
                               "env_rng": env.unwrapped.np_random.bit_generator.state})
        if not bar and ((episode + 1) % log_every == 0 or last):
            print(_log_line(row, rows, episodes, time.perf_counter() - began), flush=True)
    return _to_dataset(rows)
