"""Result schema: CF attributes, provenance, atomic writes, string coords, merging into cubes."""

import json

import numpy as np
import pytest
import xarray as xr

from hypember import cube

CONFIG = {"scale": "smoke", "runtime": {"device": "cpu"}, "training": {"batch_size": 32}}


def training_log(env, algo, seed, episodes):
    rng = np.random.default_rng(seed)
    ds = xr.Dataset({"return": ("episode", rng.normal(size=episodes)),
                     "length": ("episode", np.full(episodes, 60, dtype=np.int64)),
                     "critic_loss": ("episode", rng.random(episodes))},
                    coords={"episode": np.arange(episodes)})
    return ds.assign_coords(env=env, algo=algo, seed=seed)


def sweep_result(env, algo, seed, scenario, selections):
    levels, episodes = [0.0, 0.2, 0.4], 2
    shape = (len(levels), len(selections), episodes)
    ds = xr.Dataset({"return": (("level", "selection", "episode"), np.random.default_rng(seed).normal(size=shape)),
                     "success": (("level", "selection", "episode"), np.ones(shape, dtype=bool))},
                    coords={"level": levels, "selection": selections, "episode": np.arange(episodes)})
    ds.attrs.update(env=env, algo=algo, seed=seed, scenario=scenario)
    return ds


def test_write_sets_cf_and_provenance(tmp_path):
    path = cube.write(training_log("gyre", "td3", 0, 4), tmp_path / "a" / "b" / "seed0.nc",
                      config=CONFIG, title="test", wall_time_s=1.5)
    ds = cube.read(path)
    assert ds.attrs["Conventions"] == "CF-1.8" and ds.attrs["title"] == "test"
    assert ds.attrs["source"].startswith("hypember ") and "git " in ds.attrs["source"]
    assert "UTC" in ds.attrs["history"] or ds.attrs["history"].split()[0].endswith("Z")
    assert json.loads(ds.attrs["config"]) == CONFIG
    assert ds.attrs["config_hash"] == cube.config_hash(CONFIG) and len(ds.attrs["config_hash"]) == 16
    assert ds.attrs["scale"] == "smoke" and ds.attrs["device"] == "cpu" and ds.attrs["wall_time_s"] == 1.5
    for key in ("hypember_version", "git_commit", "torch_version", "numpy_version"):
        assert ds.attrs[key]
    for name in ("return", "length", "critic_loss", "episode"):
        assert ds[name].attrs["long_name"] and "units" in ds[name].attrs
    assert ds["length"].dtype == np.int64
    assert not list(tmp_path.glob("a/b/.*tmp")), "temporary file left behind"


def test_existing_attributes_are_kept(tmp_path):
    ds = training_log("ks", "td3", 0, 3)
    ds["return"].attrs.update(long_name="custom", units="J")
    out = cube.read(cube.write(ds, tmp_path / "x.nc"))
    assert out["return"].attrs["long_name"] == "custom" and out["return"].attrs["units"] == "J"


def test_string_coords_round_trip(tmp_path):
    ds = sweep_result("ks", "hypember", 1, "measurement", ["mean", "ua_0.25"])
    out = cube.read(cube.write(ds.assign_coords(algo="hypember"), tmp_path / "s.nc"))
    assert out["selection"].dtype.kind == "U" and list(out["selection"].values) == ["mean", "ua_0.25"]
    assert out["algo"].dtype.kind == "U" and out["algo"].item() == "hypember"
    assert out["success"].dtype == bool


def test_read_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.nc"):
        cube.read(tmp_path / "missing.nc")
    bad = tmp_path / "bad.nc"
    bad.write_bytes(b"not a netcdf file")
    with pytest.raises(OSError, match="bad.nc.*delete"):
        cube.read(bad)


def test_merge_training_cube(tmp_path):
    paths = []
    for env in ("ks", "gyre"):
        for algo in ("td3", "hypember"):
            for seed in (0, 1):
                log = training_log(env, algo, seed, {"ks": 3, "gyre": 5}[env])
                if algo == "hypember":  # another agent family reports other losses
                    log["alpha_loss"] = log["critic_loss"] * 2
                paths.append(cube.write(log, tmp_path / env / algo / f"seed{seed}.nc", wall_time_s=2.0))
    merged = cube.merge(paths)
    assert np.isnan(merged["alpha_loss"].sel(algo="td3")).all()
    assert np.isfinite(merged["alpha_loss"].sel(env="gyre", algo="hypember")).all()
    assert merged["return"].dims == ("env", "algo", "seed", "episode")
    assert merged.sizes == {"env": 2, "algo": 2, "seed": 2, "episode": 5}
    assert np.isnan(merged["return"].sel(env="ks", episode=4)).all()
    original = cube.read(paths[-1])
    np.testing.assert_array_equal(merged["return"].sel(env="gyre", algo="hypember", seed=1), original["return"])
    out = cube.read(cube.write(merged, tmp_path / "cubes" / "training.nc", config=CONFIG))
    assert set(out["env"].values) == {"ks", "gyre"} and out["env"].dtype.kind == "U"
    assert json.loads(out.attrs["config"]) == CONFIG and "wall_time_s" not in out.attrs


