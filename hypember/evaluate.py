"""Robustness evaluation of trained agents (PROTOCOL section 4) and the fixed-case recordings.

Common random numbers: the evaluation episodes (mu, initial field / start and target) are drawn
once from `seed` by a vector env of `episodes` environments and pinned into every
(level, selection) block through reset options (the env's `pinned_episodes`: KS starts from the
drawn post-burn-in field with `burn_in = 0`, which also burns in only once), so every agent,
scenario, level and selection sees the same episodes. Each level is one perturbed vector env of
selections x episodes environments; the perturbation streams are seeded by `seed` too, so their
standard-normal draws are the same at every level (the noise only scales with the level) and for
every selection within a level (each selection's block replays the same draws: "UA vs mean" and the
lambdas are paired comparisons).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from hypember.envs import make_vec
from hypember.envs.perturb import perturb, scenario_levels
from hypember.selections import act_kwargs


def episode_options(env_name, env_kwargs, *, episodes, seed):
    """Reset options that pin the `episodes` episodes a vector env draws from `seed`, and the env
    kwargs that replay them exactly (KS: burn-in already done)."""
    venv = make_vec(env_name, episodes, **env_kwargs)
    venv.reset(seed=seed)
    options, overrides = venv.pinned_episodes()
    return options, {**env_kwargs, **overrides}


def _act(agent, obs, selection):
    return agent.act(obs, **act_kwargs(selection))


def sweep(agent, env_name, env_kwargs, *, scenario, levels, selections, episodes, seed,
          pinned=None) -> xr.Dataset:
    """Returns of `agent` under `scenario` at every level and selection, over dims
    (level, selection, episode): return, length, and where the env has them success (reaching
    its goal) and final_<key> of its final_info (the gyre's final_distance).

    `pinned`: the (options, kwargs) of `episode_options` for these episodes and seed, when the
    caller has them already (evaluation during training reuses one draw)."""
    L, S, E = shape = len(levels), len(selections), episodes
    options, kwargs = pinned or episode_options(env_name, env_kwargs, episodes=E, seed=seed)
    tiled = {k: np.tile(v, (S,) + (1,) * (v.ndim - 1)) for k, v in options.items()}
    venvs = [perturb(make_vec(env_name, S * E, **kwargs), *scenario_levels(scenario, p), seed=seed,
                     repeat=S) for p in levels]
    spec = venvs[0].core
    obs = np.stack([v.reset(seed=seed, options=tiled)[0] for v in venvs]).reshape(L, S, E, -1)
    act_dim = venvs[0].single_action_space.shape[0]
    live = np.ones(shape, dtype=bool)
    ret, length = np.zeros(shape), np.zeros(shape, dtype=np.int64)
    success = np.zeros(shape)  # 0/1 floats (a cube fills NaN where an env has none)
    final = {key: np.full(shape, np.nan) for key in spec.final_info}
    while live.any():
        actions = np.zeros((L, S, E, act_dim), dtype=np.float32)
        for s, selection in enumerate(selections):
            mask = live[:, s]
            if mask.any():
                actions[:, s][mask] = _act(agent, obs[:, s][mask], selection)
        results = [v.step(a.reshape(S * E, act_dim)) for v, a in zip(venvs, actions)]
        next_obs, reward, terminated, truncated, info = zip(*results)
        ret += np.where(live, np.stack(reward).reshape(shape), 0.0)
        length += live
        success = np.where(live, np.stack(terminated).reshape(shape), success)
        for key, values in final.items():
            final[key] = np.where(live, np.stack([i[key] for i in info]).reshape(shape), values)
        live &= ~(np.stack(terminated) | np.stack(truncated)).reshape(shape)
        obs = np.stack(next_obs).reshape(L, S, E, -1)

    dims = ("level", "selection", "episode")
    data = {"return": (dims, ret), "length": (dims, length)}
    if spec.success:
        data["success"] = (dims, success)
    data |= {f"final_{key}": (dims, values) for key, values in final.items()}
    return xr.Dataset(data, coords={"level": np.asarray(levels, dtype=float),
                                    "selection": np.asarray(selections, dtype=str),
                                    "episode": np.arange(E), "scenario": scenario, "env": env_name})


class Evaluator:
    """Evaluation during training: the deterministic policy's mean return (and success, where the env has it) per
    selection on `episodes` pinned full-length episodes drawn once from `seed`, unperturbed.

    It draws nothing from the training streams (its episodes and env are its own, and the
    deterministic selections use no random numbers), so a run trains exactly as one without it."""

    def __init__(self, env_name, env_kwargs, *, episodes, seed, selections):
        self.env_name, self.env_kwargs, self.episodes, self.seed = env_name, env_kwargs, episodes, seed
        self.selections = list(selections)
        self.pinned = episode_options(env_name, env_kwargs, episodes=episodes, seed=seed)

    def __call__(self, agent) -> dict:
        ds = sweep(agent, self.env_name, self.env_kwargs, scenario="measurement", levels=[0.0],
                   selections=self.selections, episodes=self.episodes, seed=self.seed,
                   pinned=self.pinned).isel(level=0).mean("episode")
        out = {"eval_return": ds["return"].values}
        if "success" in ds:
            out["eval_success"] = ds["success"].values
        return out


def rollout(agent, env_name, env_kwargs, *, reset_seed, options, measurement, misspecification,
            selection, noise_seed, record=("state", "obs", "action", "reward", "q")) -> xr.Dataset:
    """One episode from pinned reset options, recorded per step (everything before the step).

    Variables (as asked in `record`): the physical state (the env's `state_variable`: KS `y` over
    (step, x), gyre `state` over (step, component) with components x, y, t), the observed (perturbed) `obs`, `action`,
    `reward`, and `q_mean` / `q_std` of the chosen action over the agent's critics; plus the
    episode's `return` and `length`.
    """
    unknown = set(record) - {"state", "obs", "action", "reward", "q"}
    if unknown:
        raise ValueError(f"record={record!r} is invalid: entries must be among state, obs, action, reward, q")
    venv = perturb(make_vec(env_name, 1, **env_kwargs), measurement, misspecification, seed=noise_seed)
    obs, _ = venv.reset(seed=reset_seed, options=options)
    rows, done = {k: [] for k in ("state", "obs", "action", "reward", "q_mean", "q_std")}, False
    while not done:
        action = _act(agent, obs, selection)
        rows["state"].append(venv.state[0])
        rows["obs"].append(obs[0])
        rows["action"].append(action[0])
        if "q" in record:
            q = agent.q_values(obs, action)[:, 0]
            rows["q_mean"].append(q.mean())
            rows["q_std"].append(q.std())
        obs, reward, terminated, truncated, _ = venv.step(action)
        rows["reward"].append(reward[0])
        done = bool(terminated[0] or truncated[0])

    rewards = np.array(rows["reward"])
    spec = venv.core
    state_name, state_dims = spec.state_variable
    data = {"return": rewards.sum(), "length": len(rewards)}
    if "state" in record:
        data[state_name] = (state_dims, np.array(rows["state"]), {"long_name": spec.state_long_name})
    if "obs" in record:
        data["obs"] = (("step", "obs_dim"), np.array(rows["obs"]))
    if "action" in record:
        data["action"] = (("step", "act_dim"), np.array(rows["action"]))
    if "reward" in record:
        data["reward"] = ("step", rewards)
    if "q" in record:
        data |= {"q_mean": ("step", np.array(rows["q_mean"])), "q_std": ("step", np.array(rows["q_std"]))}
    coords = {"step": np.arange(len(rewards))}
    if "state" in record:
        coords |= spec.state_coords()
    return xr.Dataset(data, coords=coords)
