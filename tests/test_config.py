"""config.yaml: schema errors name their key, scales only override, jobs get their own slice."""
import copy
import json

import pytest
import yaml

from hypember import config as hc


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
    (lambda c: c["algorithms"].update(td4=c["algorithms"]["td3"]), "algorithms"),
    (lambda c: c["algorithms"]["td3"].update(actor_lr="fast"), "algorithms.td3.actor_lr"),
    (lambda c: c["algorithms"]["sunrise"].update(actorlr=1e-3), "algorithms.sunrise"),
    (lambda c: c["algorithms"]["td3"]["actor"].update(hidden=[0, 8]), "algorithms.td3.actor.hidden.0"),
    (lambda c: c["algorithms"]["sunrise"].pop("ucb_eta"), "algorithms.sunrise"),
    (lambda c: c["training"].update(seeds=[]), "training.seeds"),
    (lambda c: c["cases"]["ks"].update(algos=["td4"]), "cases.ks.algos.0"),
    (lambda c: c["report"].update(training_reward_last=0), "report.training_reward_last"),
    (lambda c: c.update(scale="huge"), "scale"),
    (lambda c: c["scales"]["smoke"]["training"].update(seedz=[1]) or c.update(scale="smoke"),
     "scales.smoke.training.seedz"),
    (lambda c: c["scales"]["smoke"]["robustness"].update(levels=[2.0]) or c.update(scale="smoke"),
     "robustness.levels.0"),
])
def test_bad_config_names_the_key(raw, change, key):
    assert f"'{key}'" in error_of(raw, change)


def test_wrong_family_is_rejected_before_any_job(raw):
    message = error_of(raw, lambda c: c["algorithms"]["td3"].update(family="sunrise"))
    assert "algorithms.td3" in message  # the schema: a sunrise's keys are missing
    bad = copy.deepcopy(raw)  # complete and consistent, but not what the name td3 means
    bad["algorithms"]["td3"] = copy.deepcopy(raw["algorithms"]["sunrise"])
    with pytest.raises(hc.ConfigError) as info:
        hc.check(hc.resolve(bad))
    assert "'algorithms.td3'" in str(info.value) and "'family' must be 'td3'" in str(info.value)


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


def test_schema_knows_exactly_the_agents_the_package_builds():
    from hypember import agents
    from hypember.figures import AGENT_LABELS

    schema = yaml.safe_load((hc.project_root() / hc.SCHEMA).read_text())
    names = set(agents.NAMES)
    assert set(schema["$defs"]["algo_name"]["enum"]) == names == set(AGENT_LABELS) == set(agents.NETWORKS)
