"""Robustness sweeps, fixed-case rollouts and Q maps with small real (untrained) agents."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import xarray as xr
import yaml

import hypember  # noqa: F401  (registers the envs)
from hypember import agents, evaluate, jobs, selections
from hypember.envs import make_vec
from hypember.envs.gyre import GyreVecEnv

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
GYRE = {"max_steps": 30}
KS = {"max_steps": 12, "burn_in": 4.0, "mu_sampling": "uniform"}
CASE = {"mu": [0.19, 0.85], "start": [0.55, 0.51], "target": [1.09, 0.13]}


def make_agent(algo, env_id, **env_kwargs):
    env = gym.make(env_id, **env_kwargs)
    net = {"type": "mlp", "hidden": [16, 16]}
    extra = {"ensemble_size": 3} if algo == "sunrise" else {}
    hparams = {**CONFIG["agent_defaults"], **CONFIG["algorithms"][algo], "actor": net, "critic": net,
               **extra, "device": "cpu", "threads": 1, "seed": 1}
    return agents.make(algo, env.observation_space, env.action_space, **hparams)


@pytest.fixture(scope="module")
def gyre_agent():
    return make_agent("sunrise", "hypember/DoubleGyre-v0", **GYRE)


class Spy:
    """Records the observations and batch sizes of every act call."""

    def __init__(self, agent):
        self.agent, self.calls = agent, []

    def act(self, obs, mode, lam=None):
        self.calls.append((mode, lam, obs.copy()))
        return self.agent.act(obs, mode=mode, lam=lam)


def test_sweep_shapes_coords_and_determinism(gyre_agent):
    kw = dict(scenario="combined", levels=[0.0, 0.2, 0.4], selections=["mean", "ua_0", "ua_0.25"],
              episodes=4, seed=11)
    ds = evaluate.sweep(gyre_agent, "gyre", GYRE, **kw)
    assert ds["return"].dims == ("level", "selection", "episode")
    assert ds.sizes == {"level": 3, "selection": 3, "episode": 4}
    assert list(ds.selection.values) == ["mean", "ua_0", "ua_0.25"] and ds.selection.dtype.kind == "U"
    assert ds.scenario.item() == "combined" and ds.env.item() == "gyre"
    for name in ("return", "length", "success", "final_distance"):
        assert np.isfinite(ds[name]).all()
    xr.testing.assert_identical(ds, evaluate.sweep(gyre_agent, "gyre", GYRE, **kw))
    other = evaluate.sweep(gyre_agent, "gyre", GYRE, **{**kw, "seed": 12})
    assert not np.array_equal(other["return"], ds["return"])


def test_common_random_numbers(gyre_agent):
    """Every (level, selection) block starts from the episodes a plain vec env draws from the seed."""
    spy = Spy(gyre_agent)
    evaluate.sweep(spy, "gyre", GYRE, scenario="misspecification", levels=[0.0, 0.3],
                   selections=["mean", "ua_0.5"], episodes=5, seed=3)
    first, _ = make_vec("gyre", 5, **GYRE).reset(seed=3)
    assert [c[:2] for c in spy.calls[:2]] == [("mean", None), ("ua", 0.5)]
    for _, _, obs in spy.calls[:2]:  # first step: all levels of one selection in one call
        np.testing.assert_array_equal(obs.reshape(2, 5, -1), np.stack([first, first]))


def test_level_zero_equals_unperturbed_ks():
    agent = make_agent("td3", "hypember/KS-v0", **KS)
    ds = evaluate.sweep(agent, "ks", KS, scenario="combined", levels=[0.0, 0.1], selections=["mean"],
                        episodes=3, seed=5)
    assert "success" not in ds and (ds.length == 12).all()
    venv = make_vec("ks", 3, **KS)
    obs, _ = venv.reset(seed=5)
    ret = np.zeros(3)
    for _ in range(12):
        obs, reward, *_ = venv.step(agent.act(obs, mode="mean"))
        ret += reward
    np.testing.assert_allclose(ds["return"].sel(level=0.0, selection="mean"), ret, rtol=1e-6)
    assert not np.allclose(ds["return"].sel(level=0.1, selection="mean"), ret, rtol=1e-6)


def test_terminated_envs_are_masked():
    kwargs = {"max_steps": 40, "target_radius_sq": 0.3}  # big target: some episodes end early
    agent = Spy(make_agent("td3", "hypember/DoubleGyre-v0", **kwargs))
    ds = evaluate.sweep(agent, "gyre", kwargs, scenario="measurement", levels=[0.0], selections=["mean"],
                        episodes=16, seed=2)
    ended = ds.success.values[0, 0] == 1
    assert ended.any() and not ended.all()
    assert (ds.length.values[0, 0][ended] < 40).all() and (ds.length.values[0, 0][~ended] == 40).all()
    sizes = [len(obs) for *_, obs in agent.calls]
    assert sizes[0] == 16 and sizes == sorted(sizes, reverse=True) and sizes[-1] < 16
    assert (ds.final_distance.values[0, 0][~ended] >= 0).all()
    # a masked episode's return is the return of the same episode played alone until it ends
    options, _ = evaluate.episode_options("gyre", kwargs, episodes=16, seed=2)
    i = int(np.argmax(ended))
    alone = evaluate.rollout(agent.agent, "gyre", kwargs, reset_seed=0, measurement=0.0, misspecification=0.0,
                             options={k: v[i] for k, v in options.items()}, selection="mean", noise_seed=0,
                             record=("reward",))
    assert int(alone.length) == int(ds.length[0, 0, i])
    np.testing.assert_allclose(float(alone["return"]), float(ds["return"][0, 0, i]), rtol=1e-6)


def test_selection_names():
    assert selections.act_kwargs("mean") == {"mode": "mean"}
    assert selections.act_kwargs(selections.ua(0.25)) == {"mode": "ua", "lam": 0.25}
    for bad in ("ucb", "ua_x"):
        with pytest.raises(ValueError, match="selection"):
            selections.act_kwargs(bad)
    td3 = make_agent("td3", "hypember/DoubleGyre-v0", **GYRE)
    with pytest.raises(ValueError, match="ua"):
        evaluate.sweep(td3, "gyre", GYRE, scenario="measurement", levels=[0.0], selections=["ua_0.25"],
                       episodes=1, seed=0)


def test_rollout_records_the_fixed_case(gyre_agent):
    kw = dict(reset_seed=2024, options=CASE, measurement=0.4, misspecification=0.4, selection="ua_0.25",
              noise_seed=7)
    ds = evaluate.rollout(gyre_agent, "gyre", GYRE, **kw)
    n = int(ds.length)
    assert ds.state.dims == ("step", "component") and ds.state.shape == (n, 3)
    np.testing.assert_allclose(ds.state[0], [0.55, 0.51, 0.0])
    assert ds.obs.shape == (n, 5) and ds.action.shape == (n, 2) and ds.q_mean.shape == (n,)
    assert (ds.q_std >= 0).all()
    np.testing.assert_allclose(float(ds["return"]), float(ds.reward.sum()))
    xr.testing.assert_identical(ds, evaluate.rollout(gyre_agent, "gyre", GYRE, **kw))
    clean = evaluate.rollout(gyre_agent, "gyre", GYRE, **{**kw, "measurement": 0.0, "misspecification": 0.0})
    np.testing.assert_array_equal(clean.obs[:, 3:], np.tile(CASE["mu"], (int(clean.length), 1)).astype(np.float32))
    assert not np.array_equal(clean.obs[0], ds.obs[0])


def test_rollout_ks_field():
    agent = make_agent("sunrise", "hypember/KS-v0", **KS)
    ds = evaluate.rollout(agent, "ks", KS, reset_seed=2024, options={"mu": 0.175}, measurement=0.2,
                          misspecification=0.3, selection="mean", noise_seed=7)
    assert ds.y.dims == ("step", "x") and ds.y.shape == (12, 64) and ds.x.size == 64
    assert ds.obs.shape == (12, 9) and ds.action.shape == (12, 8)
    assert ds.obs[0, -1] != np.float32(0.175)  # the observed mu is misspecified


def test_q_map(gyre_agent):
    """The gyre's case map: its observations over the domain, one grid per level; the cases job's
    Q mean / std of the agent there."""
    job = {"reset": CASE, "env_kwargs": GYRE, "noise_seed": 7, "q_grid": 5, "q_levels": [0.0, 0.4]}
    points = GyreVecEnv.case_map(job)
    assert points.obs.shape == (2, 5, 9, 5) and points.obs.dtype == np.float32
    np.testing.assert_array_equal(points.obs[:, :, :, 3:], np.broadcast_to(np.float32(CASE["mu"]), (2, 5, 9, 2)))
    ds = jobs.q_map(gyre_agent, points)
    assert ds.map_q_mean.dims == ("q_level", "map_y", "map_x") and ds.map_q_mean.shape == (2, 5, 9)
    assert float(ds.map_x[-1]) == 2.0 and float(ds.map_y[-1]) == 1.0 and (ds.map_q_std >= 0).all()
    clean, noisy = ds.map_q_mean.sel(q_level=0.0), ds.map_q_mean.sel(q_level=0.4)
    assert not np.allclose(noisy, clean)
    xr.testing.assert_identical(ds, jobs.q_map(gyre_agent, GyreVecEnv.case_map(job)))
    assert GyreVecEnv.case_map({k: v for k, v in job.items() if k != "q_grid"}) is None


def test_a_job_notebook_opened_by_hand_runs_the_smoke_job(monkeypatch, capsys):
    """Without Snakemake's parameters a sweep notebook reads the smoke run's model and writes to a
    temporary folder; with them, it keeps the paths it was given."""
    root = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(root / "notebooks")  # as JupyterLab does: not the project root
    job, paths = jobs.notebook_job("sweep", None, model=None, output=None)
    assert Path.cwd() == root
    assert (job["scale"], job["algo"], job["scenario"]) == ("smoke", "td3", "measurement")
    assert paths["model"] == "results/smoke/train/gyre/td3/seed0.pt"
    assert paths["output"].suffix == ".nc" and not paths["output"].exists()
    assert "measurement at levels" in capsys.readouterr().out
    given = {"model": "m.pt", "output": "o.nc"}
    assert jobs.notebook_job("sweep", job, **given)[1] == given
