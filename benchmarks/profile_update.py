"""Where one agent update's time goes, by kind of operator (torch.profiler; not run in CI).

    python benchmarks/profile_update.py [--agents sunrise,hypember] [--updates 8] [--out FILE]

For the ensembles at the quick and paper sizes, in fp32 and bf16, one thread, batch 256 and KS
dimensions (the shapes of bench_agents.py): the self CPU time of the profiled updates split into
matrix products (bmm, baddbmm, mm, addmm), dtype casts and copies (copy_, _to_copy), the optimiser
steps and soft updates (fused Adam, lerp), and the remaining elementwise and reduction operators.
Beside the split: the matrix products' own rate (their FLOPs over their self time, against a
1024^3 GEMM timed in the same run) and the Amdahl bound on any faster implementation of the same
update, profiled time over the matrix products' time: the speed-up if everything else cost
nothing and the products ran as they do (they run near the GEMM rate, so they cannot run much
faster in that precision). The profiler's fixed cost per operator inflates the many small ones,
so that bound errs high: benchmarks/gemm_bound.py measures it unprofiled. Writes a markdown table
(default benchmarks/results/profile_update.md).
"""
from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import torch
from torch.profiler import ProfilerActivity, profile

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_agents import ACT_DIM, OBS_DIM, gemm_gflops, make_batch  # noqa: E402
from results_table import Table  # noqa: E402

from hypember import agents, runtime  # noqa: E402
from hypember import config as hc  # noqa: E402

KINDS = {
    "matrix products": ("aten::bmm", "aten::baddbmm", "aten::mm", "aten::addmm"),
    "casts and copies": ("aten::copy_", "aten::_to_copy"),
    "optimiser and soft update": ("aten::_fused_adam_", "aten::_fused_adamw_", "aten::lerp_",
                                  "aten::_foreach_lerp_"),
}


def kind_of(op: str) -> str:
    for kind, ops in KINDS.items():
        if op in ops:
            return kind
    return "elementwise and other"


def make_agent(scale: str, name: str, precision: str):
    """Agent `name` with the scale's hyperparameters on the CPU, one thread, KS dimensions."""
    import gymnasium as gym
    import numpy as np

    config = hc.load(ROOT / "config.yaml", scale=scale)
    hp = {**hc.agent_hparams(config, name, seed=0, env="ks"), "device": "cpu", "threads": 1,
          "precision": precision}
    return agents.make(name, gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32),
                       gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32), **hp)


def split(scale: str, name: str, precision: str, updates: int) -> tuple[dict, float, float]:
    """(share of the profiled time per kind, seconds per update, matrix products' GFLOP/s)."""
    agent = make_agent(scale, name, precision)
    batch = make_batch(256)
    for _ in range(4):
        agent.update(batch)
    with profile(activities=[ProfilerActivity.CPU], with_flops=True) as prof:
        for _ in range(updates):
            agent.update(batch)
    seconds, flops = defaultdict(float), 0.0
    for event in prof.key_averages():
        if event.key.startswith("aten::"):
            seconds[kind_of(event.key)] += event.self_cpu_time_total / 1e6
            if kind_of(event.key) == "matrix products":
                flops += event.flops
    total = sum(seconds.values())
    rate = flops / seconds["matrix products"] / 1e9
    return {k: v / total for k, v in seconds.items()}, total / updates, rate


def header(script: str, argv) -> tuple[dict, str]:
    """One thread for torch; the 1024^3 GEMM rates {precision: GFLOP/s} and a results file's
    first line: the machine, torch, the rates and the command that wrote it."""
    torch.set_num_threads(1)
    peak = {"fp32": gemm_gflops(1), "bf16": gemm_gflops(1, torch.bfloat16)}
    command = " ".join([f"python benchmarks/{script}", *(argv if argv is not None else sys.argv[1:])])
    return peak, (f"CPU {runtime.cpu_model()}, torch {torch.__version__}, capability "
                  f"{torch.backends.cpu.get_cpu_capability()}, bf16 matrix units: "
                  f"{runtime.cpu_matrix_units()}; one thread, batch 256; 1024^3 GEMM {peak['fp32']:.0f} "
                  f"GFLOP/s fp32, {peak['bf16']:.0f} bf16 at the start; `{command}`.")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--agents", default="sunrise,hypember")
    ap.add_argument("--scales", default="quick,paper")
    ap.add_argument("--updates", type=int, default=8)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/profile_update.md")
    args = ap.parse_args(argv)
    kinds = [*KINDS, "elementwise and other"]
    peak, machine = header("profile_update.py", argv)
    table = Table(["scale", "agent", "precision", "ms / update (profiled ops)", *kinds,
                   "matrix products' GFLOP/s (of the GEMM rate)", "bound: time / matrix products' time"],
                  preamble=[machine, ""])
    for scale in args.scales.split(","):
        for name in args.agents.split(","):
            for precision in ("fp32", "bf16"):
                shares, per, rate = split(scale, name, precision,
                                          args.updates if scale == "quick" else 2)
                table.add(scale, name, precision, f"{per * 1e3:.0f}",
                          *(f"{shares.get(k, 0.0):.0%}" for k in kinds),
                          f"{rate:.0f} ({rate / peak[precision]:.2f})",
                          f"{1 / shares['matrix products']:.2f}x")
    table.write(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
