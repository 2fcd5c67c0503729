"""Training loop (PROTOCOL section 3) with resumable, atomic checkpoints.

One `seed` drives the warm-up actions, the replay sampling, torch and the environment, so the same
seed gives the same curve. Checkpoints are taken at episode boundaries only: the next `reset`
redraws the whole physical state, so the environment needs nothing but its RNG state to continue,
and a run killed at any moment and restarted ends bit-identical to an uninterrupted one (on the
CPU, with the same thread count).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch
import xarray as xr
from tqdm import tqdm  # a text bar on a terminal; notebooks get log lines instead

from hypember import agents
from hypember.replay import ReplayBuffer

EPISODE_KEYS = ("return", "length", "terminated", "wall_time")
LOSSES = ("critic_loss", "actor_loss")  # always logged (NaN in warm-up), whatever else update returns
CHECKPOINT_FORMAT = 2  # 2: evaluation points and update counts


RESTART = "delete it to start the run over (in the pipeline: rerun rule train for this run)"


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used for this run; the message names the file."""


def _header(env, agent, **run_hparams):
    """What a checkpoint must match to be resumed by this run (the episode budget may grow; the
    agent's own load_state_dict checks its hyperparameters)."""
    spec = getattr(env, "spec", None)
    return {"format": CHECKPOINT_FORMAT, "agent": agent.name,
            "env": getattr(spec, "id", None), "env_kwargs": dict(getattr(spec, "kwargs", None) or {}),
            "obs_dim": int(env.observation_space.shape[0]), "act_dim": int(env.action_space.shape[0]),
            **run_hparams}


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


def _log_line(row, rows, evals, episodes, elapsed):
    mean10 = np.mean([r["return"] for r in rows[-10:]])
    evaluation = f"  eval {evals[-1]['eval_return'][0]:.2f} (after {evals[-1]['episode']})" if evals else ""
    return (f"episode {row['episode'] + 1}/{episodes}  return {row['return']:.2f}  mean10 {mean10:.2f}  "
            f"critic {row['critic_loss']:.4g}  actor {row['actor_loss']:.4g}{evaluation}  "
            f"elapsed {elapsed:.0f}s")


def _to_dataset(rows):
    keys = list(dict.fromkeys(k for r in rows for k in r if k != "episode"))
    data = {k: ("episode", np.array([r.get(k, np.nan) for r in rows]),
                {"long_name": f"{k.replace('_', ' ')}, mean over the episode's updates"}
                if k not in EPISODE_KEYS else {})
            for k in keys}
    return xr.Dataset(data, coords={"episode": np.array([r["episode"] for r in rows], dtype=np.int64)})


def run(env, agent, *, episodes, warmup_episodes, updates_per_episode, batch_size, seed, replay_size,
        checkpoint=None, checkpoint_every=10, log_every=10, progress=None, evaluator=None,
        eval_every=None) -> xr.Dataset:
    """Train `agent` on `env` and return the per-episode log as a Dataset over `episode`.

    Warm-up episodes act uniformly at random; updates run after every episode once the replay
    holds a batch, warm-up included (as the authors' code does).
    Variables: return, length, terminated (1 when the episode ended by termination, e.g. the
    gyre's target reached), updates (done so far), wall_time, and the mean over the episode's
    updates of every loss that `agent.update` reports (critic_loss and actor_loss always; NaN
    before the first update). With `evaluator` (an `evaluate.Evaluator`), every `eval_every`
    episodes and after the last one the policy is evaluated: eval_return (and eval_success) over
    (eval_point, selection) with eval_episode and eval_updates over eval_point, eval_wall_time (the
    evaluation's own time) and eval_train_wall_time (the training time spent before it).
    With `checkpoint` a path, the run resumes from it when it exists and rewrites it every
    `checkpoint_every` episodes and at the end.
    """
    obs_dim, act_dim = env.observation_space.shape[0], env.action_space.shape[0]
    evaluation = None if evaluator is None else {
        "every": eval_every, "episodes": evaluator.episodes, "seed": evaluator.seed,
        "selections": evaluator.selections, "env_kwargs": dict(evaluator.env_kwargs)}
    header = _header(env, agent, warmup_episodes=warmup_episodes, updates_per_episode=updates_per_episode,
                     batch_size=batch_size, seed=seed, replay_size=replay_size, evaluation=evaluation)
    action_seed, replay_seed = np.random.SeedSequence(seed).spawn(2)  # independent streams
    rng = np.random.default_rng(action_seed)
    torch.manual_seed(seed)
    replay = ReplayBuffer(replay_size, obs_dim, act_dim, seed=int(replay_seed.generate_state(1)[0]))
    rows, evals, start = [], [], 0
    if checkpoint is not None and Path(checkpoint).exists():
        rows, evals, start = _resume(checkpoint, header, episodes, eval_every, agent, replay, rng, env)

    bar = progress if progress is not None else sys.stderr.isatty()
    began = time.perf_counter()
    for episode in tqdm(range(start, episodes), initial=start, total=episodes, disable=not bar, desc="train"):
        t0 = time.perf_counter()
        random_actions = episode < warmup_episodes
        ret, length, terminated = _collect_episode(env, agent, replay, rng, random_actions,
                                                   seed=seed if episode == 0 else None)
        losses = {k: [] for k in LOSSES}
        done_updates = rows[-1]["updates"] if rows else 0
        if len(replay) >= min(batch_size, replay.capacity):
            for _ in range(updates_per_episode):
                for k, v in agent.update(replay.sample(batch_size)).items():
                    losses.setdefault(k, []).append(v)
            done_updates += updates_per_episode
        row = {"episode": episode, "return": ret, "length": length, "terminated": float(terminated),
               "updates": done_updates, "wall_time": time.perf_counter() - t0,
               **_episode_means(losses)}
        rows.append(row)
        last = episode + 1 == episodes
        if evaluator is not None and ((episode + 1) % eval_every == 0 or last):
            t0 = time.perf_counter()
            evals.append({"episode": episode + 1, "updates": done_updates, **evaluator(agent),
                          "wall_time": time.perf_counter() - t0,
                          "train_wall_time": sum(r["wall_time"] for r in rows)})
        if checkpoint is not None and ((episode + 1) % checkpoint_every == 0 or last):
            _save_checkpoint(checkpoint, header, episode + 1, rows, evals, agent, replay, rng, env)
        if not bar and ((episode + 1) % log_every == 0 or last):
            print(_log_line(row, rows, evals, episodes, time.perf_counter() - began), flush=True)
    log = _to_dataset(rows)
    return log.merge(_evals_dataset(evals, evaluator.selections)) if evaluator is not None else log


