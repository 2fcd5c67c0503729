"""The pipeline's jobs as functions: a job notebook is its parameters, one call and a plot; and
the pre-flight check of a config (`preflight`), which builds what the jobs will build.

Each job takes the job's slice of config.yaml (`hypember.config.train_job`, `sweep_job`, `case_job`,
`reference_eval_job`) and its file paths, writes its result through `hypember.cube.write` and
returns it. A job of a reference controller (its slice has a `reference` entry) needs no model.
A job is a process of its own, so it tunes glibc's allocator for it (`runtime.tune_allocator`: no
change to any number, 12 % off an ensemble update); the library never does so unasked.
"""
from __future__ import annotations

import itertools
import os
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import xarray as xr

from hypember import agents, controllers, cube, envs, evaluate, layout, registry, runtime, selections, train
from hypember import config as hc
from hypember.envs import constructor_args, make_vec, vec_class

# What a job notebook runs when opened without Snakemake's parameters (JupyterLab, nbval): a smoke
# job, reading the smoke run's model where it needs one
SMOKE_JOBS = {
    "train": lambda config: hc.train_job(config, "gyre", "td3", 0),
    "sweep": lambda config: hc.sweep_job(config, "gyre", "td3", 0, "measurement"),
    "cases": lambda config: hc.case_job(config, "gyre", "hypember"),
}


def notebook_job(kind: str, job: dict | None, **paths) -> tuple[dict, dict]:
    """The job notebooks' shared first step: run from the project root, to which every path is
    relative; without Snakemake's parameters, the smoke job of `kind`; an output path left None
    goes to a temporary folder. Prints what the job is; returns the job and its paths."""
    os.chdir(hc.project_root())
    if job is None:
        job = SMOKE_JOBS[kind](hc.load(scale="smoke"))
        if kind != "train":
            paths["model"] = layout.result("smoke", "train", "pt", env=job["env"], algo=job["algo"],
                                           seed=job["seed"])
    scratch = None
    for name, path in paths.items():
        if path is None:
            scratch = scratch or Path(tempfile.mkdtemp(prefix=f"hypember-{kind}-"))
            paths[name] = scratch / (name + (".pt" if name in ("model", "checkpoint") else ".nc"))
    print(describe(kind, job))
    return job, paths


def describe(kind: str, job: dict) -> str:
    """One line saying what a job does."""
    if kind == "train":
        return (f"{job['algo']} on {job['env']}, seed {job['seed']}, scale '{job['scale']}': "
                f"{job['episodes']} episodes ({job['warmup_episodes']} warm-up), "
                f"evaluated every {job['eval_every']}")
    if kind == "sweep":
        return (f"{job['algo']} on {job['env']}, seed {job['seed']}: {job['scenario']} at levels "
                f"{job['levels']}, selections {job['selections']}, {job['episodes']} episodes each")
    return f"{job['algo']} ({job['selection']}) on the {job['env']} case {job['reset']}"


def policy(job: dict, model=None):
    """What acts in a sweep or case job: the reference controller the job names, else the trained
    agent in `model` (rebuilt for this machine's runtime)."""
    envs.register(job["env"], job["env_class"])
    venv = make_vec(job["env"], 1, **job["env_kwargs"])
    if "reference" in job:
        ref = job["reference"]
        return controllers.make(ref["name"], job["env"], venv.single_action_space, **ref["settings"])
    return agents.load(model, venv.single_observation_space, venv.single_action_space, **job["runtime"])


def evaluator(job: dict) -> evaluate.Evaluator:
    """The evaluation during training that `job` asks for (its own pinned episodes)."""
    envs.register(job["env"], job["env_class"])
    return evaluate.Evaluator(job["env"], job["eval_env_kwargs"], episodes=job["eval_episodes"],
                              seed=job["eval_seed"], selections=job["eval_selections"])


