"""config.yaml: schema errors name their key, scales only override, jobs get their own slice."""
import copy
import json

import pytest
import yaml

from hypember import config as hc
from hypember import jobs


@pytest.fixture(scope="module")
def raw():
    return yaml.safe_load((hc.project_root() / "config.yaml").read_text())


def error_of(raw, change):
    bad = copy.deepcopy(raw)
    change(bad)
    with pytest.raises(hc.ConfigError) as info:
        hc.resolve(bad)
    return str(info.value)


@pytest.mark.parametrize("change, key", [
    (lambda c: c["robustness"].update(levels=[0.0, -0.1]), "robustness.levels.1"),
    (lambda c: c["algorithms"].update({"TD 4": c["algorithms"]["td3"]}), "algorithms"),
    (lambda c: c["algorithms"]["td3"].update(actor_lr="fast"), "algorithms.td3.actor_lr"),
    (lambda c: c["algorithms"]["sunrise"].update(actorlr=1e-3), "algorithms.sunrise"),
    (lambda c: c["algorithms"]["td3"]["actor"].update(hidden=[0, 8]), "algorithms.td3.actor.hidden.0"),
    (lambda c: c["algorithms"]["sunrise"].pop("ucb_eta"), "algorithms.sunrise"),
    (lambda c: c["algorithms"]["hypember"].pop("target_delay"), "algorithms.hypember"),
    (lambda c: c["algorithms"]["sunrise"].pop("policy_delay"), "algorithms.sunrise"),  # no silent TD3 default
    (lambda c: c["algorithms"]["td3"].update(target_delay=2), "algorithms.td3.target_delay"),
    (lambda c: c["algorithms"]["sunrise"].update(explore_noise=0.1), "algorithms.sunrise.explore_noise"),
    (lambda c: c["algorithms"]["polyl0_td3"]["actor"].pop("adamw_weight_decay"), "algorithms.polyl0_td3.actor"),
    (lambda c: c["training"].update(seeds=[]), "training.seeds"),
    (lambda c: c["cases"]["ks"].update(algos=["td4"]), "cases.ks.algos"),
    (lambda c: c["report"].update(training_reward_last=0), "report.training_reward_last"),
    (lambda c: c["training"]["episodes"].pop("gyre"), "training.episodes"),
    (lambda c: c["training"]["eval_every"].update(osc=3), "training.eval_every"),
    (lambda c: c["cases"].update(osc=c["cases"]["ks"]), "cases"),
    (lambda c: c["envs"]["ks"].update({"class": "hypember.envs.ks.KSVecEnv"}), "envs.ks.class"),
    (lambda c: c["robustness"].update(headline_lambda=0.3), "robustness.headline_lambda"),
    (lambda c: c["training"].update(warmup_episodes=1000), "training.warmup_episodes"),
    (lambda c: c["training"].update(batch_size=256.0), "training.batch_size"),
    (lambda c: c["algorithms"]["polyl0_td3"]["actor"].update(degree=4), "algorithms.polyl0_td3.actor.degree"),
    (lambda c: c["algorithms"]["hyperl"]["critic"].update(blocks=-1), "algorithms.hyperl.critic.blocks"),
    (lambda c: c["algorithms"]["td3"]["actor"].update(type="MLP"), "algorithms.td3.actor.type"),
    (lambda c: c.update(scale="huge"), "scale"),
    (lambda c: c["references"]["classical"]["ks"].update(gain=-1.0), "references.classical.ks.gain"),
    (lambda c: c["references"].update(pid={}), "references"),
    (lambda c: c["training"]["eval_every"].update(ks=0), "training.eval_every.ks"),
    (lambda c: c["training"]["eval_every"].update(gyre=5001), "training.eval_every.gyre"),
    (lambda c: c["training"].update(eval_episodes=0), "training.eval_episodes"),
    (lambda c: c["algorithms"]["hyperl"].update(obs_squash={"gyre": 0.0}), "algorithms.hyperl.obs_squash.gyre"),
    (lambda c: c["algorithms"]["hyperl"].update(obs_squash={"osc": 3.0}), "algorithms.hyperl.obs_squash"),
    (lambda c: c["scales"]["smoke"]["training"].update(seedz=[1]) or c.update(scale="smoke"),
     "scales.smoke.training.seedz"),
    (lambda c: c["scales"]["smoke"]["robustness"].update(levels=[2.0]) or c.update(scale="smoke"),
     "robustness.levels.0"),
])
def test_bad_config_names_the_key(raw, change, key):
    assert f"'{key}'" in error_of(raw, change)


