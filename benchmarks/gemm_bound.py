"""The Amdahl bound of an agent update, unprofiled: its matrix products replayed alone.

    python benchmarks/gemm_bound.py [--agents td3,...] [--scales quick] [--out FILE]

profile_update.py splits a *profiled* update, and the profiler's fixed cost per operator inflates
the many small ones, so its bound (profiled time over the products' profiled time) errs high.
Here nothing is profiled: one update runs under a dispatch mode that records every matrix
product it calls (mm, bmm, addmm, baddbmm, forward and backward, after autocast's casts) with its
very operands (same shapes, strides and dtypes); then, in one process and interleaved round by
round, the whole update and the replay of its products alone are timed (CPU time, one thread,
best round of each). The bound, update time over products time, is the speed-up of an update
whose every other operator (elementwise work, casts, reductions, autograd, the optimiser) cost
nothing while the products ran as they do. Products that the networks compute elementwise (a
critic's one-column output layer, a generated layer's per-sample matrix-vector products) count as
other work, so the bound is, if anything, too high. Beside it: the products' own rate, against a
1024^3 GEMM timed in the same run, and for bf16 the most it could gain over fp32 (the fp32
update's time over the bf16 products' time). Batch 256, KS dimensions, the scale's networks (as
bench_agents.py). Writes a markdown table (default benchmarks/results/gemm_bound.md).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import torch
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import FlopCounterMode

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_agents import gemm_gflops, make_batch  # noqa: E402
from profile_update import header, make_agent  # noqa: E402
from results_table import Table  # noqa: E402

from hypember import agents  # noqa: E402

aten = torch.ops.aten
PRODUCTS = (aten.mm, aten.bmm, aten.addmm, aten.baddbmm)


class RecordProducts(TorchDispatchMode):
    """Keeps (op, args, kwargs) of every matrix product dispatched while active. The operands are
    the update's own tensors, held by reference (the script checks their FLOPs against torch's
    FlopCounterMode over the next cycle): later in-place updates change their values, not
    their layout, and the time of a product does not depend on its values."""

    def __init__(self):
        super().__init__()
        self.calls = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        if func.overloadpacket in PRODUCTS:
            self.calls.append((func, args, kwargs))
        return func(*args, **kwargs)


def flops(func, args) -> int:
    """2 M K N (times the batch) of one product; the operands are the last two tensor args."""
    a, b = [x for x in args if isinstance(x, torch.Tensor)][-2:]
    return 2 * math.prod(a.shape) * b.shape[-1]


def replay(calls) -> None:
    for func, args, kwargs in calls:
        func(*args, **kwargs)


def seconds_per_call(fn, reps: int) -> float:
    started = time.process_time()
    for _ in range(reps):
        fn()
    return (time.process_time() - started) / reps


def record_cycle(agent, batch) -> tuple[list, int, int]:
    """(the products of one update cycle, its updates, their FLOPs): a cycle long enough for the
    actor step (policy_delay) and the soft update (target_delay), so that every cycle holds the
    same kinds of update. Raises if the FLOPs differ from FlopCounterMode's over the next cycle."""
    cycle = math.lcm(agent.hparams["policy_delay"], agent.hparams.get("target_delay") or 1)
    rec = RecordProducts()
    with rec:
        for _ in range(cycle):
            agent.update(batch)
    with FlopCounterMode(display=False) as counter:
        for _ in range(cycle):
            agent.update(batch)
    recorded = sum(flops(f, a) for f, a, _ in rec.calls)
    if recorded != counter.get_total_flops():
        raise RuntimeError(f"{agent.name}: the recorded products make {recorded} FLOPs, "
                           f"torch's FlopCounterMode counts {counter.get_total_flops()}")
    return rec.calls, cycle, recorded


def measure(agent, batch, rounds: int = 5, reps: int = 4) -> dict:
    """Time `agent`'s updates on `batch` and its matrix products alone (see the module's doc):
    ms per update, products' ms per update, products per update, their GFLOP/s and the bound."""
    calls, cycle, recorded = record_cycle(agent, batch)
    update_s, products_s = math.inf, math.inf
    for _ in range(rounds):  # interleaved, so a drifting machine moves both alike
        update_s = min(update_s, seconds_per_call(lambda: [agent.update(batch) for _ in range(cycle)], reps))
        products_s = min(products_s, seconds_per_call(lambda: replay(calls), reps))
    return {"update_ms": update_s / cycle * 1e3, "products_ms": products_s / cycle * 1e3,
            "calls": len(calls) / cycle, "gflops": recorded / products_s / 1e9,
            "bound": update_s / products_s}


def bound(scale: str, name: str, precision: str, rounds: int, reps: int) -> dict:
    agent = make_agent(scale, name, precision)
    batch = make_batch(256)
    for _ in range(4):
        agent.update(batch)
    return measure(agent, batch, rounds, reps)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--agents", default=",".join(agents.NAMES))
    ap.add_argument("--scales", default="quick")
    ap.add_argument("--precisions", default="fp32,bf16")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--reps", type=int, default=4, help="update cycles per timed round at quick "
                    "size (1 at paper size, whose updates take up to seconds)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/gemm_bound.md")
    args = ap.parse_args(argv)
    peak, machine = header("gemm_bound.py", argv)
    table = Table(["scale", "agent", "precision", "ms / update", "its matrix products alone, ms (calls)",
                   "products' share", "their GFLOP/s (of the GEMM rate)", "bound: update / products",
                   "bf16's bound over fp32: fp32 update / bf16 products"], preamble=[machine, ""])
    for scale in args.scales.split(","):
        for name in args.agents.split(","):
            fp32_ms = None
            for precision in args.precisions.split(","):
                r = bound(scale, name, precision, args.rounds, args.reps if scale == "quick" else 1)
                fp32_ms = r["update_ms"] if precision == "fp32" else fp32_ms
                over_fp32 = (f"{fp32_ms / r['products_ms']:.2f}x"
                             if precision == "bf16" and fp32_ms is not None else "")
                table.add(scale, name, precision, f"{r['update_ms']:.1f}",
                          f"{r['products_ms']:.1f} ({r['calls']:.0f})", f"{1 / r['bound']:.0%}",
                          f"{r['gflops']:.0f} ({r['gflops'] / peak[precision]:.2f})", f"{r['bound']:.2f}x",
                          over_fp32)
    table.write(args.out, closing=["", f"1024^3 GEMM at the end: {gemm_gflops(1):.0f} GFLOP/s fp32 (a "
                                       "large change from the start means the machine was shared during the run)."])
    return 0


if __name__ == "__main__":
    sys.exit(main())
