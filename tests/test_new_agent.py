"""A sixth agent, registered here, carried through the smoke pipeline by one registry entry and its
config block: a TD3 variant (a smaller TD3), which needs no code of its own. config.yaml's
`plugins:` names this module, which every job imports (through PYTHONPATH: this folder) before it
builds anything; nothing in hypember or the workflow knows the agent, and it lands in every table
and figure of the run.
"""
from __future__ import annotations

import copy

import pandas as pd
import pytest
import xarray as xr
import yaml

from hypember import registry

NAME, LABEL = "td3_small", "TD3-small"
registry.register(NAME, registry.AgentSpec(family="td3", actor="mlp", critic="mlp", label=LABEL))


def sixth_agent_config(raw: dict) -> dict:
    """config.yaml with the sixth agent, on KS only, at the smoke scale."""
    cfg = copy.deepcopy(raw)
    cfg["scale"], cfg["plugins"] = "smoke", [__name__]
    small = {"actor": {"type": "mlp", "hidden": [16, 16]}, "critic": {"type": "mlp", "hidden": [16, 16]}}
    cfg["algorithms"][NAME] = {**copy.deepcopy(cfg["algorithms"]["td3"]), **small}
    cfg["cases"]["ks"]["algos"] = [NAME]
    cfg["scales"]["smoke"]["subset"] = {"envs": ["ks"], "algorithms": [NAME]}  # alone: a short run
    return cfg


@pytest.mark.slow
def test_a_sixth_agent_runs_through_the_smoke_pipeline_into_every_table_and_figure(tmp_path):
    from conftest import ROOT, run_with_config

    config = sixth_agent_config(yaml.safe_load((ROOT / "config.yaml").read_text()))
    results = run_with_config(tmp_path / "project", config)
    for cube in ("training", "robustness", "cases_ks"):
        ds = xr.load_dataset(results / "cubes" / f"{cube}.nc", engine="h5netcdf")
        assert NAME in ds["algo"].values, cube
    robustness = xr.load_dataset(results / "cubes" / "robustness.nc", engine="h5netcdf")
    assert robustness["return"].sel(algo=NAME, selection="mean").notnull().all()
    tables = results / "tables"
    assert LABEL in set(pd.read_csv(tables / "robustness.csv")["agent"])   # the robustness figures' data
    for name in ("training_ks.md", "cases_ks.md", "hyperparameters.md"):
        assert LABEL in (tables / name).read_text(), name                   # by its registered name
    figures = {p.name for p in (results / "figures").iterdir()}
    assert {"training_ks.png", "robustness_ks_measurement.png", f"ks_case_{NAME}.png"} <= figures
