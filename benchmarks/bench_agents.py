"""Agent update / action-selection benchmark (not run in CI).

    python benchmarks/bench_agents.py [--quick-only] [--threads 1] [--no-compile] [--naive] [--json out.json]

Prints the CPU (model, torch's capability, whether it has bf16 matrix units: `amx_bf16`) and the
GEMM peaks (1024^3, fp32 and bf16, measured in the same run with the same thread count). Then, for
every agent at the quick and the paper network sizes (config.yaml's algorithms, the quick scale's
overrides deep-merged in), with KS dimensions (obs 9, act 8) and batch 256:
- the GEMM FLOPs of one update (torch.utils.flop_counter, averaged over a cycle of the delays);
- updates per second in fp32 (eager: the reference) and its fraction of the fp32 GEMM peak;
- updates per second of the same update compiled (`runtime.compile: true`, torch.compile's
  inductor), its speed-up over eager (`speedup_vs_eager`) and its compile time (wall seconds of
  the first updates, beyond eager's); --no-compile skips it;
- updates per second in bf16 (`runtime.precision: bf16`, autocast), its fraction of the bf16
  GEMM peak and its speed-up over fp32 (`bf16_speedup`);
- with --naive, the fp32 speed-up over a per-member Python loop (separate modules and optimisers);
- the latency of act() for one observation.
The variants of one agent (fp32, bf16, compiled, naive) are timed in interleaved rounds and each
keeps its best round, so the ratios hold on a machine whose speed drifts during the run. It ends with the goals of issue 14 (met or not). --json writes every row and the machine.
"""
from __future__ import annotations

import argparse
import copy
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
from torch import nn
from torch.utils.flop_counter import FlopCounterMode

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hypember import agents  # noqa: E402
from hypember import config as hc  # noqa: E402
from hypember import runtime  # noqa: E402
from hypember.agents import select  # noqa: E402
from hypember.agents.sunrise import squashed_gaussian  # noqa: E402
from hypember.nets import HyperNet, PolyL0Actor  # noqa: E402

OBS_DIM, ACT_DIM = 9, 8
# CPU time of this process (user + system, all its threads) by default: on a shared machine it
# is far less disturbed by other jobs than wall time; --clock wall switches to wall time.
CLOCK = time.process_time


# ---------------------------------------------------------------------------- GEMM reference
def gemm_gflops(threads: int, dtype=torch.float32, n: int = 1024, seconds: float = 0.6) -> float:
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        a, b = torch.randn(n, n, dtype=dtype), torch.randn(n, n, dtype=dtype)
        for _ in range(3):
            a @ b
        best, end = 0.0, CLOCK() + seconds
        while CLOCK() < end:
            t = CLOCK()
            for _ in range(4):
                a @ b
            best = max(best, 4 * 2 * n ** 3 / (CLOCK() - t))
        return best / 1e9
    finally:
        torch.set_num_threads(old)


# ---------------------------------------------------------------------------- naive reference
class NaiveMLP(nn.Module):
    def __init__(self, widths):
        super().__init__()
        layers = []
        for i, (a, b) in enumerate(zip(widths[:-1], widths[1:])):
            layers.append(nn.Linear(a, b))
            if i < len(widths) - 2:
                layers.append(nn.ReLU())
        self.net = nn.Sequential(*layers)

    def forward(self, x):
        return self.net(x)


class NaiveHyper(nn.Module):
    """One hypernetwork member (HyperNet with n = 1), called on (B, ...) tensors."""

    def __init__(self, z_dim, x_dim, out_dim, spec):
        super().__init__()
        self.net = HyperNet(1, z_dim, x_dim, out_dim, spec)

    def forward(self, z, x):
        return self.net.apply_generated(self.net.generate(z), x[None, :, None, :])[0, :, 0]


def naive_actor(spec, out_dim):
    """(module, fn(module, obs, sample=False) -> raw outputs (B, out_dim))."""
    if spec["type"] == "mlp":
        return NaiveMLP([OBS_DIM, *spec["hidden"], out_dim]), lambda m, obs, sample=False: m(obs)
    if spec["type"] == "hyper":
        return NaiveHyper(OBS_DIM, OBS_DIM, out_dim, spec), lambda m, obs, sample=False: m(obs, obs)
    return PolyL0Actor(1, OBS_DIM, out_dim, spec), lambda m, obs, sample=False: m(obs, sample=sample)[0]