def train_run(job: dict, curve, model, checkpoint=None) -> xr.Dataset:
    """Train one agent (resuming from `checkpoint`), write its curve and model; the curve."""
    runtime.tune_allocator()
    registry.import_plugins(job.get("plugins"))  # the modules registering its agent
    env = gym.make(envs.register(job["env"], job["env_class"]).gym_id, **job["env_kwargs"])
    agent = agents.make(job["algo"], env.observation_space, env.action_space, **job["agent"])
    started = time.time()
    log = train.run(env, agent, episodes=job["episodes"], warmup_episodes=job["warmup_episodes"],
                    updates_per_episode=job["updates_per_episode"], batch_size=job["batch_size"],
                    replay_size=job["replay_size"], seed=job["seed"], checkpoint=checkpoint,
                    checkpoint_every=job["checkpoint_every"], log_every=job["log_every"],
                    evaluator=evaluator(job), eval_every=job["eval_every"])
    wall_time = time.time() - started
    log = log.expand_dims(env=[job["env"]], algo=[job["algo"]], seed=[job["seed"]])
    cube.write(log, curve, config=job, title="hypember training curve", wall_time_s=wall_time)
    agents.save(agent, model)
    if checkpoint is not None:
        Path(checkpoint).unlink(missing_ok=True)  # complete: a rerun starts afresh
    return log


def reference_eval(job: dict, output) -> xr.Dataset:
    """A reference controller on the training evaluation episodes (one point, every seed)."""
    ref = policy({**job, "env_kwargs": job["eval_env_kwargs"]})
    point = evaluator(job)(ref)
    ds = xr.Dataset({k: (("eval_point", "selection"), v[None]) for k, v in point.items()},
                    coords={"eval_point": [0], "selection": job["eval_selections"]})
    ds = ds.expand_dims(env=[job["env"]], algo=[job["algo"]], seed=job["seeds"])
    cube.write(ds, output, config=job, title="hypember reference on the training evaluation episodes")
    return ds


def sweep(job: dict, model, output) -> xr.Dataset:
    """One robustness sweep: every level and selection of one scenario, all episodes batched."""
    runtime.tune_allocator()
    registry.import_plugins(job.get("plugins"))  # the modules registering its agent
    started = time.time()
    ds = evaluate.sweep(policy(job, model), job["env"], job["env_kwargs"], scenario=job["scenario"],
                        levels=job["levels"], selections=job["selections"],
                        episodes=job["episodes"], seed=job["eval_seed"])
    wall_time = time.time() - started
    seeds = job["seed"] if isinstance(job["seed"], list) else [job["seed"]]  # a reference: all seeds
    ds = ds.expand_dims(env=[job["env"]], algo=[job["algo"]], seed=seeds, scenario=[job["scenario"]])
    cube.write(ds, output, config=job, title="hypember robustness sweep", wall_time_s=wall_time)
    return ds


def case(job: dict, model, output) -> xr.Dataset:
    """One agent on the fixed case of one env under every condition (and, for an ensemble, the
    Q over the env's `case_map`: the gyre's domain)."""
    runtime.tune_allocator()
    registry.import_plugins(job.get("plugins"))  # the modules registering its agent
    agent = policy(job, model)
    reset = dict(job["reset"])
    reset_seed = reset.pop("seed")
    record = ("state", "obs", "action", "reward") + (("q",) if job["ensemble"] else ())

    def run_case(measurement, misspecification):
        return evaluate.rollout(agent, job["env"], job["env_kwargs"], reset_seed=reset_seed,
                                options=reset, measurement=measurement,
                                misspecification=misspecification, selection=job["selection"],
                                noise_seed=job["noise_seed"], record=record)

    names = list(job["conditions"])
    ds = xr.concat([run_case(*job["conditions"][c]) for c in names], dim="condition", join="outer")
    ds = ds.assign_coords(condition=names)
    points = vec_class(job["env"]).case_map(job) if job["ensemble"] else None
    if points is not None:  # Fig. 14: Q mean / std over the gyre's domain
        ds = ds.merge(q_map(agent, points))
    ds = ds.expand_dims(algo=[job["algo"]])
    cube.write(ds, output, config=job, title=f"hypember fixed case ({job['env']})")
    return ds


