"""The numbers of REPRODUCTION.md, from a scale's cubes (nothing is trained or evaluated here).

    python workflow/scripts/reproduction.py [--scale quick] > /tmp/numbers.md

Prints markdown: every agent at 0 % noise beside the reference controllers (zero action and
classical control, evaluated by the same sweeps on the same episodes and noise), each seed against
zero action, the evaluation curves against training CPU-seconds, the robustness at every level,
one line per claim of the paper, and the project's goal (issue 13; thresholds in config.yaml's
`report.goal`) judged line by line. Intervals are 95 % percentile intervals of a stratified
bootstrap over seeds and evaluation episodes (hypember.stats); differences between two
selections or agents are taken episode by episode (the same episodes and noise draws) before the
bootstrap. A verdict is "clear" only where the interval excludes zero. Numbers are rounded once,
when printed.
"""
from __future__ import annotations

import argparse
import os

import numpy as np
import xarray as xr

from hypember import config as hc, selections
from hypember.envs import BUILTIN
from hypember.figures import env_label, in_order, is_reference, label, training_reward
from hypember.stats import iqm, stratified_bootstrap

TABLE_ORDER = ("hyperl", "hypember", "sunrise", "polyl0_td3", "td3", "zero", "classical")
SCENARIOS = ("measurement", "misspecification", "combined")


def ordered(ds: xr.Dataset) -> xr.Dataset:
    """The paper's order of agents, environments and scenarios (a user's own agent last)."""
    out = ds.sel(algo=in_order(ds["algo"].values, TABLE_ORDER), env=in_order(ds["env"].values, BUILTIN))
    if "scenario" in out.dims:
        out = out.sel(scenario=in_order(out["scenario"].values, SCENARIOS))
    return out


def fmt(values, digits: int = 1) -> str:
    """Mean [95 % interval] of a (seed, episode) or per-seed array."""
    m, lo, hi = stratified_bootstrap(values)
    return f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def verdict(values) -> str:
    _, lo, hi = stratified_bootstrap(values)
    return "clear" if lo > 0 or hi < 0 else "not resolved"


