"""The experiment configuration: load config.yaml, apply a scale, validate, and cut it into jobs.

`config.yaml` is the single source of truth. A scale is a partial copy of the config that is
deep-merged into it; it may only override keys that exist, so a typo in a scale is an error
rather than a silently ignored setting. Every job gets the slice of the resolved config it
depends on (`train_job`, `sweep_job`, `case_job`), which the Snakefile passes as `params:` so a
change reruns exactly the jobs that read it.
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import yaml

from hypember import registry, schema
from hypember import selections as sel
from hypember.digest import digest  # noqa: F401  (hc.digest: the Snakefile's and the rules')


class ConfigError(ValueError):
    """A config value is wrong; the message names the key."""


def project_root(start: str | Path = ".") -> Path:
    """The folder holding config.yaml and the Snakefile, searched upwards from `start`.

    Notebooks run with the notebook's folder (JupyterLab, nbval) or the project root (papermill
    from the Snakefile) as working directory; every path in the project is relative to the root.
    """
    here = Path(start).resolve()
    for folder in (here, *here.parents):
        if (folder / "config.yaml").is_file() and (folder / "Snakefile").is_file():
            return folder
    raise FileNotFoundError(f"no project root (config.yaml + Snakefile) above {here}")


def deep_merge(base: dict, overlay: dict, where: str = "") -> dict:
    """`base` updated recursively by `overlay`; keys absent from `base` are an error."""
    merged = copy.deepcopy(base)
    for key, value in overlay.items():
        path = f"{where}.{key}" if where else str(key)
        if key not in merged:
            raise ConfigError(f"config key '{path}' does not exist in the base config (typo?)")
        if isinstance(value, dict) and isinstance(merged[key], dict):
            merged[key] = deep_merge(merged[key], value, path)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def validate(config: dict, what: str = "config") -> None:
    """Raise one ConfigError listing every schema violation (or else every inconsistency between
    keys), each naming its key."""
    errors = [f"config key {e}" for e in schema.errors(config)]
    if errors:
        raise ConfigError(f"invalid {what}:\n  " + "\n  ".join(errors))
    problems = list(_consistency_errors(config))
    if problems:
        raise ConfigError(f"invalid {what}:\n  " + "\n  ".join(problems))


def _consistency_errors(config: dict):
    """What one schema key cannot say about another, each naming its key."""
    envs = set(config["envs"])
    per_env = [("training", "episodes"), ("training", "updates_per_episode"), ("training", "eval_every")]
    for section, key in per_env:
        keys = set(config[section][key])
        if keys != envs:
            yield (f"config key '{section}.{key}': needs one entry per environment of envs "
                   f"{sorted(envs)}" + (f", lacks {sorted(envs - keys)}" if envs - keys else "")
                   + (f", has unknown {sorted(keys - envs)}" if keys - envs else ""))
    for key, per in [("cases", config["cases"])] + [(f"references.{r}", v) for r, v in config["references"].items()]:
        unknown = sorted(set(per) - envs)
        if unknown:
            yield f"config key '{key}': unknown environment(s) {unknown} (envs has {sorted(envs)})"
    for where, block in [("agent_defaults", config["agent_defaults"]),
                         *((f"algorithms.{a}", b) for a, b in config["algorithms"].items())]:
        for key in PER_ENV_HPARAMS:
            unknown = sorted(set(block.get(key) or {}) - envs) if isinstance(block.get(key), dict) else []
            if unknown:
                yield f"config key '{where}.{key}': unknown environment(s) {unknown} (envs has {sorted(envs)})"
    if any(set(config[section][key]) != envs for section, key in per_env):
        return  # the checks below index the per-environment maps
    for env, case in config["cases"].items():
        missing = [a for a in case["algos"] if a not in config["algorithms"]]
        if missing:
            yield f"config key 'cases.{env}.algos': unknown algorithm(s) {missing}"
    rob, training = config["robustness"], config["training"]
    if rob["headline_lambda"] not in rob["lambdas"]:
        yield (f"config key 'robustness.headline_lambda': {rob['headline_lambda']} is not one of "
               f"robustness.lambdas {rob['lambdas']} (the sweeps evaluate only those)")
    for env, episodes in training["episodes"].items():
        if training["eval_every"][env] > episodes:
            yield (f"config key 'training.eval_every.{env}': {training['eval_every'][env]} is more than "
                   f"training.episodes.{env} = {episodes} (evaluate at least once before the end)")
        if training["warmup_episodes"] >= episodes:
            yield (f"config key 'training.warmup_episodes': {training['warmup_episodes']} warm-up "
                   f"episodes leave none of training.episodes.{env} = {episodes} to learn in")


def with_families(raw: dict) -> dict:
    """`raw` with each algorithm's family from its agent's registry entry (hypember.registry),
    after importing the `plugins:` that register more agents; config.yaml does not set it."""
    registry.import_plugins(raw.get("plugins"))
    raw = copy.deepcopy(raw)
    for where, algorithms in [("algorithms", raw.get("algorithms") or {}),
                              *((f"scales.{n}.algorithms", s.get("algorithms") or {})
                                for n, s in (raw.get("scales") or {}).items() if isinstance(s, dict))]:
        for name, block in algorithms.items():
            if where == "algorithms" and name not in registry.AGENTS and isinstance(name, str) \
                    and schema.errors(name, "algo_name") == []:
                raise ConfigError(f"config key 'algorithms.{name}': unknown agent name {name!r}; "
                                  f"choose one of {list(registry.AGENTS)} (or register yours: "
                                  "hypember.registry.register, in a module of config.yaml's plugins)")
            family = registry.AGENTS[name].family if name in registry.AGENTS else None
            if isinstance(block, dict) and family and block.get("family", family) != family:
                raise ConfigError(f"config key '{where}.{name}.family': {block['family']!r}, but an "
                                  f"agent's family is its registry entry's ({family!r}; hypember.registry)")
    for name, block in (raw.get("algorithms") or {}).items():
        if isinstance(block, dict) and name in registry.AGENTS:
            block["family"] = registry.AGENTS[name].family
    return raw


def resolve(raw: dict, scale: str | None = None, check_schema: bool = True) -> dict:
    """The config of one scale: validated base, scale overlay merged in, validated again
    (`check_schema=False` only merges: for a config already validated unchanged)."""
    raw = with_families(raw)
    if check_schema:
        validate(raw, "config.yaml")
    scale = scale or raw["scale"]
    if scale not in raw["scales"]:
        raise ConfigError(f"config key 'scale': unknown scale '{scale}'; "
                          f"choose one of {sorted(raw['scales'])}")
    config = apply_subset(apply_scale(raw, scale))
    if check_schema:
        validate({**config, "scales": raw["scales"]}, f"scale '{scale}'")
    return config


def other_scale_problems(raw: dict, scale: str) -> list[str]:
    """What is wrong with the scales other than `scale`: a typo there is found before you choose
    that scale, but need not stop a run of this one (the Snakefile prints them as warnings)."""
    problems = []
    for name in raw["scales"]:
        if name != scale:
            try:
                resolve(raw, name)
            except ConfigError as err:
                problems.append(str(err))
    return problems


def apply_scale(raw: dict, scale: str, _seen: tuple = ()) -> dict:
    """The base config with scale `scale`'s overlay deep-merged in; a scale with `base: <other>`
    is merged onto that scale instead (e.g. `long` is `quick` with more episodes). `raw` has its
    families already (`resolve`)."""
    if scale not in raw["scales"]:
        raise ConfigError(f"config key 'scales.{_seen[-1]}.base': unknown scale '{scale}'" if _seen
                          else f"config key 'scale': unknown scale '{scale}'")
    if scale in _seen:
        raise ConfigError(f"config key 'scales.{scale}.base': scales based on each other {[*_seen, scale]}")
    overlay = dict(raw["scales"][scale])
    parent = overlay.pop("base", None)
    base = (apply_scale(raw, parent, (*_seen, scale)) if parent is not None
            else {k: v for k, v in raw.items() if k != "scales"})
    config = deep_merge(base, overlay, f"scales.{scale}")
    config["scale"] = scale
    return config


def apply_subset(config: dict) -> dict:
    """`config` with only the environments and algorithms that `subset` names (null: all), and
    every per-environment map and case list cut to them (a full config is returned as it is, so
    that the checks still see a map's unknown keys)."""
    config = copy.deepcopy(config)
    for key in ("envs", "algorithms"):
        chosen = config["subset"][key]
        unknown = [name for name in chosen or () if name not in config[key]]
        if unknown:
            raise ConfigError(f"config key 'subset.{key}': unknown name(s) {unknown} "
                              f"({key} has {sorted(config[key])})")
    if config["subset"]["envs"] is not None:
        envs = config["subset"]["envs"]
        config["envs"] = {e: config["envs"][e] for e in envs}
        for key in ("episodes", "updates_per_episode", "eval_every"):
            config["training"][key] = {e: v for e, v in config["training"][key].items() if e in envs}
        for name, per_env in config["references"].items():
            config["references"][name] = {e: v for e, v in per_env.items() if e in envs}
        for block in (config["agent_defaults"], *config["algorithms"].values()):
            for key in PER_ENV_HPARAMS:
                if isinstance(block.get(key), dict):
                    block[key] = {e: v for e, v in block[key].items() if e in envs}
        config["cases"] = {e: case for e, case in config["cases"].items() if e in envs}
    if config["subset"]["algorithms"] is not None:
        config["algorithms"] = {a: config["algorithms"][a] for a in config["subset"]["algorithms"]}
        cases = {e: {**case, "algos": [a for a in case["algos"] if a in config["algorithms"]]}
                 for e, case in config["cases"].items()}
        config["cases"] = {e: case for e, case in cases.items() if case["algos"]}
    return config


def load(path: str | Path = "config.yaml", scale: str | None = None) -> dict:
    """Read and resolve `path` (relative to the project root unless absolute)."""
    root = project_root()
    path = Path(path) if Path(path).is_absolute() else root / path
    return resolve(yaml.safe_load(path.read_text()), scale)


def is_ensemble(config: dict, algo: str) -> bool:
    """An ensemble agent (UA selections, Q std), as its class says; a reference controller is none."""
    from hypember import agents

    return algo in config["algorithms"] and agents.is_ensemble(algo)


def selections(config: dict, algo: str) -> list[str]:
    """Evaluation action selections: the deterministic actor, plus UA for the ensembles."""
    if not is_ensemble(config, algo):
        return [sel.MEAN]
    return [sel.MEAN] + [sel.ua(lam) for lam in config["robustness"]["lambdas"]]


def training_selections(config: dict, algo: str) -> list[str]:
    """Selections evaluated during training: mean, and an ensemble's headline selection."""
    return list(dict.fromkeys([sel.MEAN, headline_selection(config, algo)]))


def references(config: dict) -> list[str]:
    """The reference controllers this config evaluates beside the agents."""
    return list(config["references"])


def reference(config: dict, name: str, env: str) -> dict:
    """What `hypember.controllers.make` needs for reference `name` on `env`."""
    return {"name": name, "settings": dict(config["references"][name].get(env, {}))}


def headline_selection(config: dict, algo: str) -> str:
    """The selection an agent is shown with (its registry entry's: HypEMBER's UA at the headline
    lambda); mean for the others and the reference controllers."""
    if algo not in registry.AGENTS or registry.AGENTS[algo].headline != "ua":
        return sel.MEAN
    return sel.ua(config["robustness"]["headline_lambda"])


# Hyperparameters that may be one value or a map from environment to value (an environment the
# map does not name gets null: the paper's raw observation).
PER_ENV_HPARAMS = ("obs_squash",)


def agent_hparams(config: dict, algo: str, seed: int, env: str) -> dict:
    """Everything `hypember.agents.make` needs on `env`: shared defaults, the algorithm, the runtime."""
    hp = {**config["agent_defaults"], **config["algorithms"][algo], **config["runtime"], "seed": seed}
    for key in PER_ENV_HPARAMS:
        if isinstance(hp[key], dict):
            hp[key] = hp[key].get(env)
    return hp


def plugins(config: dict) -> dict:
    """A job's `plugins` entry, where the config has plugins (the modules registering its agents)."""
    return {"plugins": list(config["plugins"])} if config.get("plugins") else {}


def train_job(config: dict, env: str, algo: str, seed: int) -> dict:
    """The slice of the config one training run depends on."""
    per_env = ("episodes", "updates_per_episode", "eval_every")
    training = {k: v for k, v in config["training"].items() if k not in ("seeds", *per_env)}
    return {"scale": config["scale"], "env": env, "algo": algo, "seed": seed,
            "env_class": config["envs"][env]["class"], "env_kwargs": config["envs"][env]["kwargs"],
            **{k: config["training"][k][env] for k in per_env}, **training,
            "eval_env_kwargs": eval_env_kwargs(config, env),
            "eval_selections": training_selections(config, algo),
            "agent": agent_hparams(config, algo, seed, env), **plugins(config)}


def reference_eval_job(config: dict, env: str, name: str) -> dict:
    """The slice of the config that a reference's evaluation on the training evaluation episodes
    depends on (the horizontal lines of the training figure)."""
    training = config["training"]
    return {"scale": config["scale"], "env": env, "env_class": config["envs"][env]["class"],
            "algo": name, "seeds": training["seeds"],
            "eval_episodes": training["eval_episodes"], "eval_seed": training["eval_seed"],
            "eval_env_kwargs": eval_env_kwargs(config, env), "eval_selections": [sel.MEAN],
            "reference": reference(config, name, env)}


def eval_env_kwargs(config: dict, env: str) -> dict:
    return {**config["envs"][env]["kwargs"], **config["envs"][env]["eval_kwargs"]}


def sweep_job(config: dict, env: str, algo: str, seed, scenario: str) -> dict:
    """The slice of the config one robustness sweep depends on (the model file carries the rest).

    For a reference controller `seed` is the list of training seeds: it does not train, so one
    evaluation stands for every seed (broadcast over the cube's seed dimension)."""
    rob = config["robustness"]
    job = {"scale": config["scale"], "env": env, "env_class": config["envs"][env]["class"],
           "algo": algo, "seed": seed, "scenario": scenario, "levels": rob["levels"], "episodes": rob["episodes"],
           "eval_seed": rob["seed"], "selections": selections(config, algo),
           "env_kwargs": eval_env_kwargs(config, env), "runtime": config["runtime"], **plugins(config)}
    if algo in config["references"]:
        job["reference"] = reference(config, algo, env)
    return job


def case_job(config: dict, env: str, algo: str) -> dict:
    """The slice of the config one fixed-case job depends on (first training seed's agent)."""
    case = config["cases"][env]
    job = {"scale": config["scale"], "env": env, "env_class": config["envs"][env]["class"],
           "algo": algo, "seed": config["training"]["seeds"][0], **case,
           "selection": headline_selection(config, algo),
           "ensemble": is_ensemble(config, algo),
           "env_kwargs": eval_env_kwargs(config, env), "runtime": config["runtime"], **plugins(config)}
    if algo in config["references"]:
        job["reference"] = reference(config, algo, env)
    return job


def notebook_code_hash(path: str | Path) -> str:
    """Hash of a notebook's code cells only: re-saving it in JupyterLab changes nothing here."""
    cells = json.loads(Path(path).read_text())["cells"]
    return digest([c["source"] for c in cells if c["cell_type"] == "code"])
