"""One run's cubes (robustness, training and the fixed cases) and the config they were made with,
read the way the claims read them."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from hypember import config as hc
from hypember import evidence
from hypember.figures import is_reference, label, last_episodes

from .fmt import squash
from .paper import AGENTS, ENSEMBLES, ENV_NAME, ENVS

DIVERGED = 100.0  # a run whose critic loss over its last tenth exceeds this x its first half's median


class Run:
    """A run's cubes and the config they were made with (their `config` attribute).

    Run(scale) reads the committed reference/<scale>/cubes (of the project at the working
    directory), Run(name, folder) a folder of cubes
    (present is False where its robustness or training cube is missing); Run.from_cubes takes the
    datasets themselves (a test's synthetic cubes)."""

    def __init__(self, scale: str, cubes: Path | None = None):
        self.scale = scale
        cubes = Path(cubes or evidence.cubes(scale))
        self.present = (cubes / "robustness.nc").exists() and (cubes / "training.nc").exists()
        if not self.present:
            return
        load = lambda name: xr.load_dataset(cubes / f"{name}.nc", engine="h5netcdf")  # noqa: E731
        cases = {env: load(f"cases_{env}") for env in ENVS if (cubes / f"cases_{env}.nc").exists()}
        self._take(load("robustness"), load("training"), cases)

    @classmethod
    def from_cubes(cls, scale: str, robustness: xr.Dataset, training: xr.Dataset | None = None,
                   cases: dict | None = None, config: dict | None = None, goal: dict | None = None) -> Run:
        """A run from its datasets: `cases` {env: cases cube}; `config` (default: the robustness
        cube's attribute) needs robustness.headline_lambda and report.training_reward_last; `goal`
        (default: config.yaml's report.goal) within_classical and min_success."""
        r = cls.__new__(cls)
        r.scale, r.present = scale, True
        r._take(robustness, training, cases or {}, config, goal)
        return r

    def _take(self, rob, train, cases, config=None, goal=None):
        self.rob, self.train, self.cases = rob, train, cases
        self.config = config if config is not None else json.loads(rob.attrs["config"])
        # the project's criterion, not the run's
        self.goal = goal if goal is not None else hc.load(scale="paper")["report"]["goal"]
        levels = rob["level"].values
        self.zero, self.noisy = [0.0], [float(v) for v in levels if v > 0]
        self.low = [float(v) for v in levels if v <= 0.1 + 1e-9]
        self.high = [float(v) for v in levels if v >= 0.3 - 1e-9]
        self.seeds = int(rob.sizes["seed"])
        self.envs = tuple(e for e in ENVS if e in rob["env"].values)

    def only(self, env: str) -> Run:
        """This run on `env` alone."""
        return self.with_agents_of(self, (), env, f"{self.scale}, {env}")

    def with_agents_of(self, other: Run, algos, env: str, scale: str) -> Run:
        """This run on `env` alone, with `other`'s `algos` in place of its own: a step that retrains
        some agents on this run's evaluation episodes, so that every comparison stays paired. A
        value `other` lacks is missing, never this run's."""
        def swap(mine, theirs):  # a cube of one environment (a case cube has no env dim)
            if "env" in mine.dims:
                mine, theirs = mine.sel(env=[env]), theirs.sel(env=[env])
            both = xr.concat([mine.drop_sel(algo=list(algos)), theirs.sel(algo=list(algos))], dim="algo",
                             join="outer", data_vars="all", coords="minimal", compat="override")
            return both.sel(algo=list(mine["algo"].values))
        missing = [a for a in algos if a not in other.rob["algo"].values]
        if missing:
            raise ValueError(f"{other.scale} has no {', '.join(missing)} on {env}")
        cases = {env: swap(self.cases[env], other.cases[env])} if env in self.cases and env in other.cases else {}
        return Run.from_cubes(scale, swap(self.rob, other.rob), swap(self.train, other.train), cases,
                              config=self.config, goal=self.goal)

    # data
    def selection(self, algo):
        return hc.headline_selection(self.config, algo)

    def name(self, algo) -> str:
        """The agent's label, with its headline selection where that is not the mean action."""
        return label(algo) + (f" ({self.selection(algo)})" if self.selection(algo) != "mean" else "")

    def ret(self, env, algo, levels, scenario="measurement", selection=None, var="return") -> np.ndarray:
        """(seed, episode) values of `algo` averaged over `levels` (a reference: its one seed)."""
        block = self.rob[var].sel(env=env, scenario=scenario, algo=algo, selection=selection or self.selection(algo))
        block = block.sel(level=list(levels)).mean("level").transpose("seed", "episode").values
        return block[:1] if is_reference(algo) else block

    def drop(self, env, algo, scenario="measurement") -> np.ndarray:
        """Each episode's return at 30-40 % minus the same episode's at 0 %."""
        return self.ret(env, algo, self.high, scenario) - self.ret(env, algo, self.zero, scenario)

    def training_returns(self, env, algo) -> np.ndarray:
        """(seed, episode) returns of each seed's last `report.training_reward_last` of its
        training episodes (the training reward of Tables 1 and 3 is their mean)."""
        r = self.train["return"].sel(env=env, algo=algo).dropna("episode", how="all")
        return last_episodes(r, self.config["report"]["training_reward_last"]).transpose("seed", "episode").values

    def training_spread(self, env, algo, selection="mean") -> np.ndarray:
        """(seed, 1): each seed's spread of its evaluation returns about a straight line through the
        second half of its evaluation points (how much its curve jumps late in training, its trend
        taken out: a curve still climbing steadily is not unstable)."""
        ev = self.train["eval_return"].sel(env=env, algo=algo, selection=selection).transpose("seed", "eval_point")
        spreads = []
        for row in ev.values:
            late = row[np.isfinite(row)][np.isfinite(row).sum() // 2:]
            if late.size < 3:
                spreads.append(np.nan)
                continue
            x = np.arange(late.size)
            residual = late - np.polyval(np.polyfit(x, late, 1), x)
            spreads.append(float(np.sqrt(np.sum(residual**2) / (late.size - 2))))
        return np.array(spreads)[:, None]

    def diverged(self, env, algo) -> int:
        """Seeds whose critic loss over the last tenth of training exceeds DIVERGED x the median of
        its first half."""
        loss = self.train["critic_loss"].sel(env=env, algo=algo).transpose("seed", "episode").values
        count = 0
        for row in loss:
            row = row[np.isfinite(row)]
            tenth = max(1, round(0.1 * row.size))
            count += bool(row.size and row[-tenth:].mean() > DIVERGED * np.median(row[: row.size // 2]))
        return count

    def has_success(self, env) -> bool:
        return "success" in self.rob and bool(self.rob["success"].sel(env=env).notnull().any())

    def describe(self) -> str:
        c, ep = self.config, self.config["training"]["episodes"]
        algos = [al for al in AGENTS if al in c["algorithms"]]
        squashed = {k: v for k, v in ((al, c["algorithms"][al].get("obs_squash")) for al in algos)
                    if squash(v) != "off"}
        members = sorted({c["algorithms"][al]["ensemble_size"] for al in algos if al in ENSEMBLES})
        text = (f"`{self.scale}`: {self.seeds} seed{'s' * (self.seeds != 1)}; training "
                + " / ".join(f"{ENV_NAME[e]} {ep[e]}" for e in ENVS if e in ep) + " episodes; "
                f"{self.rob.sizes['episode']} evaluation episodes per seed and level"
                + (f"; {' / '.join(map(str, members))} ensemble members" if members else ""))
        if squashed:
            text += "; obs_squash " + ", ".join(f"{label(k)} {squash(v)}" for k, v in squashed.items())
        return text + f" ({self.provenance()})"

    def provenance(self) -> str:
        """The commits and CPUs of the run's training and sweep jobs (a run in parts may span
        several), with how many jobs each; a cube merged before jobs were recorded: the merge's own."""
        if "job_git_commit" not in self.rob:
            a = self.rob.attrs
            return f"cubes of git {a.get('git_commit', '?')[:7]}, {a.get('cpu_model', '?')}"

        def jobs(var, show=str):
            values = []
            for cube in (self.train, self.rob):
                for algo in cube["algo"].values:  # a reference's one file stands for every seed
                    block = cube[var].sel(algo=algo)
                    values += map(str, (block.isel(seed=[0]) if is_reference(algo) else block).values.ravel())
            names, counts = np.unique([v for v in values if v not in ("", "nan")], return_counts=True)
            return ", ".join(f"{show(n)} ({c})" for n, c in zip(names, counts))

        def commit(n):  # uncommitted changes in the job's checkout
            return n[:7] + (" dirty" if n.endswith("-dirty") else "")
        return f"jobs at git {jobs('job_git_commit', commit)}; on {jobs('job_cpu_model')}"
