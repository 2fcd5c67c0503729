"""Replay buffer: preallocation, ring order, terminated vs truncated, resumable sampling."""
from __future__ import annotations

import io

import numpy as np
import pytest
import torch

from hypember.replay import FIELDS, ReplayBuffer


def fill(buf, n, start=0):
    for i in range(start, start + n):
        buf.add(np.full(3, i), np.full(2, -i), float(i), np.full(3, i + 1), i % 7 == 0, i % 5 == 0)


def test_add_single_and_sample_types():
    buf = ReplayBuffer(10, 3, 2, seed=0)
    assert len(buf) == 0 and buf.obs.shape == (10, 3)
    fill(buf, 4)
    assert len(buf) == 4
    s = buf.sample(16)
    assert set(s) == set(FIELDS)
    assert s["obs"].shape == (16, 3) and s["action"].shape == (16, 2) and s["reward"].shape == (16,)
    assert all(v.dtype == torch.float32 for v in s.values())
    assert s["obs"].max() <= 3
    # each sampled row is a consistent transition
    torch.testing.assert_close(s["next_obs"], s["obs"] + 1)
    torch.testing.assert_close(s["reward"], s["obs"][:, 0])


def test_terminated_and_truncated_are_kept_apart():
    buf = ReplayBuffer(100, 3, 2, seed=0)
    fill(buf, 40)
    assert np.array_equal(buf.terminated[:40], (np.arange(40) % 7 == 0).astype(np.float32))
    assert np.array_equal(buf.truncated[:40], (np.arange(40) % 5 == 0).astype(np.float32))
    s = buf.sample(500)
    i = s["obs"][:, 0].long().numpy()
    assert np.array_equal(s["terminated"].numpy(), (i % 7 == 0).astype(np.float32))
    assert np.array_equal(s["truncated"].numpy(), (i % 5 == 0).astype(np.float32))


def test_ring_buffer_wraps_and_batches():
    buf = ReplayBuffer(5, 3, 2, seed=0)
    fill(buf, 7)
    assert len(buf) == 5 and buf.ptr == 2
    assert sorted(buf.reward.tolist()) == [2, 3, 4, 5, 6]
    n = 8
    buf.add(np.zeros((n, 3)), np.zeros((n, 2)), np.arange(n), np.zeros((n, 3)),
            np.zeros(n, bool), np.ones(n, bool))
    assert len(buf) == 5 and sorted(buf.reward.tolist()) == [3, 4, 5, 6, 7]


def test_state_dict_resumes_the_same_batches():
    buf = ReplayBuffer(50, 3, 2, seed=7)
    fill(buf, 30)
    buf.sample(8)
    stream = io.BytesIO()
    torch.save(buf.state_dict(), stream)
    stream.seek(0)
    other = ReplayBuffer(50, 3, 2, seed=123)
    other.load_state_dict(torch.load(stream, weights_only=False))
    for _ in range(3):
        a, b = buf.sample(8), other.sample(8)
        for k in FIELDS:
            assert torch.equal(a[k], b[k])
    fill(buf, 5, 30)
    fill(other, 5, 30)
    assert torch.equal(buf.sample(8)["obs"], other.sample(8)["obs"])


def test_bad_input():
    buf = ReplayBuffer(10, 3, 2, seed=0)
    with pytest.raises(ValueError, match="empty"):
        buf.sample(4)
    with pytest.raises(ValueError, match=r"obs must have shape \(3,\)"):
        buf.add(np.zeros(4), np.zeros(2), 0.0, np.zeros(3), False, False)
    with pytest.raises(ValueError, match="action"):
        buf.add(np.zeros(3), np.zeros(3), 0.0, np.zeros(3), False, False)
    with pytest.raises(ValueError, match="batch size"):
        buf.add(np.zeros((2, 3)), np.zeros((2, 2)), np.zeros(3), np.zeros((2, 3)),
                np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, 3, 2)
    with pytest.raises(ValueError, match="obs_dim is 3"):
        ReplayBuffer(10, 4, 2).load_state_dict(buf.state_dict())
