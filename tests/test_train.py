"""Training loop: log schema, determinism, and bit-identical resume after an interruption or a kill."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import hypember  # noqa: F401  (registers the envs)
from hypember import agents, train

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())
SMALL = {"actor": {"type": "mlp", "hidden": [16, 16]}, "critic": {"type": "mlp", "hidden": [16, 16]}}
RUN = dict(episodes=5, warmup_episodes=2, updates_per_episode=8, batch_size=16, seed=3, replay_size=500,
           log_every=1)


def build(algo="td3", max_steps=25, **overrides):
    """A tiny gyre env and a small agent from config.yaml's hyperparameters (one thread)."""
    env = gym.make("hypember/DoubleGyre-v0", max_steps=max_steps)
    hparams = {**CONFIG["agent_defaults"], **CONFIG["algorithms"][algo], **SMALL,
               "device": "cpu", "threads": 1, "seed": 3, **overrides}
    return env, agents.make(algo, env.observation_space, env.action_space, **hparams)


def params(agent):
    return {k: v for k, v in agent.state_dict().items() if k not in ("header",)}


def assert_same(a, b):
    """Nested equality of state dicts / logs, exact for tensors and arrays."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_same(x, y)
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b)
    else:
        np.testing.assert_array_equal(a, b)


def same_log(a, b):
    assert_same({k: a[k].values for k in a.variables if not k.endswith("wall_time")},
                {k: b[k].values for k in b.variables if not k.endswith("wall_time")})


def test_log_schema(capsys):
    env, agent = build()
    log = train.run(env, agent, **{**RUN, "log_every": 2}, progress=False)
    assert log.sizes == {"episode": 5} and list(log.episode.values) == [0, 1, 2, 3, 4]
    for name in ("return", "length", "wall_time", "critic_loss", "actor_loss", "terminated"):
        assert name in log
    # updates from the first episode on, once the replay holds a batch: warm-up included
    assert np.isfinite(log.critic_loss).all() and np.isfinite(log.actor_loss).all()
    assert list(log.updates.values) == [8, 16, 24, 32, 40] and (log.length == 25).all()
    assert "over the episode's updates" in log.critic_loss.attrs["long_name"]
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[1] for line in lines] == ["2/5", "4/5", "5/5"] and "mean10" in lines[0]


@pytest.mark.parametrize("algo", ["td3", "sunrise"])
def test_the_update_loop_fetches_its_losses_once_per_episode(algo, monkeypatch):
    """Losses stay on the agent's device through an episode's updates and come to the host in one
    transfer per episode (acting fetches its actions, as it must; that is not counted)."""
    fetches = []

    def counted(attr):
        real = getattr(torch.Tensor, attr)

        def fetch(tensor, *args, **kwargs):
            fetches.append(attr)
            return real(tensor, *args, **kwargs)
        return fetch

    for attr in ("item", "__float__", "tolist"):
        monkeypatch.setattr(torch.Tensor, attr, counted(attr))
    log = train.run(*build(algo), **RUN, progress=False)
    monkeypatch.undo()
    assert fetches == ["tolist"] * RUN["episodes"]
    assert np.isfinite(log.critic_loss).all() and np.isfinite(log.actor_loss).all()


def test_no_update_before_the_replay_holds_a_batch():
    log = train.run(*build(), **{**RUN, "batch_size": 40}, progress=False)  # 25 steps per episode
    assert np.isnan(log.critic_loss[0]) and np.isfinite(log.critic_loss[1:]).all()
    assert list(log.updates.values) == [0, 8, 16, 24, 32]


def test_same_seed_same_run_and_warmup_is_seeded():
    logs = [train.run(*build(), **RUN, progress=False) for _ in range(2)]
    same_log(*logs)
    other = train.run(*build(), **{**RUN, "seed": 4}, progress=False)
    assert not np.array_equal(other["return"][:2], logs[0]["return"][:2])


def test_resume_equals_uninterrupted(tmp_path):
    env, agent = build()
    full = train.run(env, agent, **RUN, progress=False)
    ckpt = tmp_path / "ckpt" / "seed3.pt"
    train.run(*build(), **{**RUN, "episodes": 3}, checkpoint=ckpt, checkpoint_every=1, progress=False)
    env2, agent2 = build()  # a fresh process would build fresh objects
    resumed = train.run(env2, agent2, **RUN, checkpoint=ckpt, checkpoint_every=1, progress=False)
    same_log(full, resumed)
    assert_same(params(agent), params(agent2))
    again = train.run(*build(), **RUN, checkpoint=ckpt, progress=False)  # finished: nothing to do
    same_log(full, again)
    assert not list(ckpt.parent.glob(".*tmp"))


CHILD = """
import sys; sys.path.insert(0, {tests!r})
from test_train import build, RUN
from hypember import train
env, agent = build()
train.run(env, agent, **{{**RUN, "episodes": 12, "updates_per_episode": 60}}, checkpoint={ckpt!r},
          checkpoint_every=1, progress=False)
