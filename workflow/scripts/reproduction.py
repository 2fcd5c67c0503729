"""The numbers of REPRODUCTION.md, from a scale's cubes (nothing is trained or read from elsewhere).

    python workflow/scripts/reproduction.py [--scale quick] > /tmp/numbers.md

Prints markdown: the training reward (Tables 1 and 3), the evaluation return at 0 % noise against
zero action on the same evaluation episodes (and the gyre's success rate), the robustness at every
level, and one line per claim of the paper. Intervals are 95 % bootstrap intervals of the mean
over seeds (scipy; with 3 seeds they are wide and say so).
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import xarray as xr
from scipy.stats import bootstrap

from hypember import config as hc
from hypember.envs import make_vec
from hypember.evaluate import sweep
from hypember.figures import ENV_LABELS, in_order, label, training_reward

TABLE_ORDER = ("hyperl", "hypember", "sunrise", "polyl0_td3", "td3")  # the paper's tables
SCENARIOS = ("measurement", "misspecification", "combined")


def ordered(ds: xr.Dataset) -> xr.Dataset:
    """The paper's order of agents, environments and scenarios (a user's own agent last)."""
    out = ds.sel(algo=in_order(ds["algo"].values, TABLE_ORDER), env=in_order(ds["env"].values, ENV_LABELS))
    if "scenario" in out.dims:
        out = out.sel(scenario=in_order(out["scenario"].values, SCENARIOS))
    return out


def ci(per_seed: np.ndarray) -> tuple[float, float, float]:
    """Mean over seeds and its 95 % bootstrap interval."""
    per_seed = np.asarray(per_seed, dtype=float)
    if per_seed.size < 2 or np.ptp(per_seed) == 0:
        return per_seed.mean(), per_seed.mean(), per_seed.mean()
    res = bootstrap((per_seed,), np.mean, confidence_level=0.95, n_resamples=9999,
                    method="percentile", random_state=0)
    return per_seed.mean(), res.confidence_interval.low, res.confidence_interval.high


def fmt(per_seed) -> str:
    m, lo, hi = ci(per_seed)
    return f"{m:.1f} [{lo:.1f}, {hi:.1f}]"


class ZeroAction:
    """The do-nothing baseline, evaluated like an agent."""
    ensemble = False

    def __init__(self, act_dim: int):
        self.act_dim = act_dim

    def act(self, obs, mode="mean", lam=0.0):
        return np.zeros((len(obs), self.act_dim), dtype=np.float32)


def zero_action(config: dict, env: str) -> xr.Dataset:
    job = hc.sweep_job(config, env, "td3", 0, "measurement")
    act_dim = make_vec(env, 1, **job["env_kwargs"]).single_action_space.shape[0]
    return sweep(ZeroAction(act_dim), env, job["env_kwargs"], scenario="measurement", levels=[0.0],
                 selections=["mean"], episodes=job["episodes"], seed=job["eval_seed"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="quick")
    scale = parser.parse_args().scale
    os.chdir(hc.project_root())
    config = hc.load(scale=scale)
    headline = hc.ua_name(config["robustness"]["headline_lambda"])
    cubes = f"results/{scale}/cubes"
    train = ordered(xr.open_dataset(f"{cubes}/training.nc"))
    rob = ordered(xr.open_dataset(f"{cubes}/robustness.nc"))
    print(f"Scale `{scale}`, cubes of git {rob.attrs.get('git_commit', '?')}; "
          f"{train.sizes['seed']} seeds; 95 % bootstrap intervals over seeds.\n")

    for env in train["env"].values:
        r = train["return"].sel(env=env).dropna("episode", how="all")  # the envs' lengths differ
        per_seed, last = training_reward(r, config["report"]["training_reward_last"])
        ev = rob.sel(env=env, scenario=rob["scenario"].values[0], level=0.0)
        zero = zero_action(config, env)["return"].values.mean()
        print(f"### {env}: training reward (last {last} of {r.sizes['episode']} episodes) and "
              f"evaluation at 0 % noise (full episodes; zero action earns {zero:.1f} on them)\n")
        head = "| agent | training reward | eval return (selection) |"
        if env == "gyre":
            head += " success rate | seeds beating zero |"
        else:
            head += " seeds beating zero |"
        print(head + "\n|" + "---|" * (head.count("|") - 1))
        for algo in train["algo"].values:
            sel = hc.headline_selection(config, algo)
            ret = ev["return"].sel(algo=algo, selection=sel).mean("episode").values
            row = f"| {label(algo)} | {fmt(per_seed.sel(algo=algo).values)} | {fmt(ret)} ({sel}) |"
            if env == "gyre":
                succ = ev["success"].sel(algo=algo, selection=sel).mean("episode").values
                row += f" {100 * succ.mean():.0f} % (seeds {', '.join(f'{100 * s:.0f}' for s in succ)}) |"
            row += f" {int((ret > zero).sum())} / {ret.size} |"
            print(row)
        print()

    print("### Robustness: mean evaluation return over seeds per level (HypEMBER with "
          f"{headline}, the others mean)\n")
    for env in rob["env"].values:
        for scenario in rob["scenario"].values:
            block = rob.sel(env=env, scenario=scenario)
            levels = block["level"].values
            print(f"{env}, {scenario}:\n\n| agent | " + " | ".join(f"{100 * l:.0f} %" for l in levels) +
                  " |\n|---|" + "---|" * len(levels))
            for algo in block["algo"].values:
                sel = hc.headline_selection(config, algo)
                m = block["return"].sel(algo=algo, selection=sel).mean(["episode", "seed"]).values
                print(f"| {label(algo)} | " + " | ".join(f"{v:.1f}" for v in m) + " |")
            if "hypember" in block["algo"].values:
                h = block["return"].sel(algo="hypember")
                for s in h["selection"].values:
                    if s != headline:
                        m = h.sel(selection=s).mean(["episode", "seed"]).values
                        print(f"| HypEMBER {s} | " + " | ".join(f"{v:.1f}" for v in m) + " |")
            print()

    print("### Claims\n")
    claims(rob, config)


def per_seed_return(rob, env, scenario, algo, levels, selection):
    block = rob["return"].sel(env=env, scenario=scenario, algo=algo, selection=selection)
    return block.sel(level=levels).mean(["episode", "level"]).values


def claims(rob: xr.Dataset, config: dict) -> None:
    headline = hc.headline_selection(config, "hypember")
    levels = rob["level"].values
    high = levels[levels >= 0.3 - 1e-9]
    low = levels[levels <= 0.1 + 1e-9]
    for env in rob["env"].values:
        algos = list(rob["algo"].values)
        for scenario in rob["scenario"].values:
            drop = {}
            for algo in algos:
                sel = hc.headline_selection(config, algo)
                at0 = per_seed_return(rob, env, scenario, algo, [0.0], sel)
                hi = per_seed_return(rob, env, scenario, algo, high, sel)
                drop[algo] = hi - at0
            order = sorted(algos, key=lambda a: drop[a].mean(), reverse=True)
            print(f"- {env}, {scenario}: change of the return from 0 % to 30-40 % noise (least "
                  "degradation first): " + "; ".join(f"{label(a)} {fmt(drop[a])}" for a in order))
        for scenario in rob["scenario"].values:
            for lv in (high, levels[levels > 0]):
                h = per_seed_return(rob, env, scenario, "hypember", lv, headline)
                s = per_seed_return(rob, env, scenario, "sunrise", lv, "mean")
                print(f"- {env}, {scenario}, levels {', '.join(f'{100 * l:.0f}' for l in lv)} %: "
                      f"HypEMBER ({headline}) minus SUNRISE {fmt(h - s)}")
        for scenario in rob["scenario"].values:
            ua = per_seed_return(rob, env, scenario, "hypember", levels[levels > 0], headline)
            mean = per_seed_return(rob, env, scenario, "hypember", levels[levels > 0], "mean")
            print(f"- {env}, {scenario}: HypEMBER {headline} minus HypEMBER mean (levels > 0) "
                  f"{fmt(ua - mean)}")
        lowmeans = {a: per_seed_return(rob, env, "measurement", a, low, hc.headline_selection(config, a))
                    for a in algos}
        order = sorted(algos, key=lambda a: lowmeans[a].mean(), reverse=True)
        print(f"- {env}, measurement 0-10 %: ranking " +
              "; ".join(f"{label(a)} {fmt(lowmeans[a])}" for a in order))
    sys.stdout.flush()


if __name__ == "__main__":
    main()