def test_a_nested_command_line_value_read_as_a_string_says_where_to_set_it(raw):
    # snakemake --config runtime='{compile: true}' gives {"compile": "true"}
    message = error_of(raw, lambda c: c["runtime"].update(compile="true", threads="2"))
    for key in ("runtime.compile", "runtime.threads"):
        assert f"'{key}': '" in message
    assert message.count("--configfile") == 2


@pytest.mark.parametrize("change, key", [
    (lambda c: c["scales"]["paper"].update(trainin={}), "scales.paper.trainin"),
    (lambda c: c["scales"]["paper"].update(algorithms={"td3": {"actor_lr": -1.0}}), "algorithms.td3.actor_lr"),
])
def test_a_broken_scale_you_did_not_choose_is_reported_and_an_error_once_chosen(raw, change, key):
    bad = copy.deepcopy(raw)
    change(bad)
    assert hc.resolve(bad)["scale"] == "quick"
    problems = hc.other_scale_problems(bad, "quick")
    assert len(problems) == 1 and f"'{key}'" in problems[0]
    with pytest.raises(hc.ConfigError, match=f"'{key}'"):
        hc.resolve(bad, "paper")
    assert hc.other_scale_problems(raw, "quick") == []


def test_a_typo_in_a_network_spec_names_the_spec_and_the_word(raw):
    message = error_of(raw, lambda c: c["algorithms"]["td3"]["actor"].update(hiden=[8]))
    assert "'algorithms.td3.actor'" in message and "'hiden' was unexpected" in message
    assert "expected" not in message.replace("was unexpected", "")  # not another type's branch


@pytest.mark.parametrize("change, key, words", [
    (lambda c: c["envs"]["ks"]["kwargs"].update(dt="0.1"), "envs.ks.kwargs", "dt='0.1' is invalid: must be a number"),
    (lambda c: c["envs"]["gyre"]["eval_kwargs"].update(max_steps=0), "envs.gyre.eval_kwargs", "max_steps=0"),
    (lambda c: c["cases"]["gyre"]["reset"].update(muu=0.2), "cases.gyre.reset", "muu"),
    (lambda c: c["envs"]["ks"]["kwargs"].pop("dt"), "envs.ks.kwargs", "missing ['dt']"),
    (lambda c: c["cases"]["ks"]["reset"].update(mu=0.9), "cases.ks.reset", "within [-0.25, 0.25]"),
    (lambda c: c["algorithms"].update(td4=c["algorithms"]["td3"]), "algorithms.td4", "unknown agent name 'td4'"),
    (lambda c: c["cases"]["gyre"]["reset"].pop("target"), "cases.gyre.reset", "needs ['target'] pinned"),
    (lambda c: c["envs"]["ks"].update({"class": "hypember.envs.gyre:GyreVecEnv"}), "envs.ks.class",
     "whose name is 'ks'"),
    (lambda c: c["envs"]["ks"].update({"class": "hypember.envs.ks:KSSolver"}), "envs.ks.class",
     "a BatchedEnv subclass"),
    (lambda c: c["envs"]["ks"].update({"class": "hypember.envs.nowhere:KSVecEnv"}), "envs.ks.class", "nowhere"),
    (lambda c: c["algorithms"]["td3"].update(critic={"type": "hyper", "trunk": [8], "blocks": 0, "generated": [4]}),
     "algorithms.td3", "'critic.type': td3 trains a 'mlp' network"),
])
def test_what_only_the_code_can_check_is_checked_before_any_job(raw, change, key, words):
    bad = copy.deepcopy(raw)
    change(bad)
    with pytest.raises(hc.ConfigError) as info:
        jobs.preflight(hc.resolve(bad))
    assert f"'{key}'" in str(info.value) and words in str(info.value)


