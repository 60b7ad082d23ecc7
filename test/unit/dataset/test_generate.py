import math

import numpy as np
import pytest

from npfield_ros1.dataset import DatasetConfig, DatasetError, PotentialDataset, generate
from npfield_ros1.dataset.export import ROW_DTYPE, export
from npfield_ros1.dataset.show import show
from npfield_ros1.geometry import points_in_polygon, rectangle_polygon

from helpers import brute_footprint_potential


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ds")
    recipe = _recipe(tmp)
    out = tmp / "data"
    stats = generate(DatasetConfig.from_yaml(recipe), out, progress=False)
    return PotentialDataset(out), stats, recipe


def _recipe(tmp):
    import yaml

    from helpers import ARM, FOLDED

    fp = tmp / "footprints.yaml"
    fp.write_text(yaml.safe_dump({"footprints": {"husky_folded": FOLDED, "husky_arm": ARM}}))
    cfg = {
        "seed": 7, "num_submaps": 12, "shard_submaps": 5, "stress_submaps": 2, "workers": 2,
        "footprints_file": str(fp),
        "sources": [{"kind": "city", "count": 1, "size_m": 12.8}, {"kind": "office", "count": 1, "size_m": 12.8}],
    }
    path = tmp / "dataset.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_layout_and_counts(dataset):
    ds, stats, _ = dataset
    assert len(ds) == 12 and stats["labels"] == 12 * 31 * 2 * 2500 * 10
    assert ds.get("labels", 11).shape == (31, 2, 2500, 10)
    assert ds.get("frames", 0).shape == (3, 11, 50, 50)
    assert ds.manifest["counts"]["variants"] == 31
    ds.verify()


def test_splits_disjoint_by_submap(dataset):
    ds = dataset[0]
    tr, va, te = (set(ds.split(s)) for s in ("train", "val", "test"))
    assert not (tr & va) and not (tr & te) and not (va & te)
    assert tr | va | te == set(range(len(ds)))
    assert set(ds.split("stress")) <= te and len(ds.split("stress")) == 2


