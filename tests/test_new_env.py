"""A third environment, defined here, carried through the smoke pipeline by its class and config.

The damped oscillator x'' + c x' + k x = u, whose stiffness k is the parameter mu: the class below
is the whole environment (its spec: pinned episodes, measurement noise, misspecification of the
observed k as KS's, a PD controller as its classical reference, the name of its fixed-case figure's
function, defined beside it), and config.yaml entries name it. Nothing in hypember or the workflow knows it; the
pipeline trains, sweeps, merges
and draws it. The class is importable by the pipeline's jobs through PYTHONPATH (this folder).
"""
from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
import xarray as xr
import yaml

from hypember.envs import BatchedEnv, ObservedMuMisspecification


class OscillatorVecEnv(ObservedMuMisspecification, BatchedEnv):
    """n damped oscillators; obs [x, v, k] (float32), action u in [-1, 1], reward -(x^2 + 0.1 u^2)."""

    name, gym_id, label = "osc", "hypember-test/Oscillator-v0", "damped oscillator"
    classical_settings = ("gain",)
    case_plot = f"{__name__}:plot_oscillator_cases"  # the drawing lives outside the class

    def __init__(self, num_envs: int = 1, *, dt=0.05, damping=0.1, max_steps=200, k_range=(0.5, 2.0)):
        self.num_envs, self.dt, self.damping, self.max_steps = int(num_envs), dt, damping, int(max_steps)
        self.k_range = tuple(k_range)
        self.single_observation_space = gym.spaces.Box(-np.inf, np.inf, (3,), np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)

    def reset_from(self, rng, seed, options):
        n, options = self.num_envs, dict(options or {})
        mu, x0 = rng.uniform(*self.k_range, size=n), rng.uniform(-1.0, 1.0, size=(n, 2))
        if "mu" in options:
            mu = np.broadcast_to(np.asarray(options["mu"], dtype=float), (n,)).copy()
        if "x0" in options:
            x0 = np.broadcast_to(np.asarray(options["x0"], dtype=float), (n, 2)).copy()
        self.mu, self._x, self._steps = mu, x0, np.zeros(n, dtype=np.int64)
        return self._observe(), {}

    def step(self, actions):
        u = np.clip(np.asarray(actions, dtype=float), -1.0, 1.0)[:, 0]
        x, v = self._x.T
        reward = -(x**2 + 0.1 * u**2)
        v = v + self.dt * (-self.mu * x - self.damping * v + u)
        self._x = np.column_stack([x + self.dt * v, v])
        self._steps += 1
        truncated = self._steps >= self.max_steps
        return self._observe(), reward, np.zeros(self.num_envs, dtype=bool), truncated, {}

    def _observe(self):
        return np.column_stack([self._x, self.mu]).astype(np.float32)

    @property
    def state(self):
        return self._x.copy()

    # ---- the spec
    def pinned_episodes(self):
        return {"mu": self.mu, "x0": self.state}, {}

    def state_coords(self):
        return {"component": np.array(["x", "v"])}

    def measure(self, obs, level, normal):
        obs[:, :2] += normal((obs.shape[0], 2)) * level
        return obs

    @staticmethod
    def classical(obs, gain):
        return -gain * (obs[:, :1] + obs[:, 1:2])  # PD: stiffer and more damped

    @staticmethod
    def case_figures(algos):
        return ["osc_cases"]


def plot_oscillator_cases(ds, case, env_kwargs, save):
    """The fixed case's figure that the class names (`case_plot`): x over the steps per condition."""
    import matplotlib.pyplot as plt

    conditions = ds["condition"].values
    fig, axes = plt.subplots(1, len(conditions), figsize=(3 * len(conditions), 2.5), squeeze=False)
    for ax, condition in zip(axes[0], conditions):
        for algo in ds["algo"].values:
            c = ds.sel(algo=algo, condition=condition).dropna("step", how="all")
            ax.plot(c["step"], c["state"].sel(component="x"), label=str(algo))
        ax.set(title=str(condition), xlabel="step")
    axes[0, 0].legend(fontsize=6)
    save(fig, "osc_cases")


CLASS = f"{__name__}:OscillatorVecEnv"
ALGOS = ("td3",)  # one agent keeps the test short; the ensembles' paths do not depend on the env


def oscillator_config(raw: dict) -> dict:
    """config.yaml with the oscillator as its only environment, two agents, at the smoke scale."""
    cfg = copy.deepcopy(raw)
    cfg["scale"] = "smoke"
    cfg["envs"] = {"osc": {"class": CLASS,
                           "kwargs": {"dt": 0.05, "damping": 0.1, "max_steps": 100, "k_range": [0.5, 2.0]},
                           "eval_kwargs": {"max_steps": 100}}}
    for key in ("episodes", "updates_per_episode", "eval_every"):
        cfg["training"][key] = {"osc": cfg["training"][key]["ks"]}
    cfg["algorithms"] = {a: cfg["algorithms"][a] for a in ALGOS}
    cfg["references"] = {"zero": {}, "classical": {"osc": {"gain": 2.0}}}
    cfg["cases"] = {"osc": {"algos": list(ALGOS), "reset": {"seed": 3, "mu": 1.0, "x0": [1.0, 0.0]},
                            "conditions": cfg["cases"]["ks"]["conditions"], "q_levels": [0.0],
                            "noise_seed": 7}}
    smoke = cfg["scales"]["smoke"]
    smoke["envs"] = {"osc": {"kwargs": {"max_steps": 30}, "eval_kwargs": {"max_steps": 30}}}
    smoke["training"] = {**smoke["training"], **{k: {"osc": smoke["training"][k]["ks"]}
                                                 for k in ("episodes", "updates_per_episode", "eval_every")}}
    smoke["algorithms"] = {a: smoke["algorithms"][a] for a in ALGOS}
    smoke.pop("cases", None)
    cfg["scales"] = {"smoke": smoke}
    return cfg


@pytest.mark.slow
def test_a_new_environment_runs_through_the_smoke_pipeline(tmp_path):
    from conftest import ROOT, run_with_config

    config = oscillator_config(yaml.safe_load((ROOT / "config.yaml").read_text()))
    results = run_with_config(tmp_path / "project", config)
    robustness = xr.load_dataset(results / "cubes" / "robustness.nc", engine="h5netcdf")
    assert list(robustness["env"].values) == ["osc"]
    assert set(robustness["algo"].values) == {*ALGOS, "zero", "classical"}
    mean = robustness["return"].sel(env="osc", scenario="measurement", level=0.0, selection="mean")
    mean = mean.mean(["seed", "episode"])
    assert np.isfinite(robustness["return"].sel(selection="mean")).all()
    # the PD controller damps the oscillator: it beats zero action on the same pinned episodes
    assert float(mean.sel(algo="classical")) > float(mean.sel(algo="zero"))
    training = xr.load_dataset(results / "cubes" / "training.nc", engine="h5netcdf")
    assert np.isfinite(training["eval_return"].sel(env="osc", algo=list(ALGOS))).all()
    case = xr.load_dataset(results / "cubes" / "cases_osc.nc", engine="h5netcdf")
    assert case["state"].dims[-1] == "component" and list(case["component"].values) == ["x", "v"]
    figures = {p.name for p in (results / "figures").iterdir()}
    assert {"training_osc.png", "robustness_osc_measurement.png", "osc_cases.png"} <= figures
