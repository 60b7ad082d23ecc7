"""Walker speeds sampled per variant: stored with the obstacle state, exported, exact labels
(a standing walker's are the same at every step), older datasets read at 0.3 m/s."""

import shutil

import numpy as np
import pytest
import yaml

from npfield_ros1.config import ConfigError
from npfield_ros1.dataset import DatasetConfig, PotentialDataset, generate
from npfield_ros1.dataset.config import SpeedConfig
from npfield_ros1.dataset.export import export

from helpers import ARM, FOLDED

SPEEDS = {"values": [0.0, 1.4], "weights": [0.4, 0.3], "uniform": [0.0, 1.5]}


@pytest.fixture(scope="module")
def speed_data(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("speeds")
    fp = tmp / "footprints.yaml"
    fp.write_text(yaml.safe_dump({"footprints": {"husky_folded": FOLDED, "husky_arm": ARM}}))
    recipe = tmp / "d.yaml"
    recipe.write_text(yaml.safe_dump({
        "seed": 5, "num_submaps": 6, "stress_submaps": 1, "workers": 1, "footprints_file": str(fp),
        "obstacle_speeds": SPEEDS, "sources": [{"kind": "office", "count": 1, "size_m": 10.0}]}))
    generate(DatasetConfig.from_yaml(recipe), tmp / "data", progress=False)
    return PotentialDataset(tmp / "data")


def test_speeds_stored_per_direction_and_tracks_follow_them(speed_data):
    ds = speed_data
    dt = ds.config["obstacle"]["dt"]
    seen = []
    for i in range(len(ds)):
        obs = ds.get("obstacles", i)  # (D, H+1, 4)
        assert obs.shape[-1] == 4
        for d in range(obs.shape[0]):
            v = obs[d, :, 3]
            assert np.all(v == v[0]) and 0.0 <= v[0] <= 1.5
            step = np.hypot(*np.diff(obs[d, :, :2], axis=0).T)
            np.testing.assert_allclose(step, v[0] * dt, atol=1e-5)
            seen.append(float(v[0]))
        rev = ds.stress("obstacles", i) if i in ds.stress_ids else None
        if rev is not None:
            np.testing.assert_allclose(rev[..., 3], obs[..., 3])
    seen = np.array(seen)
    assert (seen == 0.0).any() and (np.abs(seen - 1.4) < 1e-6).any()
    assert ((seen > 0) & (np.abs(seen - 1.4) > 1e-6)).any()  # the uniform part


def test_standing_walker_has_the_same_labels_at_every_step(speed_data):
    ds = speed_data
    hz = ds.config["obstacle"]["horizon"]
    found = 0
    for i in range(len(ds)):
        obs, labels = ds.get("obstacles", i), ds.get("labels", i)
        for d in np.flatnonzero(obs[:, 0, 3] == 0.0):
            block = labels[1 + d * hz:1 + (d + 1) * hz]  # (H, F, C, P)
            assert np.array_equal(block, np.broadcast_to(block[:1], block.shape))
            found += 1
    assert found > 0


def test_speed_round_trips_through_export(speed_data, tmp_path):
    ds = speed_data
    n = export(ds.root, tmp_path / "t.npy", split="all", limit=1)  # the CSV writer shares submap_rows
    rows = np.load(tmp_path / "t.npy")
    assert len(rows) == n
    for i in (0,):
        obs = ds.get("obstacles", i)
        for d in range(obs.shape[0]):
            sel = rows[(rows["submap_id"] == i) & (rows["direction"] == d)]
            np.testing.assert_array_equal(np.unique(sel["obs_speed"]), [obs[d, 0, 3]])
    assert np.isnan(rows[rows["step"] == 0]["obs_speed"]).all()


def test_dataset_without_speeds_reads_as_0p3(speed_data, tmp_path):
    """A dataset written before speeds were sampled stores (x, y, heading)."""
    old = tmp_path / "old"
    shutil.copytree(speed_data.root, old)
    f = old / "shard_000_obstacles.npy"
    np.save(f, np.load(f)[..., :3])
    obs = PotentialDataset(old).get("obstacles", 0)
    assert obs.shape[-1] == 4 and np.all(obs[..., 3] == np.float32(0.3))
    np.testing.assert_array_equal(obs[..., :3], speed_data.get("obstacles", 0)[..., :3])


def test_speed_config_validation_and_distribution():
    with pytest.raises(ConfigError, match="same length"):
        SpeedConfig(values=[0.0], weights=[0.5, 0.5])
    with pytest.raises(ConfigError, match="at most 1"):
        SpeedConfig(values=[0.0, 0.3], weights=[0.6, 0.6])
    with pytest.raises(ConfigError, match="uniform"):
        SpeedConfig(uniform=[1.0, 0.5])
    cfg = DatasetConfig.from_yaml(__import__("helpers").REPO / "config" / "dataset.yaml")
    v = cfg.obstacle_speeds.sample(np.random.default_rng(0), 20000)
    for b, w in zip(cfg.obstacle_speeds.values, cfg.obstacle_speeds.weights):
        assert abs(np.mean(v == b) - w) < 0.015, b
    assert v.min() >= 0.0 and v.max() <= 1.5
