"""The measuring tools behind docs/speed.md's bounds: what they count must be the real thing."""
import sys
import warnings
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import gemm_bound  # noqa: E402
from bench_agents import make_batch  # noqa: E402


def _signature(calls):
    return [(func, tuple(tuple(a.shape) for a in args if hasattr(a, "shape"))) for func, args, _ in calls]


@pytest.mark.parametrize("precision", ["fp32", "bf16"])
@pytest.mark.parametrize("name", ["td3", "hyperl", "polyl0_td3", "sunrise", "hypember"])
def test_the_bound_replays_every_matrix_product_of_an_update(name, precision):
    # record_cycle raises unless the recorded products' FLOPs equal FlopCounterMode's count of the
    # next cycle (forward and backward, after autocast's casts): a product the recorder missed, or
    # one it took twice, would make the bound too high or too low
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # bf16 on a CPU without bf16 kernels warns
        agent = gemm_bound.make_agent("smoke", name, precision)
    batch = make_batch(64)
    agent.update(batch)
    calls, cycle, flops = gemm_bound.record_cycle(agent, batch)
    again, _, flops_again = gemm_bound.record_cycle(agent, batch)
    assert flops > 0 and flops_again == flops
    assert _signature(again) == _signature(calls)  # every cycle holds the same products
    assert {func.overloadpacket for func, _, _ in calls} <= set(gemm_bound.PRODUCTS)
    gemm_bound.replay(calls)  # the recorded operands still make valid calls
