"""REPRODUCTION.md's numbers script on the committed quick cubes: its goal table against the same
numbers computed here directly from the robustness cube."""
import subprocess
import sys

import numpy as np
import xarray as xr

from hypember import config as hc

AGENTS = ["td3", "hyperl", "polyl0_td3", "sunrise", "hypember"]


def goal_rows(scale: str) -> dict[str, list[str]]:
    out = subprocess.run([sys.executable, "workflow/scripts/reproduction.py", "--scale", scale],
                         cwd=hc.project_root(), capture_output=True, text=True, check=True).stdout
    table = out.split("### Goals")[1].split("\n\n")[1].splitlines()[2:]
    return {cells[0]: cells[1:] for cells in
            ([c.strip() for c in row.strip("|").split("|")] for row in table)}


def test_the_goal_table_states_the_cubes_best_agent_its_ratio_and_the_seeds_beating_zero():
    config = hc.load(scale="quick")
    rob = xr.load_dataset(hc.project_root() / "results/quick/cubes/robustness.nc", engine="h5netcdf")
    rows = goal_rows("quick")
    assert set(rows) == set(rob["env"].values)
    for env, cells in rows.items():
        at0 = rob["return"].sel(env=env, scenario="measurement", level=0.0)
        mean = {a: float(at0.sel(algo=a, selection=hc.headline_selection(config, a)).mean())
                for a in AGENTS}
        ref = {r: float(at0.sel(algo=r, selection="mean", seed=0).mean()) for r in ("zero", "classical")}
        best = max(mean, key=mean.get)
        ratio = mean[best] / ref["classical"]
        assert cells[1] == f"{ratio:.2f}x"
        assert cells[3] == ("**yes**" if ratio <= config["report"]["goal"]["within_classical"]
                            and (env == "ks" or float(rob["success"].sel(
                                env=env, scenario="measurement", level=0.0, algo=best,
                                selection=hc.headline_selection(config, best)).mean()) >= 0.9)
                            else "no")
        assert cells[4].startswith("**yes**" if mean["hyperl"] > mean["td3"] else "no")
        seeds = np.concatenate([at0.sel(algo=a, selection=hc.headline_selection(config, a))
                                .mean("episode").values for a in AGENTS])
        assert cells[6].startswith(f"{int((seeds > ref['zero']).sum())} / {len(seeds)}")
