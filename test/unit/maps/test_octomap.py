"""OctoMap files through the liboctomap binding: reading .bt / .ot, the height-band
projection per footprint, the map_server output, and files that must fail."""

import math
import os
import sys

import numpy as np
import pytest
import yaml

from helpers import REPO
from npfield_ros1.maps import MapError, load_map_server, save_map_server
from npfield_ros1.maps.gridmap import MAX_CELLS, GridMap
from npfield_ros1.maps.octomap import (BUILD_HINT, DEVEL_DIR, HeightBand, OctoMap, binding_available,
                                       footprint_bands, load_octomap)
from octomap_scene import ARM_BAND, CELL, FOLDED_BAND, OBJECTS, VOXEL, expected_grid, room_octomap

needs_binding = pytest.mark.skipif(not binding_available(), reason=BUILD_HINT)


@pytest.fixture(scope="module")
def room_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("octomap")
    room_octomap().write(d / "room.ot")  # full probabilities first: .bt writing converts the tree
    room_octomap().write(d / "room.bt")
    return d / "room.bt", d / "room.ot"


@needs_binding
@pytest.mark.parametrize("which", [0, 1], ids=["bt", "ot"])
def test_each_footprint_band_projects_to_its_cells(room_files, which):
    omap = load_octomap(room_files[which])
    assert omap.resolution == pytest.approx(VOXEL) and omap.tree_type == "OcTree"
    lo, hi = omap.bounds
    np.testing.assert_allclose(lo, [0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(hi, [4.0, 3.0, 1.5], atol=1e-9)
    folded = omap.project(HeightBand(*FOLDED_BAND), CELL)
    arm = omap.project(HeightBand(*ARM_BAND), CELL)
    assert folded.shape == arm.shape == (30, 40) and folded.origin == arm.origin == (0.0, 0.0)
    np.testing.assert_array_equal(folded.data, expected_grid(FOLDED_BAND))
    np.testing.assert_array_equal(arm.data, expected_grid(ARM_BAND))
    # The table top is what tells the bands apart: in the arm band only; its legs in both.
    top = np.zeros((30, 40), bool)
    top[10:16, 10:20] = True
    legs = np.zeros_like(top)
    for name in ("leg_sw", "leg_se", "leg_nw", "leg_ne"):
        c0, c1, r0, r1 = OBJECTS[name][:4]
        legs[r0:r1, c0:c1] = True
    assert (arm.data[top] == 100).all()
    assert (folded.data[top & ~legs] == 0).all() and (folded.data[legs] == 100).all()
    assert (folded.data[25:28, 2:6] == -1).all() and (arm.data[25:28, 2:6] == -1).all()  # the shelf: above both


@needs_binding
def test_color_octree_files(tmp_path):
    """octomap_server's colour build saves a ColorOcTree: its .ot (colour in every node) is
    read as one; its .bt is the same binary stream as an OcTree's."""
    omap = room_octomap(color=True)
    assert omap.tree_type == "ColorOcTree"
    ot = load_octomap(omap.write(tmp_path / "colour.ot"))
    assert ot.tree_type == "ColorOcTree"
    np.testing.assert_array_equal(ot.project(HeightBand(*ARM_BAND), CELL).data, expected_grid(ARM_BAND))
    bt = load_octomap(omap.write(tmp_path / "colour.bt"))
    assert bt.tree_type == "OcTree"
    np.testing.assert_array_equal(bt.project(HeightBand(*FOLDED_BAND), CELL).data, expected_grid(FOLDED_BAND))


@needs_binding
def test_pruned_binary_leaves_cover_several_cells(room_files):
    """The library prunes: eight equal voxels of the walls and the floor are one larger leaf,
    covering more than one cell; the projection is the same from .bt and .ot."""
    bt, ot = (load_octomap(p) for p in room_files)
    _, sizes = bt.leaves()
    assert sizes.max() > CELL and sizes.min() == pytest.approx(VOXEL)
    for res in (0.05, 0.2):
        a = bt.project(HeightBand(*ARM_BAND), res).data
        b = ot.project(HeightBand(*ARM_BAND), res).data
        np.testing.assert_array_equal(a, b)
    # At 0.05 m each 0.1 m cell is four cells; at 0.2 m a cell is occupied if any of its four is.
    fine = bt.project(HeightBand(*ARM_BAND), 0.05).data
    np.testing.assert_array_equal(fine[::2, ::2], expected_grid(ARM_BAND))
    coarse = bt.project(HeightBand(*ARM_BAND), 0.2).data
    e = expected_grid(ARM_BAND).reshape(15, 2, 20, 2)
    pooled = np.where((e == 100).any(axis=(1, 3)), 100, np.where((e == 0).any(axis=(1, 3)), 0, -1))
    np.testing.assert_array_equal(coarse, pooled)


@needs_binding
def test_leaves_in_a_band(room_files):
    omap = load_octomap(room_files[1])
    lo, hi = FOLDED_BAND
    centres, sizes = omap.leaves(lo, hi)
    z = centres[:, 2]
    assert len(centres) and np.all((z - sizes / 2 < hi) & (z + sizes / 2 > lo))
    every, every_size, occ = omap.leaves(occupied_only=False)
    inside = (every[:, 2] - every_size / 2 < hi - 1e-9) & (every[:, 2] + every_size / 2 > lo + 1e-9)
    assert occ[inside].sum() == len(centres) and (~occ).any()
    c, s, occ = omap.leaves(0.0, 0.05, occupied_only=False)  # the floor's layer: 4 x 3 m, all occupied
    assert occ.all() and np.sum(s ** 2) == pytest.approx(12.0)


@needs_binding
def test_band_edges_and_arbitrary_bands_match_a_brute_force_projection(rng):
    """Random voxels of mixed sizes, bands and grids not aligned with them: the C++ pass is
    the definition (a leaf in the band marks every cell it overlaps, occupied over free),
    evaluated leaf by leaf in Python."""
    pts = rng.uniform([-1, -1, 0], [1, 1, 1], size=(400, 3))
    occ_mask = rng.random(400) < 0.5
    omap = OctoMap.from_points(0.07, pts[occ_mask], pts[~occ_mask])
    centres, sizes, occ = omap.leaves(-math.inf, math.inf, occupied_only=False)
    for lo, hi, res in ((0.2, 0.55, 0.1), (0.0, 0.33, 0.13), (0.45, 0.46, 0.05)):
        g = omap.project(HeightBand(lo, hi), res)
        ref = np.full(g.shape, -1, np.int8)
        x0, y0 = g.origin
        for (x, y, z), s, o in zip(centres, sizes, occ):
            if not (z - s / 2 < hi - 1e-9 and z + s / 2 > lo + 1e-9):
                continue
            c0, c1 = math.floor((x - s / 2 - x0) / res + 1e-6), math.ceil((x + s / 2 - x0) / res - 1e-6)
            r0, r1 = math.floor((y - s / 2 - y0) / res + 1e-6), math.ceil((y + s / 2 - y0) / res - 1e-6)
            cells = ref[max(r0, 0):r1, max(c0, 0):c1]
            cells[...] = 100 if o else np.where(cells == 100, 100, 0)
        np.testing.assert_array_equal(g.data, ref)
        assert (g.data == 100).any()
    # A voxel that only touches the band's edge is not in it.
    one = OctoMap.from_points(0.05, [[0.025, 0.025, 0.625]])  # voxel 0.60-0.65
    assert (one.project(HeightBand(0.10, 0.60), 0.05).data == -1).all()
    assert (one.project(HeightBand(0.10, 0.601), 0.05).data == 100).all()


@needs_binding
def test_map_server_output_loads_back(tmp_path, room_files):
    grid = load_octomap(room_files[0]).project(HeightBand(*ARM_BAND), CELL, "room")
    y, pgm = save_map_server(grid, tmp_path / "room_arm.yaml")
    assert pgm.name == "room_arm.pgm" and sorted(p.name for p in tmp_path.iterdir()) == ["room_arm.pgm", "room_arm.yaml"]
    meta = yaml.safe_load(y.read_text())
    assert meta["image"] == "room_arm.pgm" and meta["resolution"] == CELL and meta["origin"] == [0.0, 0.0, 0.0]
    back = load_map_server(y)
    np.testing.assert_array_equal(back.data, grid.data)
    assert back.resolution == CELL and back.origin == (0.0, 0.0)


def test_map_server_writer_refuses_and_leaves_nothing(tmp_path):
    g = GridMap(np.zeros((3, 3), np.int8), 0.1)
    with pytest.raises(MapError, match="NAME.yaml"):
        save_map_server(g, tmp_path / "m.png")
    with pytest.raises(MapError, match="does not exist"):
        save_map_server(g, tmp_path / "no" / "m.yaml")
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro" / "m.yaml").mkdir()  # a directory where the YAML should go: the rename fails
    with pytest.raises(MapError, match="cannot write"):
        save_map_server(g, tmp_path / "ro" / "m.yaml")
    assert sorted(p.name for p in (tmp_path / "ro").iterdir()) == ["m.pgm", "m.yaml"]  # no temporaries
    assert not any(p.name.startswith(".") for p in (tmp_path / "ro").iterdir())


def _write(tmp_path, name, data: bytes):
    p = tmp_path / name
    p.write_bytes(data)
    return p


@needs_binding
def test_malformed_files_fail_naming_the_file(tmp_path, room_files):
    bt, ot = (p.read_bytes() for p in room_files)
    head = bt[:bt.index(b"data\n") + 5]
    cases = {
        "missing.bt": None,
        "empty.bt": b"",
        "text.bt": b"hello\nworld\n",
        "half.bt": bt[:len(bt) // 2],
        "short.bt": bt[:-1],
        "half.ot": ot[:len(ot) // 2],
        "short.ot": ot[:-1],
        "trailing.bt": bt + b"\0\0",
        "deep.bt": head.replace(b"size ", b"size 9") + b"\xff" * 20000,  # inner nodes all the way down
        "nores.bt": bt.replace(b"res 0.05", b"res -1"),
        "nosize.bt": bt.replace(b"size ", b"size 1"),
        "noheader.ot": ot[ot.index(b"\n") + 1:],
        "counting.ot": ot.replace(b"id OcTree", b"id CountingOcTree"),
        "nan.ot": ot[:ot.index(b"data\n") + 5] + b"\xff\xff\xff\x7f" + ot[ot.index(b"data\n") + 9:],
    }
    messages = {}
    for name, data in cases.items():
        path = tmp_path / name if data is None else _write(tmp_path, name, data)
        with pytest.raises(MapError) as exc:
            load_octomap(path)
        assert str(path) in str(exc.value), (name, exc.value)
        messages[name] = str(exc.value)
    assert "file not found" in messages["missing.bt"]
    assert "not an OctoMap file" in messages["text.bt"] and "not an OctoMap file" in messages["empty.bt"]
    for name in ("half.bt", "short.bt", "half.ot", "short.ot"):
        assert "truncated" in messages[name], messages[name]
    assert "bytes after the tree data" in messages["trailing.bt"]
    assert "16 levels" in messages["deep.bt"] or "last level" in messages["deep.bt"]
    assert "res <= 0" in messages["nores.bt"]  # the library's own message, kept
    assert "the header says" in messages["nosize.bt"]
    assert "'CountingOcTree' is not supported" in messages["counting.ot"]
    assert "non-finite" in messages["nan.ot"]
    with pytest.raises(MapError, match=r"not an OctoMap file name"):
        load_octomap(tmp_path / "room.pgm")


@needs_binding
def test_limits(tmp_path, room_files):
    with pytest.raises(MapError, match="100 nodes"):
        load_octomap(room_files[0], max_nodes=100)
    far = OctoMap.from_points(0.1, [[0.05, 0.05, 0.3], [1100.0, 1100.0, 0.3]])
    with pytest.raises(MapError, match="over the limit of %d" % MAX_CELLS):
        far.project(HeightBand(0.1, 0.6), 0.1)
    with pytest.raises(MapError, match="outside the octree's range"):
        OctoMap.from_points(0.01, [[500.0, 0.0, 0.0]])  # +-327 m at 1 cm
    with pytest.raises(MapError, match="holds no voxels"):
        OctoMap.from_points(0.1, np.zeros((0, 3))).project(HeightBand(0, 1), 0.1)
    with pytest.raises(MapError, match="z_min < z_max"):
        HeightBand(0.6, 0.1)
    with pytest.raises(MapError, match="resolution must be positive"):
        room_octomap().project(HeightBand(0, 1), 0.0)


def test_the_footprints_have_their_bands():
    bands = footprint_bands(REPO / "config" / "footprints.yaml")
    assert set(bands) == {"husky_folded", "husky_arm"}
    assert (bands["husky_folded"].z_min, bands["husky_folded"].z_max) == FOLDED_BAND
    assert (bands["husky_arm"].z_min, bands["husky_arm"].z_max) == ARM_BAND
    # The outstretched footprint holds the body, so its band holds the folded one.
    assert bands["husky_arm"].z_min <= bands["husky_folded"].z_min and bands["husky_arm"].z_max > 0.8


@pytest.mark.skipif(not any(DEVEL_DIR.glob("_octomap*")), reason="the module is not in this checkout's .ws/devel")
def test_the_binding_is_found_in_the_checkouts_workspace_without_the_devel_space(tmp_path):
    """The venv's interpreter in a plain shell (no setup.bash): the module is loaded from .ws/devel."""
    import subprocess

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ROS_PACKAGE_PATH")}
    p = room_octomap().write(tmp_path / "room.bt")
    code = "from npfield_ros1.maps.octomap import load_octomap; print(load_octomap(%r).num_nodes)" % str(p)
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and int(r.stdout.split()[-1]) > 1000, r.stderr


def test_a_missing_binding_says_how_to_build_it(monkeypatch, tmp_path):
    import npfield_ros1

    monkeypatch.setitem(sys.modules, "npfield_ros1._octomap", None)  # import fails as if never built
    monkeypatch.delattr(npfield_ros1, "_octomap", raising=False)
    monkeypatch.setattr("npfield_ros1.maps.octomap.DEVEL_DIR", tmp_path / "not_built")
    p = _write(tmp_path, "x.bt", b"# Octomap OcTree binary file\n")
    with pytest.raises(MapError, match="make ws"):
        load_octomap(p)
    assert not binding_available()


@needs_binding
def test_cli_projects_to_a_loadable_map(tmp_path, room_files, capsys):
    from npfield_ros1.cli import main

    out = tmp_path / "arm.yaml"
    assert main(["octomap", "project", str(room_files[0]), "--footprint", "husky_arm", "--resolution", "0.1",
                 "--out", str(out)]) == 0
    assert "band [0.1, 1] m -> 40 x 30 cells" in capsys.readouterr().out
    np.testing.assert_array_equal(load_map_server(out).data, expected_grid(ARM_BAND))
    out2 = tmp_path / "folded.yaml"
    assert main(["octomap", "project", str(room_files[1]), "--z-min", "0.1", "--z-max", "0.6", "--out", str(out2)]) == 0
    np.testing.assert_array_equal(load_map_server(out2).data, expected_grid(FOLDED_BAND))
    assert main(["octomap", "info", str(room_files[1])]) == 0
    assert '"resolution": 0.05' in capsys.readouterr().out


@needs_binding
def test_cli_errors_are_one_line(tmp_path, room_files, capsys):
    from npfield_ros1.cli import main

    bad = _write(tmp_path, "cut.bt", room_files[0].read_bytes()[:300])
    out = tmp_path / "m.yaml"
    assert main(["octomap", "project", str(bad), "--z-min", "0.1", "--z-max", "0.6", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("npfield: error: %s: truncated" % bad) and err.count("\n") == 1
    assert not out.exists() and not out.with_suffix(".pgm").exists()
    assert main(["octomap", "project", str(room_files[0]), "--out", str(out)]) == 2
    assert "--z-min and --z-max, or --footprint" in capsys.readouterr().err
    assert main(["octomap", "project", str(room_files[0]), "--footprint", "nope", "--out", str(out)]) == 2
    assert "height bands: husky_folded, husky_arm" in capsys.readouterr().err


@needs_binding
def test_writing_refuses_bad_paths(tmp_path):
    omap = OctoMap.from_points(0.1, [[0.05, 0.05, 0.05]])
    with pytest.raises(MapError, match="ends in .bt or .ot"):
        omap.write(tmp_path / "x.txt")
    with pytest.raises(MapError, match="does not exist"):
        omap.write(tmp_path / "no" / "x.bt")
    (tmp_path / "d.bt").mkdir()  # the rename onto a directory fails: nothing is left behind
    with pytest.raises(MapError, match="cannot write the OctoMap"):
        omap.write(tmp_path / "d.bt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.bt"]