def q_map(agent, points: envs.CaseMap, selection: str = selections.MEAN) -> xr.Dataset:
    """An ensemble's Q mean / std over its critics of the action it selects at each point of an
    env's case map: map_q_mean and map_q_std over (q_level, map_y, map_x)."""
    maps = []
    for obs in points.obs:  # one grid per level, (y, x, obs_dim)
        flat = obs.reshape(-1, obs.shape[-1])
        q = agent.q_values(flat, agent.act(flat, **selections.act_kwargs(selection)))
        q = q.reshape(-1, *obs.shape[:-1])  # (members, y, x)
        maps.append(xr.Dataset({"map_q_mean": (("map_y", "map_x"), q.mean(0)),
                                "map_q_std": (("map_y", "map_x"), q.std(0))},
                               coords={"map_x": points.x, "map_y": points.y, "t": float(points.t)}))
    return xr.concat(maps, dim="q_level").assign_coords(q_level=points.levels)


def preflight(config: dict) -> None:
    """What the schema cannot see, checked by the code that will use it, before any job starts:
    the runtime's device exists on this machine, every algorithm's hyperparameters are validated, every
    environment's class is registered and
    built with its training and its evaluation kwargs (all of its constructor arguments given),
    every fixed case's reset options are tried on its environment, and every reference controller
    is built for every environment."""
    try:  # the machine: "cuda" where there is none fails here, not in the first job's log
        runtime.resolve_device(config["runtime"]["device"])
    except ValueError as err:
        raise hc.ConfigError(f"config key 'runtime.device': {err}") from err
    for algo, env in itertools.product(config["algorithms"], config["envs"]):
        try:
            agents.validate_hparams(algo, hc.agent_hparams(config, algo, seed=0, env=env))
        except ValueError as err:
            raise hc.ConfigError(f"config key 'algorithms.{algo}': {err}") from err
    for name, env in config["envs"].items():
        try:
            spec = envs.register(name, env["class"])
        except (ImportError, ValueError) as err:
            raise hc.ConfigError(f"config key 'envs.{name}.class': {err}") from err
        missing = [p for p in constructor_args(name) if p not in env["kwargs"]]
        if missing:  # the constructor's defaults are for the Python API, never a silent fallback
            raise hc.ConfigError(f"config key 'envs.{name}.kwargs': missing {missing}")
        for key, kwargs in (("kwargs", env["kwargs"]), ("eval_kwargs", hc.eval_env_kwargs(config, name))):
            try:
                built = gym.make(spec.gym_id, **kwargs)
            except (TypeError, ValueError) as err:
                raise hc.ConfigError(f"config key 'envs.{name}.{key}': {err}") from err
            try:  # the fixed case's reset options, tried as its job uses them
                if key == "eval_kwargs" and name in config["cases"]:
                    reset = dict(config["cases"][name]["reset"])
                    unpinned = [k for k in spec.case_reset_keys if k not in reset]
                    if unpinned:  # what its figure draws (the gyre's start and target)
                        raise ValueError(f"needs {unpinned} pinned (its figure draws them)")
                    built.reset(seed=reset.pop("seed"), options=reset)
            except (TypeError, ValueError) as err:
                raise hc.ConfigError(f"config key 'cases.{name}.reset': {err}") from err
            finally:
                built.close()
    for ref in hc.references(config):  # after the envs: a reference is built for each of them
        for name in config["envs"]:
            space = make_vec(name, 1, **hc.eval_env_kwargs(config, name)).single_action_space
            try:
                controllers.make(ref, name, space, **hc.reference(config, ref, name)["settings"])
            except ValueError as err:
                raise hc.ConfigError(f"config key 'references.{ref}': {err}") from err
