"""Robustness evaluation of trained agents (PROTOCOL section 4) and the fixed-case recordings.

Common random numbers: the evaluation episodes (mu, initial field / start and target) are drawn
once from `seed` by a vector env of `episodes` environments and pinned into every
(level, selection) block through reset options, so every agent, scenario, level and selection sees
the same episodes. The KS blocks start from the drawn post-burn-in field with `burn_in = 0` (the
solver carries no history across calls, so the field is the whole state), which also does the
burn-in only once. Each level is one perturbed vector env of selections x episodes environments;
the perturbation streams are seeded by `seed` too, so their standard-normal draws are the same at
every level (the noise only scales with the level) and for every selection within a level (each
selection's block replays the same draws: "UA vs mean" and the lambdas are paired comparisons).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from hypember.selections import act_kwargs
from hypember.envs import make_vec
from hypember.envs.gyre import vorticity
from hypember.envs.perturb import gyre_obs_scale, perturb, scenario_levels


def episode_options(env_name, env_kwargs, *, episodes, seed):
    """Reset options that pin the `episodes` episodes a vector env draws from `seed`, and the env
    kwargs that replay them exactly (KS: burn-in already done)."""
    venv = make_vec(env_name, episodes, **env_kwargs)
    venv.reset(seed=seed)
    if env_name == "ks":
        return {"mu": venv.mu, "u0": venv.state}, {**env_kwargs, "burn_in": 0.0}
    return {"mu": venv.mu, "start": venv.state[:, :2], "target": venv.target}, dict(env_kwargs)


def _act(agent, obs, selection):
    return agent.act(obs, **act_kwargs(selection))


def sweep(agent, env_name, env_kwargs, *, scenario, levels, selections, episodes, seed,
          pinned=None) -> xr.Dataset:
    """Returns of `agent` under `scenario` at every level and selection, over dims
    (level, selection, episode): return, length, and for the gyre success and final_distance.

    `pinned`: the (options, kwargs) of `episode_options` for these episodes and seed, when the
    caller has them already (evaluation during training reuses one draw)."""
    L, S, E = shape = len(levels), len(selections), episodes
    options, kwargs = pinned or episode_options(env_name, env_kwargs, episodes=E, seed=seed)
    tiled = {k: np.tile(v, (S,) + (1,) * (v.ndim - 1)) for k, v in options.items()}
    venvs = [perturb(make_vec(env_name, S * E, **kwargs), *scenario_levels(scenario, p), seed=seed,
                     repeat=S) for p in levels]
    obs = np.stack([v.reset(seed=seed, options=tiled)[0] for v in venvs]).reshape(L, S, E, -1)
    act_dim = venvs[0].single_action_space.shape[0]
    live = np.ones(shape, dtype=bool)
    ret, length = np.zeros(shape), np.zeros(shape, dtype=np.int64)
    success, distance = np.zeros(shape), np.full(shape, np.nan)  # success as 0/1 floats (cubes fill NaN)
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
        if env_name == "gyre":
            distance = np.where(live, np.stack([i["distance"] for i in info]).reshape(shape), distance)
        live &= ~(np.stack(terminated) | np.stack(truncated)).reshape(shape)
        obs = np.stack(next_obs).reshape(L, S, E, -1)

    dims = ("level", "selection", "episode")
    data = {"return": (dims, ret), "length": (dims, length)}
    if env_name == "gyre":
        data |= {"success": (dims, success), "final_distance": (dims, distance)}
    return xr.Dataset(data, coords={"level": np.asarray(levels, dtype=float),
                                    "selection": np.asarray(selections, dtype=str),
                                    "episode": np.arange(E), "scenario": scenario, "env": env_name})


class Evaluator:
    """Evaluation during training: the deterministic policy's mean return (and gyre success) per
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

    Variables (as asked in `record`): the physical state (KS `y` over (step, x), gyre `state` over
    (step, component) with components x, y, t), the observed (perturbed) `obs`, `action`,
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
    state_var = ("y", ("step", "x")) if env_name == "ks" else ("state", ("step", "component"))
    data = {"return": rewards.sum(), "length": len(rewards)}
    if "state" in record:
        data[state_var[0]] = (state_var[1], np.array(rows["state"]))
    if "obs" in record:
        data["obs"] = (("step", "obs_dim"), np.array(rows["obs"]))
    if "action" in record:
        data["action"] = (("step", "act_dim"), np.array(rows["action"]))
    if "reward" in record:
        data["reward"] = ("step", rewards)
    if "q" in record:
        data |= {"q_mean": ("step", np.array(rows["q_mean"])), "q_std": ("step", np.array(rows["q_std"]))}
    coords = {"step": np.arange(len(rewards))}
    if env_name == "ks" and "state" in record:
        coords["x"] = venv.unwrapped.x
    elif "state" in record:
        coords["component"] = np.array(["x", "y", "t"])
    return xr.Dataset(data, coords=coords)


def q_map(agent, env_kwargs, *, mu, target, t, measurement, noise_seed, grid, selection="mean") -> xr.Dataset:
    """Ensemble Q mean / std of the selected action over particle positions in [0, 2] x [0, 1]
    (`grid` points per unit length) at time t, for the gyre with parameters mu and this target.

    The observation is the env's [x_ref - x, y_ref - y, zeta, beta, omega] with the measurement
    scenario's noise N(0, (measurement * [2, 1, pi^2 A])^2) on its first three entries.
    """
    A = make_vec("gyre", 1, **env_kwargs).A
    xs, ys = np.linspace(0.0, 2.0, 2 * (grid - 1) + 1), np.linspace(0.0, 1.0, grid)
    X, Y = np.meshgrid(xs, ys)  # (ny, nx)
    x, y = X.ravel(), Y.ravel()
    beta, omega = mu
    obs = np.column_stack([target[0] - x, target[1] - y, vorticity(x, y, t, beta, omega, A),
                           np.full_like(x, beta), np.full_like(x, omega)])
    noise = np.random.default_rng(noise_seed).standard_normal((x.size, 3))
    obs[:, :3] += noise * measurement * gyre_obs_scale(A)
    obs = obs.astype(np.float32)
    q = agent.q_values(obs, _act(agent, obs, selection)).reshape(-1, *X.shape)
    return xr.Dataset({"q_mean": (("y", "x"), q.mean(0)), "q_std": (("y", "x"), q.std(0))},
                      coords={"x": xs, "y": ys, "t": float(t)})