# Values at and past the limits of each kind of key, with the expected verdict: the schema
# (config.yaml) and the agents' own checks (hypember.agents.make) must both give it. What only
# the agents check (log_std_bounds and stretch ordered, finite numbers, the network types an
# agent allows) is left to jobs.preflight, which runs them before any job.
LIMITS = [
    ("td3", ("actor_lr",), 1.0, True), ("td3", ("actor_lr",), 1.5, False),
    ("td3", ("critic_lr",), 0.0, False), ("td3", ("gamma",), 1.0, True), ("td3", ("tau",), 0.0, False),
    ("td3", ("policy_delay",), 0, False), ("td3", ("explore_noise",), -0.1, False),
    ("td3", ("actor", "hidden"), [], True),
    ("sunrise", ("alpha_lr",), 0.0, True), ("sunrise", ("alpha_lr",), 2.0, False),
    ("sunrise", ("ensemble_size",), 1, False), ("sunrise", ("bellman_temperature",), 0.0, True),
    ("sunrise", ("bellman_temperature",), -1.0, False), ("sunrise", ("init_alpha",), 0.0, False),
    ("sunrise", ("ucb_eta",), -0.5, False),
    ("hyperl", ("actor", "generated"), [], True), ("hyperl", ("actor", "trunk"), [], False),
    ("hyperl", ("actor", "blocks"), -1, False),
    ("polyl0_td3", ("actor", "degree"), 3, True), ("polyl0_td3", ("actor", "degree"), 4, False),
    ("polyl0_td3", ("actor", "drop_rate"), 1.0, False), ("polyl0_td3", ("actor", "temperature"), 0.0, False),
    ("polyl0_td3", ("actor", "l0_penalty"), -0.1, False),
    ("polyl0_td3", ("actor", "adamw_weight_decay"), 0.0, True),
    ("polyl0_td3", ("actor", "adamw_weight_decay"), -0.01, False),
    ("td3", ("target_noise",), 0.0, True), ("td3", ("target_noise",), -0.1, False),
    ("td3", ("noise_clip",), -0.5, False),
    ("sunrise", ("target_delay",), 1, True), ("sunrise", ("target_delay",), 0, False),
    ("sunrise", ("target_delay",), 2.0, False), ("hypember", ("policy_delay",), 0, False),
    ("hypember", ("policy_delay",), 3, True),
]


@pytest.mark.parametrize("algo, path, value, accepted", LIMITS)
def test_schema_and_agents_give_the_same_verdict_on_every_limit(raw, algo, path, value, accepted):
    from hypember.agents.common import validate_hparams

    bad = copy.deepcopy(raw)
    spec = bad["algorithms"][algo]
    for key in path[:-1]:
        spec = spec[key]
    spec[path[-1]] = value
    try:
        hc.resolve(bad, "paper")  # the scale without overrides: both see the changed value
        schema_accepts = True
    except hc.ConfigError:
        schema_accepts = False
    try:
        validate_hparams(algo, hc.agent_hparams(hc.resolve(bad, "paper", check_schema=False), algo, seed=0, env="ks"))
        agent_accepts = True
    except ValueError:
        agent_accepts = False
    assert (schema_accepts, agent_accepts) == (accepted, accepted)


def test_an_agents_family_is_its_registry_entrys_not_a_config_value(raw):
    message = error_of(raw, lambda c: c["algorithms"]["td3"].update(family="sunrise"))
    assert "'algorithms.td3.family'" in message and "registry entry's ('td3'" in message
    bad = copy.deepcopy(raw)  # complete and consistent, but not what the name td3 means
    bad["algorithms"]["td3"] = copy.deepcopy(raw["algorithms"]["sunrise"])
    message = error_of(bad, lambda c: None)
    assert "'algorithms.td3'" in message and "explore_noise" in message  # a TD3's keys are missing


def test_scales_resolve_and_only_override(raw):
    paper, smoke = hc.resolve(raw, "paper"), hc.resolve(raw, "smoke")
    assert paper["training"]["episodes"] == {"ks": 1000, "gyre": 5000}
    assert len(paper["training"]["seeds"]) == 5
    assert paper["algorithms"]["hypember"]["actor"]["trunk"] == [256, 512, 1024]
    assert smoke["algorithms"]["hypember"]["actor_lr"] == paper["algorithms"]["hypember"]["actor_lr"]
    assert smoke["algorithms"]["hypember"]["actor"]["trunk"] == [32]
    assert "scales" not in smoke and smoke["scale"] == "smoke"


def test_jobs_carry_only_what_they_depend_on(raw):
    config = hc.resolve(raw, "smoke")
    before = hc.train_job(config, "ks", "td3", 0)
    changed = copy.deepcopy(config)
    changed["algorithms"]["sunrise"]["actor_lr"] = 0.5
    changed["robustness"]["levels"] = [0.0, 0.1]
    assert hc.train_job(changed, "ks", "td3", 0) == before
    assert hc.train_job(changed, "ks", "sunrise", 0) != hc.train_job(config, "ks", "sunrise", 0)
    assert hc.sweep_job(changed, "ks", "td3", 0, "combined") != hc.sweep_job(config, "ks", "td3", 0, "combined")
    assert hc.case_job(changed, "ks", "hyperl") == hc.case_job(config, "ks", "hyperl")
    assert before["agent"]["seed"] == 0 and before["agent"]["threads"] == 1