def naive_critic(spec):
    """(module, fn(module, obs, a) -> Q (B,))."""
    if spec["type"] == "mlp":
        return (NaiveMLP([OBS_DIM + ACT_DIM, *spec["hidden"], 1]),
                lambda m, obs, a: m(torch.cat([obs, a], -1))[:, 0])
    return (NaiveHyper(OBS_DIM, OBS_DIM + ACT_DIM, 1, spec),
            lambda m, obs, a: m(obs, torch.cat([obs, a], -1))[:, 0])


def _adam(module, lr):
    return torch.optim.Adam(module.parameters(), lr=lr, fused=True)


def _loss(kind, q, y):
    if kind == "huber":
        return nn.functional.smooth_l1_loss(q, y, reduction="none")
    return (q - y) ** 2


def _soft(target, source, tau):
    with torch.no_grad():
        for p, q in zip(target.parameters(), source.parameters()):
            p.lerp_(q, tau)


def _requires_grad(module, flag):
    for p in module.parameters():
        p.requires_grad_(flag)


class NaiveTD3:
    """TD3 with a Python loop over the twin critics (separate modules and optimisers)."""

    def __init__(self, hp):
        self.hp, self.updates = hp, 0
        self.pi, self.pi_fn = naive_actor(hp["actor"], ACT_DIM)
        self.pi_t = copy.deepcopy(self.pi)
        made = [naive_critic(hp["critic"]) for _ in range(2)]
        self.qs, self.q_fn = [m for m, _ in made], made[0][1]
        self.q_t = [copy.deepcopy(m) for m in self.qs]
        self.q_opt = [_adam(m, hp["critic_lr"]) for m in self.qs]
        self.poly = hp["actor"]["type"] == "poly"
        self.pi_opt = (torch.optim.AdamW(self.pi.parameters(), lr=hp["actor_lr"], fused=True,
                                         weight_decay=hp["actor"]["adamw_weight_decay"])
                       if self.poly else _adam(self.pi, hp["actor_lr"]))

    def update(self, b):
        hp, qf = self.hp, self.q_fn
        obs, act, rew, nobs, term = b["obs"], b["action"], b["reward"], b["next_obs"], b["terminated"]
        with torch.no_grad():
            na = torch.tanh(self.pi_fn(self.pi_t, nobs))
            if hp["target_noise"] > 0:
                noise = (hp["target_noise"] * torch.randn_like(na)).clamp(-hp["noise_clip"], hp["noise_clip"])
                na = (na + noise).clamp(-1, 1)
            tq = torch.min(qf(self.q_t[0], nobs, na), qf(self.q_t[1], nobs, na))
            y = rew + hp["gamma"] * (1 - term) * tq
        for m, opt in zip(self.qs, self.q_opt):
            loss = _loss(hp["critic_loss"], qf(m, obs, act), y).mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        self.updates += 1
        if self.updates % hp["policy_delay"] == 0:
            _requires_grad(self.qs[0], False)
            a = torch.tanh(self.pi_fn(self.pi, obs, sample=self.poly))
            loss = -qf(self.qs[0], obs, a).mean()
            if self.poly:
                loss = loss + self.pi.regularization()
            self.pi_opt.zero_grad(set_to_none=True)
            loss.backward()
            self.pi_opt.step()
            _requires_grad(self.qs[0], True)
            _soft(self.pi_t, self.pi, hp["tau"])
            for m, t in zip(self.qs, self.q_t):
                _soft(t, m, hp["tau"])