"""


def test_killed_run_resumes_bit_identical(tmp_path):
    run = {**RUN, "episodes": 12, "updates_per_episode": 60}
    ckpt = tmp_path / "seed3.pt"
    child = subprocess.Popen([sys.executable, "-c", CHILD.format(tests=str(ROOT / "tests"), ckpt=str(ckpt))],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not ckpt.exists() and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(0.05)  # land the kill somewhere inside a later episode
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    assert ckpt.exists(), child.stderr.read().decode()
    done = torch.load(ckpt, weights_only=False)["episode"]
    assert 0 < done < run["episodes"], "the kill must interrupt the run"

    env, agent = build()
    resumed = train.run(env, agent, **run, checkpoint=ckpt, progress=False)
    env_full, agent_full = build()
    full = train.run(env_full, agent_full, **run, progress=False)
    same_log(full, resumed)
    assert_same(params(agent_full), params(agent))


def test_checkpoint_of_another_run_is_refused(tmp_path):
    ckpt = tmp_path / "seed3.pt"
    train.run(*build(), **{**RUN, "episodes": 3}, checkpoint=ckpt, progress=False)
    with pytest.raises(train.CheckpointError, match=r"seed3\.pt.*batch_size.*delete"):
        train.run(*build(), **{**RUN, "batch_size": 8}, checkpoint=ckpt, progress=False)
    with pytest.raises(train.CheckpointError, match=r"seed3\.pt.*delete"):
        train.run(*build(critic_lr=1e-3), **RUN, checkpoint=ckpt, progress=False)
    with pytest.raises(train.CheckpointError, match=r"seed3\.pt.*agent"):
        train.run(*build("hyperl", actor={"type": "hyper", "trunk": [8], "blocks": 0, "generated": [8]},
                         critic={"type": "hyper", "trunk": [8], "blocks": 0, "generated": [8]}),
                  **RUN, checkpoint=ckpt, progress=False)
    with pytest.raises(train.CheckpointError, match=r"seed3\.pt.*env"):
        train.run(*build(max_steps=30), **RUN, checkpoint=ckpt, progress=False)
    with pytest.raises(train.CheckpointError, match=r"seed3\.pt.*more than"):
        train.run(*build(), **{**RUN, "episodes": 2}, checkpoint=ckpt, progress=False)


def test_corrupt_checkpoint_is_named(tmp_path):
    ckpt = tmp_path / "seed3.pt"
    ckpt.write_bytes(b"\x00garbage")
    with pytest.raises(train.CheckpointError, match=r"seed3\.pt: unreadable.*delete"):
        train.run(*build(), **RUN, checkpoint=ckpt, progress=False)


def test_save_and_load_agent(tmp_path):
    env, agent = build("sunrise", ensemble_size=2)
    train.run(env, agent, **{**RUN, "episodes": 3}, progress=False)
    path = agents.save(agent, tmp_path / "train" / "seed3.pt")
    loaded = agents.load(path, env.observation_space, env.action_space, device="cpu", precision="fp32",
                         threads=1)
    assert loaded.name == "sunrise" and loaded.hparams["ensemble_size"] == 2
    obs = env.reset(seed=0)[0][None]
    np.testing.assert_array_equal(loaded.act(obs, mode="ua", lam=0.25), agent.act(obs, mode="ua", lam=0.25))
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        agents.load(tmp_path / "missing.pt", env.observation_space, env.action_space)
