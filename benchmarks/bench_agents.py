"""Agent update / action-selection benchmark (not run in CI).

    python benchmarks/bench_agents.py [--quick-only] [--threads 1] [--no-compile] [--json out.json]

Prints the machine (CPU model, torch's capability, whether it has bf16 matrix units: `amx_bf16`)
and the GEMM rates (1024^3, fp32 and bf16, measured in the same run with the same thread count).
Then, for every agent at the quick and the paper network sizes (config.yaml's algorithms, the
quick scale's overrides deep-merged in), with KS dimensions (obs 9, act 8) and batch 256:
- the GEMM FLOPs of one update (torch.utils.flop_counter, averaged over a cycle of the delays);
- updates per second in fp32 (eager: the reference) and its fraction of the fp32 GEMM rate;
- updates per second of the same update compiled (`runtime.compile: true`, torch.compile's
  inductor), its speed-up over eager (`speedup_vs_eager`) and its compile time (wall seconds of
  the first updates, beyond eager's); --no-compile skips it;
- updates per second in bf16 (`runtime.precision: bf16`, autocast), its fraction of the bf16
  GEMM rate and its speed-up over fp32 (`bf16_speedup`);
- the latency of act() for one observation.
The variants of one agent (fp32, bf16, compiled) are timed in interleaved rounds and each keeps
its best round, so the ratios hold on a machine whose speed drifts during the run. With the paper
sizes it ends with the paper scale's CPU hours of training from these rates. --json writes every
row and the machine.
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
import yaml
from common import ACT_DIM, OBS_DIM, command, gemm_gflops, machine, make_batch
from torch.utils.flop_counter import FlopCounterMode

from hypember import agents, runtime
from hypember import config as hc

ROOT = Path(__file__).resolve().parents[1]
# CPU time of this process (user + system, all its threads) by default: on a shared machine it
# is far less disturbed by other jobs than wall time; --clock wall switches to wall time.
CLOCK = time.process_time


# ---------------------------------------------------------------------------- measurement
def time_updates(update, batch, budget: float, min_reps: int = 2, warm: bool = True) -> float:
    """Seconds per update: best of repeated timings of an even number of updates."""
    if warm:
        update(batch)
        update(batch)
    t = CLOCK()
    update(batch)
    update(batch)
    per = (CLOCK() - t) / 2
    k = max(2, 2 * int(budget / max(per, 1e-6) / 6))
    best = per
    for _ in range(min_reps if per < 0.5 else 1):
        t = CLOCK()
        for _ in range(k):
            update(batch)
        best = min(best, (CLOCK() - t) / k)
    return best


def time_interleaved(updates: dict, batch, budget: float, rounds: int) -> dict:
    """Seconds per update of each variant, the best of `rounds` rounds that time every variant in
    turn (budget / rounds each): a slowdown of a shared machine then spoils one round of one
    variant, not a ratio."""
    best = dict.fromkeys(updates, math.inf)
    for r in range(rounds):
        for key, update in updates.items():
            best[key] = min(best[key], time_updates(update, batch, budget / rounds, warm=r == 0))
    return best


def compile_seconds(agent, batch, eager_sec: float, delay: int) -> float:
    """Wall time of the compiled agent's first two delay cycles (each branch compiles once) less as
    many eager updates."""
    cycle = 2 * delay
    t = time.perf_counter()
    for _ in range(cycle):
        agent.update(batch)
    return time.perf_counter() - t - cycle * eager_sec


def count_flops(update, batch, delay: int) -> float:
    fc = FlopCounterMode(display=False)
    with fc:
        for _ in range(delay):
            update(batch)
    return fc.get_total_flops() / delay


def act_latency(agent, mode: str, lam: float | None = None, n: int = 100) -> float:
    obs = np.random.default_rng(0).normal(size=OBS_DIM).astype(np.float32)
    for _ in range(10):
        agent.act(obs, mode=mode, lam=lam)
    times = []
    for _ in range(n):
        t = CLOCK()
        agent.act(obs, mode=mode, lam=lam)
        times.append(CLOCK() - t)
    return statistics.median(times)


def print_paper_estimate(config, rows) -> None:
    """CPU hours of the paper scale's training from these rates: its updates, plus one explore
    act() per environment step (fp32 latency for both precisions; the env steps themselves are
    under 1 % at paper size and left out)."""
    training, seeds = config["training"], len(config["training"]["seeds"])
    steps = {e: config["envs"][e]["kwargs"]["max_steps"] for e in config["envs"]}
    updates = sum(training["episodes"][e] * training["updates_per_episode"][e] for e in steps) * seeds
    acts = sum(training["episodes"][e] * steps[e] for e in steps) * seeds
    total = {"fp32": 0.0, "bf16": 0.0}
    parts = []
    for r in rows:
        act_s = acts * r["act_explore_ms"] / 1e3
        hours = {p: (updates / r[k] + act_s) / 3600
                 for p, k in (("fp32", "updates_per_s"), ("bf16", "bf16_updates_per_s"))}
        for p in total:
            total[p] += hours[p]
        parts.append(f"{r['agent']} {hours['fp32']:,.0f} / {hours['bf16']:,.0f}")
    print(f"\npaper scale, CPU hours of training (fp32 / bf16; {updates:,} updates and {acts:,} "
          f"explore steps per agent): " + ", ".join(parts)
          + f"; in all {total['fp32']:,.0f} / {total['bf16']:,.0f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick-only", action="store_true")
    ap.add_argument("--threads", type=int, default=1, help="torch threads for the agents (rules use 1)")
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--budget", type=float, default=3.0, help="seconds per variant and agent")
    ap.add_argument("--rounds", type=int, default=3,
                    help="interleaved rounds of every variant's timing; the best round counts")
    ap.add_argument("--agents", default=",".join(agents.NAMES))
    ap.add_argument("--no-compile", action="store_true", help="skip the compiled update")
    ap.add_argument("--clock", choices=["cpu", "wall"], default="cpu",
                    help="cpu: process CPU time (robust on a shared machine); wall: wall time")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    obs_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
    act_space = gym.spaces.Box(-1.0, 1.0, (ACT_DIM,), np.float32)
    names = args.agents.split(",")

    units = runtime.cpu_matrix_units()
    g1, g2 = gemm_gflops(1, clock=CLOCK), gemm_gflops(2, clock=CLOCK)
    gb = {1: gemm_gflops(1, torch.bfloat16, clock=CLOCK), 2: gemm_gflops(2, torch.bfloat16, clock=CLOCK)}
    gemm = {1: g1, 2: g2}.get(args.threads, g2)
    gemm_bf16 = gb.get(args.threads, gb[2])
    cmd = command("bench_agents.py", argv)
    print(f"`{cmd}`")
    print(machine())
    print(f"GEMM 1024^3 float32 {g1:.0f} GFLOP/s (1 thread), {g2:.0f} (2 threads); bfloat16 "
          f"{gb[1]:.0f} (1 thread), {gb[2]:.0f} (2 threads)")
    print(f"agents run with {args.threads} thread(s), batch {args.batch}, clock {args.clock}; "
          f"GEMM fractions are of {gemm:.0f} (fp32) and {gemm_bf16:.0f} (bf16) GFLOP/s\n")
    torch.set_num_threads(args.threads)
    runtime.tune_allocator()  # as the pipeline's jobs do
    batch = make_batch(args.batch)
    rows = []
    scales = ["quick"] if args.quick_only else ["quick", "paper"]
    header = (f"{'scale':6} {'agent':11} {'GFLOP/upd':>9} {'fp32 upd/s':>10} {'frac':>5} "
              f"{'compiled x':>10} {'compile s':>9} {'bf16 upd/s':>10} {'frac':>5} {'bf16 x':>6} "
              f"{'act explore/mean/ua ms':>22}")
    print(header)
    print("-" * len(header))
    for scale in scales:
        config = hc.apply_scale(cfg, scale)
        for name in names:
            hp = {**hc.agent_hparams(config, name, seed=0, env="ks"), "device": "cpu", "threads": args.threads}

            def fresh(precision, compile=False, name=name, hp=hp):
                return agents.make(name, obs_space, act_space,
                                   **{**hp, "precision": precision, "compile": compile})

            agent = fresh("fp32")
            delay = math.lcm(hp["policy_delay"], hp.get("target_delay", 1))  # one full schedule cycle
            flops = count_flops(agent.update, batch, delay)
            variants = {"fp32": agent.update, "bf16": fresh("bf16").update}
            compile_s = math.nan
            if not args.no_compile:
                compiled = fresh("fp32", compile=True)
                compile_s = compile_seconds(compiled, batch, time_updates(agent.update, batch, 0.0,
                                                                          min_reps=1), delay)
                variants["compiled"] = compiled.update
            secs = {"compiled": math.nan, **time_interleaved(variants, batch, args.budget, args.rounds)}
            sec, sec_bf, sec_c = (secs[k] for k in ("fp32", "bf16", "compiled"))
            lat = {m: act_latency(agent, m) for m in ("explore", "mean")}
            lat["ua"] = (act_latency(agent, "ua", config["robustness"]["headline_lambda"])
                         if agent.ensemble else math.nan)
            row = {"scale": scale, "agent": name, "gflop_per_update": flops / 1e9,
                   "updates_per_s": 1 / sec, "gemm_fraction": flops / sec / 1e9 / gemm,
                   "compiled_updates_per_s": 1 / sec_c, "speedup_vs_eager": sec / sec_c,
                   "compile_s": compile_s,
                   "bf16_updates_per_s": 1 / sec_bf,
                   "bf16_gemm_fraction": flops / sec_bf / 1e9 / gemm_bf16,
                   "bf16_speedup": sec / sec_bf,
                   **{f"act_{m}_ms": v * 1e3 for m, v in lat.items()}}
            rows.append(row)
            acts = "/".join(f"{row[f'act_{m}_ms']:.2f}" for m in ("explore", "mean", "ua"))
            print(f"{scale:6} {name:11} {row['gflop_per_update']:9.2f} {row['updates_per_s']:10.2f} "
                  f"{row['gemm_fraction']:5.2f} {row['speedup_vs_eager']:9.2f}x {compile_s:9.1f} "
                  f"{row['bf16_updates_per_s']:10.2f} "
                  f"{row['bf16_gemm_fraction']:5.2f} {row['bf16_speedup']:5.2f}x "
                  f"{acts:>22}", flush=True)
    paper = [r for r in rows if r["scale"] == "paper"]
    if paper:
        print_paper_estimate(hc.apply_scale(cfg, "paper"), paper)
    g1_end = gemm_gflops(1, clock=CLOCK)
    print(f"\nGEMM float32 1 thread at the end: {g1_end:.0f} GFLOP/s (start {g1:.0f}); a large "
          f"difference means the machine was shared during the run.")
    if args.json:
        args.json.write_text(json.dumps({
            "cpu_model": runtime.cpu_model(), "cpu_capability": str(torch.backends.cpu.get_cpu_capability()),
            "cpu_matrix_units": units, "torch_version": torch.__version__,
            "gemm_gflops": {"1": g1, "2": g2, "bf16_1": gb[1], "bf16_2": gb[2], "1_end": g1_end},
            "command": cmd, "threads": args.threads, "batch": args.batch, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