class Report:
    def __init__(self, config: dict, train: xr.Dataset, rob: xr.Dataset):
        self.config, self.train, self.rob = config, train, rob
        self.agents = [a for a in rob["algo"].values if not is_reference(a)]
        self.refs = [a for a in rob["algo"].values if is_reference(a)]

    def returns(self, env, scenario, algo, levels, selection=None, var="return") -> np.ndarray:
        """(seed, episode) values of `algo` averaged over `levels` (a reference: its one seed)."""
        sel = selection or hc.headline_selection(self.config, algo)
        block = self.rob[var].sel(env=env, scenario=scenario, algo=algo, selection=sel)
        block = block.sel(level=list(levels)).mean("level").transpose("seed", "episode").values
        return block[:1] if is_reference(algo) else block

    def at_zero(self, env, var="return"):
        first = self.rob["scenario"].values[0]
        return {a: self.returns(env, first, a, [0.0], var=var) for a in self.rob["algo"].values}

    def has_success(self, env) -> bool:
        """Whether `env` has a target (a success rate), not only a cost."""
        return "success" in self.rob and bool(self.rob["success"].sel(env=env).notnull().any())

    def competence(self, env):
        """Every agent at 0 % noise beside the references; each seed against zero action."""
        at0 = self.at_zero(env)
        zero, classical = (at0[r].mean() if r in at0 else np.nan for r in ("zero", "classical"))
        r = self.train["return"].sel(env=env, algo=self.agents).dropna("episode", how="all")
        per_seed, last = training_reward(r, self.config["report"]["training_reward_last"])
        has_success = self.has_success(env)
        success = self.at_zero(env, var="success") if has_success else {}
        print(f"### {env_label(env)}: evaluation at 0 % noise\n")
        print(f"Full-length evaluation episodes ({self.rob.sizes['episode']} per seed); training "
              f"reward = mean of each seed's last {last} training episodes (shortened episodes).\n")
        head = "| agent | eval return | median | IQM | over classical |"
        head += " success |" if has_success else ""
        head += " seeds beating zero | training reward |"
        print(head + "\n|" + "---|" * (head.count("|") - 1))
        for algo in self.rob["algo"].values:
            x = at0[algo]
            row = f"| {label(algo)} | {fmt(x)} | {np.nanmedian(x):.1f} | {iqm(x):.1f} | {x.mean() / classical:.2f}x |"
            if has_success:
                row += f" {100 * np.nanmean(success[algo]):.0f} % |"
            if is_reference(algo):
                row += " (reference) | |"
            else:
                seeds = np.nanmean(x, axis=1)
                row += (f" {int((seeds > zero).sum())} / {seeds.size} (worst {seeds.min():.1f}) |"
                        f" {fmt(per_seed.sel(algo=algo).values)} |")
            print(row)
        best = max(self.agents, key=lambda a: at0[a].mean())
        print(f"\nBest agent: {label(best)}, {at0[best].mean():.1f} = {at0[best].mean() / classical:.2f} x "
              f"classical ({classical:.1f}); zero action {zero:.1f}. \"Over classical\" is the ratio "
              f"of the mean returns (1 = as good as classical, 2 = twice its cost).\n")

    def budget(self, env):
        """Evaluation return against training CPU-seconds (one core per job), and the budget a
        log-linear trend of the last half of the curve would need to reach 2 x classical."""
        if "eval_return" not in self.train:
            return
        ev = self.train.sel(env=env)
        classical = float(ev["eval_return"].sel(algo="classical", selection="mean").mean()) \
            if "classical" in ev["algo"] else np.nan
        target = 2 * classical
        print(f"### {env_label(env)}: evaluation curves against training CPU-seconds\n")
        print(f"Mean over seeds of the evaluation return (selection as shown in the figures) on the "
              f"{self.config['training']['eval_episodes']} training-evaluation episodes; classical "
              f"earns {classical:.1f} on them, so 2 x classical is {target:.1f}. Spread: the std over "
              f"seeds of the last point.\n")
        print("| agent | CPU-s per point | return per point | last: mean (std over seeds) | "
              "trend: CPU-s to reach 2 x classical |\n|---|---|---|---|---|")
        for algo in self.agents:
            sel = hc.headline_selection(self.config, algo)
            ret = ev["eval_return"].sel(algo=algo, selection=sel).dropna("eval_point", how="all")
            secs = ev["eval_train_wall_time"].sel(algo=algo).dropna("eval_point", how="all").mean("seed").values
            curve = ret.mean("seed").values
            half = max(2, len(curve) // 2)
            slope, icpt = np.polyfit(np.log(secs[-half:]), curve[-half:], 1)
            if curve[-1] >= target:
                need = "reached"
            elif slope <= 0:
                need = "no upward trend"
            elif (target - icpt) / slope > np.log(100 * secs[-1]):
                need = "beyond 100 x this run"
            else:
                need = f"about {np.exp((target - icpt) / slope):,.0f} s"
            print(f"| {label(algo)} | {' / '.join(f'{s:.0f}' for s in secs)} | "
                  f"{' / '.join(f'{v:.0f}' for v in curve)} | {curve[-1]:.1f} "
                  f"({float(ret.isel(eval_point=-1).std()):.1f}) | {need} |")
        print()

    def goals(self):
        """The goal of the competence issue, per environment: the best agent within
        `within_classical` x classical control (with `min_success` of the episodes reached, where
        the environment has a target), HypeRL and HypEMBER above TD3, every seed above zero action."""
        goal = self.config["report"]["goal"]
        if not {"zero", "classical"} <= set(self.refs):
            return  # the goal is stated against both references
        yes = lambda ok: "**yes**" if ok else "no"  # noqa: E731
        print(f"### Goals: best agent within {goal['within_classical']:g} x classical control "
              f"(success at least {100 * goal['min_success']:.0f} % where there is a target), HypeRL "
              "and HypEMBER beat TD3, every seed of every agent beats zero action (0 % noise)\n")
        print("| env | best agent | x classical | success | best within goal | HypeRL > TD3 | "
              "HypEMBER > TD3 | seeds beating zero |\n|---|---|---|---|---|---|---|---|")
        for env in self.rob["env"].values:
            at0 = self.at_zero(env)
            mean = {a: float(np.nanmean(at0[a])) for a in at0}
            best = max(self.agents, key=mean.get)
            ratio = mean[best] / mean["classical"]
            success = np.nan
            if self.has_success(env):
                success = float(np.nanmean(self.at_zero(env, var="success")[best]))
            ok = ratio <= goal["within_classical"] and not success < goal["min_success"]
            def beats(a):  # the means, and the paired difference's interval (same episodes)
                if not {a, "td3"} <= set(self.agents):
                    return "n/a"
                d = at0[a] - at0["td3"]
                return f"{yes(mean[a] > mean['td3'])}: {fmt(d)}, {verdict(d)}"
            seeds = np.concatenate([np.nanmean(at0[a], axis=1) for a in self.agents])
            print(f"| {env} | {label(best)} | {ratio:.2f}x | "
                  + ("-" if np.isnan(success) else f"{100 * success:.0f} %") + f" | {yes(ok)} | "
                  f"{beats('hyperl')} | {beats('hypember')} | {int((seeds > mean['zero']).sum())} / "
                  f"{seeds.size} (worst {seeds.min():.1f}) |")
        print()

    def robustness(self):
        headline = selections.ua(self.config["robustness"]["headline_lambda"])
        print(f"### Robustness: mean return over seeds x episodes per level (HypEMBER with {headline}, "
              "the others mean)\n")
        for env in self.rob["env"].values:
            for scenario in self.rob["scenario"].values:
                levels = self.rob["level"].values
                print(f"{env}, {scenario}:\n\n| agent | " + " | ".join(f"{100 * l:.0f} %" for l in levels) +
                      " |\n|---|" + "---|" * len(levels))
                for algo in self.rob["algo"].values:
                    m = [np.nanmean(self.returns(env, scenario, algo, [l])) for l in levels]
                    print(f"| {label(algo)} | " + " | ".join(f"{v:.1f}" for v in m) + " |")
                print()

    def claims(self):
        levels = self.rob["level"].values
        high, noisy, low = levels[levels >= 0.3 - 1e-9], levels[levels > 0], levels[levels <= 0.1 + 1e-9]
        headline = hc.headline_selection(self.config, "hypember")
        pct = lambda lv: ", ".join(f"{100 * l:.0f}" for l in lv)  # noqa: E731
        print("### Claims\n")
        for env in self.rob["env"].values:
            for scenario in self.rob["scenario"].values:
                ret = lambda a, lv, s=None: self.returns(env, scenario, a, lv, s)  # noqa: E731
                if "classical" in self.refs:
                    cl = ret("classical", noisy)
                    parts = [f"{label(a)} {fmt(ret(a, noisy) - cl)} ({verdict(ret(a, noisy) - cl)})"
                             for a in self.agents]
                    print(f"- {env}, {scenario}: agent minus classical control, levels {pct(noisy)} %: "
                          + "; ".join(parts))
                drop = {a: ret(a, high) - ret(a, [0.0]) for a in self.agents}
                order = sorted(self.agents, key=lambda a: np.nanmean(drop[a]), reverse=True)
                print(f"- {env}, {scenario}: change from 0 % to {pct(high)} % (least degradation first): "
                      + "; ".join(f"{label(a)} {fmt(drop[a])}" for a in order))
                if {"hypember", "sunrise"} <= set(self.agents):
                    d = ret("hypember", noisy) - ret("sunrise", noisy)
                    print(f"- {env}, {scenario}: HypEMBER ({headline}) minus SUNRISE, levels {pct(noisy)} %: "
                          f"{fmt(d)} ({verdict(d)})")
                if "hypember" in self.agents:
                    for sel in self.rob["selection"].values:
                        if selections.is_ua(sel):
                            d = ret("hypember", noisy, sel) - ret("hypember", noisy, "mean")
                            print(f"- {env}, {scenario}: HypEMBER {sel} minus its mean action (paired: "
                                  f"same seeds, episodes and noise), levels {pct(noisy)} %: {fmt(d)} ({verdict(d)})")
            first = self.rob["scenario"].values[0]
            lowmeans = {a: self.returns(env, first, a, low) for a in self.agents}
            order = sorted(self.agents, key=lambda a: np.nanmean(lowmeans[a]), reverse=True)
            print(f"- {env}, {first} {pct(low)} %: ranking " +
                  "; ".join(f"{label(a)} {fmt(lowmeans[a])}" for a in order))
        print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", default="quick")
    scale = parser.parse_args().scale
    os.chdir(hc.project_root())
    config = hc.load(scale=scale)
    cubes = f"results/{scale}/cubes"
    train = ordered(xr.load_dataset(f"{cubes}/training.nc", engine="h5netcdf"))
    rob = ordered(xr.load_dataset(f"{cubes}/robustness.nc", engine="h5netcdf"))
    print(f"Scale `{scale}`, cubes of git {rob.attrs.get('git_commit', '?')} on "
          f"{rob.attrs.get('cpu_model', '?')}; {train.sizes['seed']} seeds; 95 % stratified bootstrap "
          "intervals over seeds and episodes.\n")
    report = Report(config, train, rob)
    for env in rob["env"].values:
        report.competence(env)
        report.budget(env)
    report.goals()
    report.robustness()
    report.claims()


if __name__ == "__main__":
    main()