class NaiveSunrise:
    """Ensemble SAC with Python loops over the N members (and N x N for the Bellman weight)."""

    def __init__(self, hp):
        self.hp, self.updates, n = hp, 0, hp["ensemble_size"]
        made = [naive_actor(hp["actor"], 2 * ACT_DIM) for _ in range(n)]
        self.pis, self.pi_fn = [m for m, _ in made], made[0][1]
        made = [naive_critic(hp["critic"]) for _ in range(n)]
        self.qs, self.q_fn = [m for m, _ in made], made[0][1]
        self.q_t = [copy.deepcopy(m) for m in self.qs]
        self.pi_opt = [_adam(m, hp["actor_lr"]) for m in self.pis]
        self.q_opt = [_adam(m, hp["critic_lr"]) for m in self.qs]
        self.log_alpha = [torch.tensor(math.log(hp["init_alpha"]), requires_grad=True)
                          for _ in range(n)]
        self.a_opt = [torch.optim.Adam([la], lr=hp["alpha_lr"], betas=(0.5, 0.999))
                      for la in self.log_alpha]

    def _sample(self, i, obs):
        out = self.pi_fn(self.pis[i], obs)
        noise = torch.randn(obs.shape[0], ACT_DIM)
        return squashed_gaussian(out, self.hp["log_std_bounds"], noise)[:2]

    def update(self, b):
        hp, n, qf = self.hp, self.hp["ensemble_size"], self.q_fn
        obs, act, rew, nobs, term = b["obs"], b["action"], b["reward"], b["next_obs"], b["terminated"]
        ys, ws = [], []
        with torch.no_grad():
            for i in range(n):
                na, nlogp = self._sample(i, nobs)
                tq = torch.stack([qf(self.q_t[j], nobs, na) for j in range(n)])
                ws.append(select.bellman_weight(select.ensemble_std(tq), hp["bellman_temperature"]))
                ys.append(rew + hp["gamma"] * (1 - term) * (tq[i] - self.log_alpha[i].exp() * nlogp))
        for i in range(n):
            loss = (ws[i] * _loss(hp["critic_loss"], qf(self.qs[i], obs, act), ys[i])).mean()
            self.q_opt[i].zero_grad(set_to_none=True)
            loss.backward()
            self.q_opt[i].step()
        self.updates += 1
        if self.updates % hp["policy_delay"] == 0:
            for i in range(n):
                _requires_grad(self.qs[i], False)
                a, logp = self._sample(i, obs)
                loss = (self.log_alpha[i].detach().exp() * logp - qf(self.qs[i], obs, a)).mean()
                self.pi_opt[i].zero_grad(set_to_none=True)
                loss.backward()
                self.pi_opt[i].step()
                _requires_grad(self.qs[i], True)
                aloss = -(self.log_alpha[i] * (logp.detach() - ACT_DIM)).mean()
                self.a_opt[i].zero_grad(set_to_none=True)
                aloss.backward()
                self.a_opt[i].step()
        if self.updates % hp["target_delay"] == 0:
            for i in range(n):
                _soft(self.q_t[i], self.qs[i], hp["tau"])


# ---------------------------------------------------------------------------- measurement
def make_batch(b: int, seed: int = 0) -> dict:
    g = torch.Generator().manual_seed(seed)
    return {"obs": torch.randn(b, OBS_DIM, generator=g),
            "action": torch.rand(b, ACT_DIM, generator=g) * 2 - 1,
            "reward": torch.randn(b, generator=g),
            "next_obs": torch.randn(b, OBS_DIM, generator=g),
            "terminated": torch.zeros(b)}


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


