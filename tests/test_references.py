"""Reference controllers, paired noise across selections, and evaluation during training."""
import numpy as np
import pytest
from test_train import RUN, assert_same, build, params, same_log

from hypember import controllers, train
from hypember.envs import make_vec
from hypember.envs.perturb import perturb
from hypember.evaluate import Evaluator, episode_options


def space(env):
    return make_vec(env, 1).single_action_space


def test_proportional_feedback_by_hand():
    ks = controllers.make("classical", "ks", space("ks"), gain=2.0)
    obs = np.array([[0.1, -0.3, 0.6, -0.7, 0.0, 0.25, -0.05, 2.0, 0.175]])  # 8 sensors, then mu
    expected = [[-0.2, 0.6, -1.0, 1.0, 0.0, -0.5, 0.1, -1.0]]  # -2 * sensors, clipped to [-1, 1]
    np.testing.assert_allclose(ks.act(obs), expected, rtol=1e-6)
    assert ks.act(obs[0]).shape == (8,) and ks.act(obs).dtype == np.float32


def test_head_for_the_target_at_full_speed_by_hand():
    gyre = controllers.make("classical", "gyre", space("gyre"))
    obs = np.array([[0.3, -0.4, 1.0, 0.2, 1.0], [0.0, 0.0, 0.5, 0.2, 1.0]])  # dx, dy, zeta, beta, omega
    np.testing.assert_allclose(gyre.act(obs), [[0.6, -0.8], [0.0, 0.0]], rtol=1e-6)  # there: stop


def test_zero_action_and_bad_settings():
    assert (controllers.make("zero", "ks", space("ks")).act(np.ones((3, 9))) == 0).all()
    with pytest.raises(ValueError, match="unknown reference"):
        controllers.make("pid", "ks", space("ks"))
    with pytest.raises(ValueError, match="gain"):
        controllers.make("classical", "ks", space("ks"))
    with pytest.raises(ValueError, match="gain=-1"):
        controllers.make("classical", "ks", space("ks"), gain=-1.0)
    with pytest.raises(ValueError, match="mode"):
        controllers.make("zero", "gyre", space("gyre")).act(np.zeros(5), mode="ua", lam=0.0)


@pytest.mark.parametrize("env", ["ks", "gyre"])
@pytest.mark.parametrize("levels", [(0.3, 0.0), (0.0, 0.3), (0.3, 0.3)])
def test_the_noise_draws_are_identical_across_selections(env, levels):
    """S blocks of the same E episodes (the sweeps' selections) see the same perturbed episodes."""
    S, E = 3, 4
    kwargs = {"max_steps": 20, **({"burn_in": 5.0} if env == "ks" else {})}
    options, kwargs = episode_options(env, kwargs, episodes=E, seed=5)
    tiled = {k: np.tile(v, (S,) + (1,) * (v.ndim - 1)) for k, v in options.items()}
    venv = perturb(make_vec(env, S * E, **kwargs), *levels, seed=9, repeat=S)
    obs, _ = venv.reset(seed=5, options=tiled)
    seen = [obs]
    for _ in range(10):
        obs, *_ = venv.step(np.zeros((S * E, venv.single_action_space.shape[0]), np.float32))
        seen.append(obs)
    blocks = np.stack(seen).reshape(len(seen), S, E, -1)
    for s in range(1, S):
        np.testing.assert_array_equal(blocks[:, s], blocks[:, 0])
    assert not np.array_equal(blocks[:, 0, 0], blocks[:, 0, 1])  # the episodes themselves differ
    with pytest.raises(ValueError, match="repeat"):
        perturb(make_vec(env, 5, **kwargs), *levels, seed=9, repeat=2)


def evaluator():
    return Evaluator("gyre", {"max_steps": 40}, episodes=3, seed=11, selections=["mean"])


def test_evaluation_leaves_the_training_curve_unchanged():
    env, agent = build()
    plain = train.run(env, agent, **RUN, progress=False)
    env2, agent2 = build()
    evaluated = train.run(env2, agent2, **RUN, progress=False, evaluator=evaluator(), eval_every=2)
    same_log(plain, evaluated[list(plain.data_vars)].drop_dims(["eval_point", "selection"], errors="ignore"))
    assert_same(params(agent), params(agent2))
    # after episodes 2 and 4, and after the last one (5)
    assert list(evaluated.eval_episode.values) == [2, 4, 5]
    assert list(evaluated.eval_updates.values) == [16, 32, 40]
    assert np.isfinite(evaluated.eval_return).all() and evaluated.eval_return.dims == ("eval_point", "selection")
    # the evaluation is of the policy: a different agent earns a different return
    assert len(np.unique(evaluated.eval_return.values)) > 1


def test_resume_reproduces_the_evaluation_curve(tmp_path):
    full = train.run(*build(), **RUN, progress=False, evaluator=evaluator(), eval_every=2)
    ckpt = tmp_path / "seed3.pt"
    train.run(*build(), **{**RUN, "episodes": 3}, checkpoint=ckpt, checkpoint_every=1, progress=False,
              evaluator=evaluator(), eval_every=2)
    resumed = train.run(*build(), **RUN, checkpoint=ckpt, progress=False, evaluator=evaluator(), eval_every=2)
    same_log(full, resumed)
    with pytest.raises(train.CheckpointError, match="evaluation"):  # another evaluation: another run
        train.run(*build(), **RUN, checkpoint=ckpt, progress=False, evaluator=evaluator(), eval_every=3)


def test_a_reference_sweep_stands_for_every_seed(tmp_path):
    from hypember import config as hc
    from hypember import jobs

    config = hc.load(scale="smoke")
    job = hc.sweep_job(config, "gyre", "classical", [0, 1, 2], "measurement")
    ds = jobs.sweep(job, None, tmp_path / "sweep.nc")
    assert list(ds["seed"].values) == [0, 1, 2] and list(ds["selection"].values) == ["mean"]
    assert (ds["return"].diff("seed") == 0).all()  # one evaluation, broadcast
    assert float(ds["success"].sel(level=0.0).mean()) == 1.0  # straight for the target: arrives
