"""The measuring tools behind docs/speed.md's bounds: what they count must be the real thing."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import gemm_bound  # noqa: E402
from bench_agents import make_batch  # noqa: E402


@pytest.mark.parametrize("name", ["td3", "hyperl", "polyl0_td3", "sunrise", "hypember"])
def test_the_bound_replays_every_matrix_product_of_an_update(name):
    # record_cycle raises unless the recorded products' FLOPs equal FlopCounterMode's count of the
    # same kind of updates (forward and backward): a product the recorder missed, or one it took
    # twice, would make the bound too high or too low
    agent = gemm_bound.make_agent("smoke", name, "fp32")
    batch = make_batch(64)
    agent.update(batch)
    calls, cycle, flops = gemm_bound.record_cycle(agent, batch)
    assert cycle >= 1 and flops > 0
    kinds = {func.overloadpacket for func, _, _ in calls}
    assert kinds <= set(gemm_bound.PRODUCTS) and len(calls) >= 4 * cycle  # forward and backward
    gemm_bound.replay(calls)  # the recorded operands still make valid calls