def _collect_episode(env, agent, replay, rng, random_actions: bool, seed=None):
    """One episode into `replay`, acting uniformly at random (warm-up) or with the agent's
    exploration; `seed` seeds the env (the first episode; None continues its stream). Returns
    (return, length, terminated)."""
    low, high = env.action_space.low, env.action_space.high
    obs, _ = env.reset(seed=seed)
    ret, length, done = 0.0, 0, False
    while not done:
        if random_actions:
            action = rng.uniform(low, high).astype(np.float32)
        else:
            action = agent.act(obs[None], mode="explore")[0]
        next_obs, reward, terminated, truncated, _ = env.step(action)
        replay.add(obs, action, reward, next_obs, terminated, truncated)
        obs, ret, length, done = next_obs, ret + float(reward), length + 1, terminated or truncated
    return ret, length, terminated


def _save_checkpoint(path, header, episodes_done, rows, evals, agent, replay, rng, env) -> None:
    """Everything the run needs to continue after `episodes_done` episodes, written atomically:
    its log, the agent and the replay (each with its own generator), and the random streams of
    the warm-up actions, torch and the env."""
    agents.atomic_save(path, {
        "header": header, "episode": episodes_done, "rows": rows, "evals": evals,
        "agent": agent.state_dict(), "replay": replay.state_dict(),
        "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(),
        "env_rng": env.unwrapped.np_random.bit_generator.state})


def _resume(path, header, episodes, eval_every, agent, replay, rng, env):
    """Restore the agent, the replay and the random streams from the checkpoint at `path` in
    place; returns its (rows, evals, episodes done). Raises CheckpointError if it is another
    run's, holds more than `episodes` or does not fit this agent."""
    state = _load(path, header)
    if state["episode"] > episodes:
        raise CheckpointError(f"{path}: holds {state['episode']} episodes, more than the "
                              f"{episodes} asked for; {RESTART}")
    try:
        agent.load_state_dict(state["agent"])
        replay.load_state_dict(state["replay"])
    except (ValueError, KeyError, RuntimeError) as err:
        raise CheckpointError(f"{path}: does not fit this agent ({err}); {RESTART}") from err
    rng.bit_generator.state = state["rng"]
    torch.set_rng_state(state["torch_rng"])
    env_rng = np.random.default_rng()
    env_rng.bit_generator.state = state["env_rng"]
    env.unwrapped.np_random = env_rng
    # a shorter run's final evaluation is off the schedule of this longer one: redone at its end
    evals = [e for e in state["evals"] if e["episode"] % eval_every == 0]
    return state["rows"], evals, state["episode"]


def _episode_means(losses: dict) -> dict:
    """Every loss's mean over the episode's updates (NaN where it had none): averaged on the
    agent's device and fetched in one transfer, the episode's only host synchronisation of the
    update loop (on a GPU, an update never waits for the host)."""
    out = dict.fromkeys(losses, np.nan)
    seen = [k for k, values in losses.items() if values]
    if seen:
        means = torch.stack([torch.stack([torch.as_tensor(v, dtype=torch.float32) for v in losses[k]])
                             .mean() for k in seen])
        out.update(zip(seen, means.tolist()))
    return out


def _evals_dataset(evals, selections) -> xr.Dataset:
    """The evaluation points as a Dataset: eval_return (eval_point, selection), eval_success for the
    gyre, and eval_episode / eval_updates / eval_wall_time over eval_point."""
    dims = ("eval_point", "selection")
    data = {k: (dims, np.array([e[k] for e in evals], dtype=float)) for k in ("eval_return", "eval_success")
            if evals and k in evals[0]}
    data |= {f"eval_{k}": ("eval_point", np.array([e[k] for e in evals], dtype=float))
             for k in ("episode", "updates", "wall_time", "train_wall_time")}
    return xr.Dataset(data, coords={"eval_point": np.arange(len(evals)),
                                    "selection": np.asarray(selections, dtype=str)})