# the goals of issue 14, checked on every run: (scale, agents, ratio, at least)
ENSEMBLES = [name for name in agents.NAMES if agents.is_ensemble(name)]
TD3_FAMILY = [name for name in agents.NAMES if not agents.is_ensemble(name)]
GOALS = [("quick", ENSEMBLES, "speedup_vs_eager", 1.6),
         ("quick", TD3_FAMILY, "speedup_vs_eager", 1.3),
         ("quick", ENSEMBLES, "bf16_speedup", 2.0),
         ("paper", ENSEMBLES, "bf16_speedup", 4.0),
         ("paper", ENSEMBLES, "bf16_gemm_fraction", 0.6)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick-only", action="store_true")
    ap.add_argument("--threads", type=int, default=1, help="torch threads for the agents (rules use 1)")
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--budget", type=float, default=3.0, help="seconds per variant and agent")
    ap.add_argument("--rounds", type=int, default=3,
                    help="interleaved rounds of every variant's timing; the best round counts")
    ap.add_argument("--agents", default=",".join(agents.NAMES))
    ap.add_argument("--naive", action="store_true", help="also time the per-member Python loop")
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
    g1, g2 = gemm_gflops(1), gemm_gflops(2)
    gb = {1: gemm_gflops(1, torch.bfloat16), 2: gemm_gflops(2, torch.bfloat16)}
    gemm = {1: g1, 2: g2}.get(args.threads, g2)
    gemm_bf16 = gb.get(args.threads, gb[2])
    command = " ".join(["python benchmarks/bench_agents.py", *(argv if argv is not None else sys.argv[1:])])
    print(f"`{command}`")
    print(f"CPU: {runtime.cpu_model()}; torch capability {torch.backends.cpu.get_cpu_capability()}; "
          f"bf16 matrix units: {units}")
    print(f"torch {torch.__version__}; GEMM 1024^3 float32 {g1:.0f} GFLOP/s (1 thread), {g2:.0f} "
          f"(2 threads); bfloat16 {gb[1]:.0f} (1 thread), {gb[2]:.0f} (2 threads)")
    if units == "none":
        vector = ("natively (AVX512-BF16 dot products)" if runtime.cpu_bf16_vector()
                  else "in oneDNN's AVX512 kernels" if runtime.native_bf16() else "emulated (slow)")
        print(f"no bf16 matrix units: bf16 runs on vector units here, {vector}, and the matrix-unit "
              "goals are not measured by this run")
    print(f"agents run with {args.threads} thread(s), batch {args.batch}, clock {args.clock}; "
          f"GEMM fractions are of {gemm:.0f} (fp32) and {gemm_bf16:.0f} (bf16) GFLOP/s\n")
    torch.set_num_threads(args.threads)
    batch = make_batch(args.batch)
    rows = []
    scales = ["quick"] if args.quick_only else ["quick", "paper"]
    header = (f"{'scale':6} {'agent':11} {'GFLOP/upd':>9} {'fp32 upd/s':>10} {'frac':>5} "
              f"{'compiled x':>10} {'compile s':>9} {'bf16 upd/s':>10} {'frac':>5} {'bf16 x':>6} "
              f"{'naive x':>7} {'act explore/mean/ua ms':>22}")
    print(header)
    print("-" * len(header))
    for scale in scales:
        config = hc.apply_scale(cfg, scale)
        for name in names:
            hp = {**hc.agent_hparams(config, name, seed=0, env="ks"), "device": "cpu", "threads": args.threads}

            def fresh(precision, compile=False):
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
            if args.naive:
                variants["naive"] = (NaiveSunrise if agents.is_ensemble(name) else NaiveTD3)(hp).update
            secs = {"compiled": math.nan, "naive": math.nan,
                    **time_interleaved(variants, batch, args.budget, args.rounds)}
            sec, sec_bf, sec_c, naive_sec = (secs[k] for k in ("fp32", "bf16", "compiled", "naive"))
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
                   "naive_updates_per_s": 1 / naive_sec, "speedup_vs_naive": naive_sec / sec,
                   **{f"act_{m}_ms": v * 1e3 for m, v in lat.items()}}
            rows.append(row)
            acts = "/".join(f"{row[f'act_{m}_ms']:.2f}" for m in ("explore", "mean", "ua"))
            print(f"{scale:6} {name:11} {row['gflop_per_update']:9.2f} {row['updates_per_s']:10.2f} "
                  f"{row['gemm_fraction']:5.2f} {row['speedup_vs_eager']:9.2f}x {compile_s:9.1f} "
                  f"{row['bf16_updates_per_s']:10.2f} "
                  f"{row['bf16_gemm_fraction']:5.2f} {row['bf16_speedup']:5.2f}x "
                  f"{row['speedup_vs_naive']:6.2f}x {acts:>22}", flush=True)
    paper = [r for r in rows if r["scale"] == "paper"]
    if paper:
        print_paper_estimate(hc.apply_scale(cfg, "paper"), paper)
    g1_end = gemm_gflops(1)
    print(f"\nGEMM float32 1 thread at the end: {g1_end:.0f} GFLOP/s (start {g1:.0f}); a large "
          f"difference means the machine was shared during the run.")
    print("\ngoals (issue 14" + ("" if units != "none" else "; not measurable without matrix units")
          + "):")
    for scale, who, key, least in GOALS:
        for row in rows:
            if row["scale"] == scale and row["agent"] in who:
                verdict = ("not measured" if math.isnan(row[key])
                           else "met" if row[key] >= least else "not met")
                print(f"  {scale:6} {row['agent']:9} {key} {row[key]:.2f} (at least {least}): {verdict}")
    if args.json:
        args.json.write_text(json.dumps({
            "cpu_model": runtime.cpu_model(), "cpu_capability": str(torch.backends.cpu.get_cpu_capability()),
            "cpu_matrix_units": units, "torch_version": torch.__version__,
            "gemm_gflops": {"1": g1, "2": g2, "bf16_1": gb[1], "bf16_2": gb[2], "1_end": g1_end},
            "command": command, "threads": args.threads, "batch": args.batch, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