def test_a_merged_cube_keeps_each_jobs_commit_and_cpu(tmp_path):
    """A run in parts: the jobs of one cube may come from other commits and machines."""
    paths = []
    for seed, (commit, cpu) in enumerate([("aaa", "CPU one"), ("bbb", "CPU two")]):
        path = cube.write(training_log("gyre", "td3", seed, 3), tmp_path / f"seed{seed}.nc")
        ds = cube.read(path)
        ds.attrs.update(git_commit=commit, cpu_model=cpu)
        ds.to_netcdf(path, engine=cube.ENGINE)
        paths.append(path)
    out = cube.read(cube.write(cube.merge(paths), tmp_path / "training.nc"))
    assert out["job_git_commit"].sel(env="gyre", algo="td3").values.tolist() == ["aaa", "bbb"]
    assert out["job_cpu_model"].sel(seed=1).item() == "CPU two"
    assert out.attrs["git_commit"] == cube.git_commit()  # the merge job's own


def test_merge_robustness_cube(tmp_path):
    paths = []
    for algo, selections in (("td3", ["mean"]), ("hypember", ["mean", "ua_0.0", "ua_0.25"])):
        for scenario in ("measurement", "combined"):
            for seed in (0, 1):
                paths.append(cube.write(sweep_result("gyre", algo, seed, scenario, selections),
                                        tmp_path / f"{algo}_{seed}_{scenario}.nc"))
    merged = cube.merge(paths)
    assert merged["return"].dims == ("env", "algo", "seed", "scenario", "level", "selection", "episode")
    assert merged.sizes["selection"] == 3 and merged.sizes["scenario"] == 2
    assert np.isnan(merged["return"].sel(algo="td3", selection="ua_0.25")).all()
    assert (merged["success"].sel(algo="hypember") == 1).all()
    assert "algo" not in merged.attrs and merged.attrs["Conventions"] == "CF-1.8"


def test_a_file_that_stands_for_every_seed_merges_with_single_seed_files(tmp_path):
    """A reference controller's sweep is one evaluation broadcast over the training seeds."""
    paths = [cube.write(sweep_result("gyre", "td3", seed, "measurement", ["mean"]), tmp_path / f"td3_{seed}.nc")
             for seed in (0, 1, 2)]
    ref = sweep_result("gyre", "zero", 0, "measurement", ["mean"])
    del ref.attrs["seed"]
    ref = ref.expand_dims(seed=[0, 1, 2])
    paths.append(cube.write(ref, tmp_path / "zero.nc"))
    merged = cube.merge(paths)
    assert list(merged["seed"].values) == [0, 1, 2] and set(merged["algo"].values) == {"td3", "zero"}
    np.testing.assert_array_equal(merged["return"].sel(algo="zero").values, ref["return"].values[None, :, None])


def test_paper_order_puts_a_users_own_agent_last_and_keeps_its_name():
    from hypember.figures import in_order, label

    assert in_order(["mine", "hypember", "td3", "sunrise"]) == ["td3", "sunrise", "hypember", "mine"]
    assert in_order(["combined", "ideal"], ("ideal", "measurement", "combined")) == ["ideal", "combined"]
    assert (label("polyl0_td3"), label("mine")) == ("PolyL0-TD3", "mine")


def test_training_reward_is_each_seeds_mean_over_its_last_episodes():
    from hypember.figures import training_reward

    returns = xr.DataArray(np.arange(40.0).reshape(2, 20), dims=("seed", "episode"))
    per_seed, last = training_reward(returns, 0.1)  # the last 2 of 20 episodes
    assert last == 2 and per_seed.values.tolist() == [18.5, 38.5]
    per_seed, last = training_reward(returns.isel(episode=slice(0, 4)), 0.1)  # at least one
    assert last == 1 and per_seed.values.tolist() == [3.0, 23.0]


def test_evidence_being_added_does_not_make_a_commit_dirty_but_code_changes_do(tmp_path, monkeypatch):
    import subprocess

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    (tmp_path / "reference" / "long").mkdir(parents=True)
    (tmp_path / "reference" / "long" / "cube.nc").write_text("old")
    (tmp_path / "code.py").write_text("x = 1\n")
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "init")
    monkeypatch.setattr(cube, "ROOT", tmp_path)

    def commit():
        cube.git_commit.cache_clear()
        return cube.git_commit()

    clean = commit()
    assert len(clean) == 40 and not clean.endswith("-dirty")
    (tmp_path / "reference" / "long" / "cube.nc").write_text("a sitting's jobs, added")
    (tmp_path / "untracked.txt").write_text("")
    assert commit() == clean
    (tmp_path / "code.py").write_text("x = 2\n")
    assert commit() == clean + "-dirty"
    cube.git_commit.cache_clear()