def test_a_per_environment_hyperparameter_reaches_only_that_environments_jobs(raw):
    config = hc.resolve(raw, "smoke")
    config["algorithms"]["hypember"]["obs_squash"] = {"gyre": 3.0}
    assert hc.train_job(config, "gyre", "hypember", 0)["agent"]["obs_squash"] == 3.0
    assert hc.train_job(config, "ks", "hypember", 0) == hc.train_job(hc.resolve(raw, "smoke"), "ks", "hypember", 0)
    hp = hc.agent_hparams(config, "sunrise", seed=5, env="gyre")
    assert hp["seed"] == 5 and hp["gamma"] == config["agent_defaults"]["gamma"]
    assert hp["ensemble_size"] == config["algorithms"]["sunrise"]["ensemble_size"]


def test_selections(raw):
    config = hc.resolve(raw, "paper")
    assert hc.selections(config, "td3") == ["mean"]
    assert hc.selections(config, "hypember") == ["mean", "ua_0", "ua_0.25", "ua_0.5", "ua_1"]
    assert hc.case_job(config, "ks", "hypember")["selection"] == "ua_0.25"


def test_notebook_hash_ignores_outputs_and_metadata(tmp_path):
    source = hc.project_root() / "notebooks" / "train.ipynb"
    nb = json.loads(source.read_text())
    copy_path = tmp_path / "train.ipynb"
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            cell["outputs"], cell["execution_count"] = [{"output_type": "stream", "name": "stdout", "text": "x"}], 7
    nb["metadata"]["widgets"] = {"saved": "in JupyterLab"}
    copy_path.write_text(json.dumps(nb))
    assert hc.notebook_code_hash(copy_path) == hc.notebook_code_hash(source)
    code_cells = [c for c in nb["cells"] if c["cell_type"] == "code"]
    code_cells[-1]["source"] = "print('changed')"
    copy_path.write_text(json.dumps(nb))
    assert hc.notebook_code_hash(copy_path) != hc.notebook_code_hash(source)


def test_every_registered_name_has_one_display_name_and_the_figures_use_it():
    from hypember import registry
    from hypember.figures import label

    names = [*registry.AGENTS, *registry.REFERENCES]
    assert len({label(n) for n in names}) == len(names)
    assert label("hypember") == "HypEMBER" and label("zero") == "zero action" and label("mine") == "mine"


def test_a_scale_can_be_based_on_another(raw):
    long, quick = hc.resolve(raw, "long"), hc.resolve(raw, "quick")
    overlay = {k: v for k, v in raw["scales"]["long"].items() if k != "base"}
    # long is quick with long's own overrides on top, and nothing else changed
    assert {k for k in long if long[k] != quick[k]} == {"scale"} | set(overlay)
    assert {k for k in long["training"] if long["training"][k] != quick["training"][k]} == set(overlay["training"])
    assert long["training"]["episodes"] == overlay["training"]["episodes"] != quick["training"]["episodes"]
    for algo, changed in overlay.get("algorithms", {}).items():
        assert long["algorithms"][algo] == {**quick["algorithms"][algo], **changed}
    for base, key in (("huge", "scales.long.base"), ("long", "scales.long.base")):
        bad = copy.deepcopy(raw)
        bad["scales"]["long"]["base"] = base
        with pytest.raises(hc.ConfigError, match=key):
            hc.resolve(bad, "long")


def test_a_subset_keeps_only_its_environments_and_algorithms_and_their_maps(raw):
    wide = hc.resolve(raw, "wide")
    assert list(wide["envs"]) == ["ks"] and list(wide["algorithms"]) == ["sunrise", "hypember", "hyperl"]
    assert set(wide["training"]["episodes"]) == {"ks"} and set(wide["references"]["classical"]) == {"ks"}
    assert wide["cases"]["ks"]["algos"] == ["hypember", "sunrise", "hyperl"] and "gyre" not in wide["cases"]
    explore = hc.resolve(raw, "explore")
    assert explore["cases"]["ks"]["algos"] == ["hyperl"]   # the case list cut to the subset
    # the jobs of a subset are its base's but for what the scale changes: long's evaluation
    long = hc.resolve(raw, "long")
    assert hc.sweep_job(wide, "ks", "hyperl", 0, "measurement") == {
        **hc.sweep_job(long, "ks", "hyperl", 0, "measurement"), "scale": "wide"}


def test_a_subset_naming_what_does_not_exist_names_the_key(raw):
    message = error_of(raw, lambda c: c["subset"].update(algorithms=["td3", "td4"]))
    assert "subset.algorithms" in message and "td4" in message


def test_a_device_this_machine_lacks_is_named_before_any_job(raw, monkeypatch):
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    config = hc.resolve({**raw, "runtime": {**raw["runtime"], "device": "cuda"}}, "smoke")
    with pytest.raises(hc.ConfigError, match=r"runtime\.device.*no CUDA device is available"):
        jobs.preflight(config)