def test_labels_equal_definition_at_stored_poses(dataset, rng):
    ds = dataset[0]
    names = list(ds.footprints)
    xy = ds.cell_centres()
    for _ in range(60):
        i, v, f = int(rng.integers(len(ds))), int(rng.integers(31)), int(rng.integers(2))
        c, p = int(rng.integers(2500)), int(rng.integers(10))
        if rng.random() < 0.5:  # bias towards cells near obstacles, where labels vary most
            near = np.nonzero(ds.labels(i)[v, f, :, p] > 0.4)[0]
            c = int(near[rng.integers(len(near))]) if len(near) else c
        grid = ds.get("submaps", i) if v == 0 else ds.get("frames", i)[(v - 1) // 10, (v - 1) % 10 + 1]
        pose = (xy[c, 0], xy[c, 1], float(ds.get("theta", i)[c, p]))
        want = brute_footprint_potential(grid, 0.1, ds.footprints[names[f]], pose)
        assert abs(ds.labels(i)[v, f, c, p] - want) <= ds.manifest["label_encoding"]["max_abs_error"] + 1e-7


def test_obstacle_rendering(dataset):
    ds = dataset[0]
    cfg = ds.config["obstacle"]
    rect = rectangle_polygon(cfg["length"], cfg["width"])
    for i in range(len(ds)):
        obs, frames, base = ds.get("obstacles", i), ds.get("frames", i), ds.get("submaps", i)
        # k = 0 lies in free space; positions advance by speed * dt along the heading.
        for d in range(3):
            step = np.diff(obs[d, :, :2], axis=0)
            np.testing.assert_allclose(np.hypot(step[:, 0], step[:, 1]), cfg["speed"] * cfg["dt"], atol=1e-5)
            np.testing.assert_allclose(np.arctan2(step[:, 1], step[:, 0]), math.atan2(math.sin(obs[d, 0, 2]), math.cos(obs[d, 0, 2])), atol=1e-4)
            for k in (0, 5, 10):
                added = (frames[d, k] == 100) & (base != 100)
                xy = ds.cell_centres().reshape(50, 50, 2)
                dx, dy = xy[..., 0] - obs[d, k, 0], xy[..., 1] - obs[d, k, 1]
                c, s = math.cos(obs[d, k, 2]), math.sin(obs[d, k, 2])
                inside = points_in_polygon(np.stack([c * dx + s * dy, -s * dx + c * dy], -1), rect)
                assert np.array_equal(added, inside & (base != 100))
                if k == 0:
                    assert not ((base >= 50) | (base < 0))[inside].any()
    # directions are evenly spaced
    obs = ds.get("obstacles", 0)
    gaps = np.diff(np.unwrap(obs[:, 0, 2]))
    np.testing.assert_allclose(np.mod(gaps, 2 * math.pi), 2 * math.pi / 3, atol=1e-5)


def test_stress_set_reverses_direction(dataset):
    ds = dataset[0]
    i = ds.split("stress")[0]
    fwd, rev = ds.get("obstacles", i), ds.stress("obstacles", i)
    np.testing.assert_allclose(rev[:, 0, :2], fwd[:, 0, :2])
    np.testing.assert_allclose(rev[:, 1:, :2] - rev[:, :1, :2], -(fwd[:, 1:, :2] - fwd[:, :1, :2]), atol=1e-5)
    assert ds.stress("labels", i).shape == (30, 2, 2500, 10)
    with pytest.raises(DatasetError, match="stress set"):
        ds.stress("labels", ds.split("train")[0])


def test_deterministic_by_seed_and_worker_count(dataset, tmp_path):
    ds, _, recipe = dataset
    one = generate(DatasetConfig.from_yaml(recipe, workers=1), tmp_path / "a", progress=False)
    assert one["workers"] == 1
    a = PotentialDataset(tmp_path / "a")
    assert a.manifest["shards"] == ds.manifest["shards"]  # identical sha256 of every file
    generate(DatasetConfig.from_yaml(recipe, seed=8), tmp_path / "b", progress=False)
    b = PotentialDataset(tmp_path / "b")
    assert b.manifest["shards"] != ds.manifest["shards"]


def test_interrupted_run_leaves_nothing(dataset, tmp_path, monkeypatch):
    _, _, recipe = dataset
    import sys

    g = sys.modules["npfield_ros1.dataset.generate"]  # the module, not the re-exported function

    calls = {"n": 0}
    real = g.label_plan

    def boom(*a, **k):
        calls["n"] += 1
        if calls["n"] > 3:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(g, "label_plan", boom)
    with pytest.raises(KeyboardInterrupt):
        generate(DatasetConfig.from_yaml(recipe, workers=1), tmp_path / "c", progress=False)
    assert list(tmp_path.iterdir()) == []


def test_existing_output_needs_overwrite(dataset, tmp_path):
    _, _, recipe = dataset
    (tmp_path / "d").mkdir()
    with pytest.raises(DatasetError, match="output exists"):
        generate(DatasetConfig.from_yaml(recipe), tmp_path / "d", progress=False)


def test_verify_detects_corruption(dataset, tmp_path):
    import shutil

    ds = dataset[0]
    copy = tmp_path / "copy"
    shutil.copytree(ds.root, copy)
    f = copy / "shard_001_labels.npy"
    data = bytearray(f.read_bytes())
    data[-5] ^= 0xFF
    f.write_bytes(bytes(data))
    with pytest.raises(DatasetError, match="shard_001_labels.npy: checksum mismatch"):
        PotentialDataset(copy).verify()
    (copy / "manifest.json").unlink()
    with pytest.raises(DatasetError, match="no manifest.json"):
        PotentialDataset(copy)


def test_verify_covers_the_manifest_and_the_file_list(dataset, tmp_path):
    import json
    import shutil

    ds = dataset[0]
    ds.verify()
    edited = tmp_path / "edited"
    shutil.copytree(ds.root, edited)
    m = json.loads((edited / "manifest.json").read_text())
    m["seed"] += 1
    (edited / "manifest.json").write_text(json.dumps(m, indent=1))
    with pytest.raises(DatasetError, match="manifest itself was modified"):
        PotentialDataset(edited).verify()
    extra = tmp_path / "extra"
    shutil.copytree(ds.root, extra)
    (extra / "notes.txt").write_text("x")
    with pytest.raises(DatasetError, match="does not list: notes.txt"):
        PotentialDataset(extra).verify()


def test_export_rows_and_show(dataset, tmp_path):
    ds = dataset[0]
    n = export(ds.root, tmp_path / "t.npy", split="test", limit=1)
    rows = np.load(tmp_path / "t.npy")
    assert rows.dtype == ROW_DTYPE and len(rows) == n == 31 * 2 * 2500 * 10
    i = ds.split("test")[0]
    sel = rows[(rows["step"] == 3) & (rows["direction"] == 1) & (rows["footprint"] == 1)]
    np.testing.assert_allclose(sel["potential"], ds.labels(i)[1 + 10 + 2, 1].ravel())
    np.testing.assert_allclose(sel["obs_x"], ds.get("obstacles", i)[1, 3, 0])
    static = rows[rows["step"] == 0]
    assert np.isnan(static["obs_x"]).all() and (static["direction"] == -1).all()
    m = export(ds.root, tmp_path / "t.csv", split="test", limit=1)
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0].startswith("submap_id,x,y,theta,obs_x,obs_y,obs_theta,obs_speed,") and len(lines) == m + 1
    png = show(ds.root, tmp_path / "s.png", submap=1, footprint=1)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(DatasetError, match="format"):
        export(ds.root, tmp_path / "t.parquet")
    assert not (tmp_path / "t.parquet").exists()
