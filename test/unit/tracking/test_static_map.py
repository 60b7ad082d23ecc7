"""The tracker's static map from an OctoMap file (no ROS): the folded base band of the room
scene projected through the binding, what it explains of a scan, and files that must fail
naming the file."""

import numpy as np
import pytest

from npfield_ros1.maps.octomap import BUILD_HINT, binding_available
from npfield_ros1.tracking import ObstacleTracker, TrackerConfig, TrackingError, octomap_static_map
from octomap_scene import ARM_BAND, FOLDED_BAND, expected_grid, room_octomap

pytestmark = pytest.mark.skipif(not binding_available(), reason=BUILD_HINT)


@pytest.fixture(scope="module")
def room_bt(tmp_path_factory):
    return room_octomap().write(tmp_path_factory.mktemp("octomap") / "room.bt")


def _cells_at_5cm(band):
    """The scene's 0.1 m expectation on 0.05 m cells (every object fills whole 0.1 m cells)."""
    return np.repeat(np.repeat(expected_grid(band), 2, axis=0), 2, axis=1)


def test_the_folded_band_is_the_static_map(room_bt):
    grid = octomap_static_map(room_bt, "husky_folded", 0.05, "map")  # the node's defaults
    assert grid.name == "map" and grid.resolution == pytest.approx(0.05) and grid.origin == (0.0, 0.0)
    assert grid.meta["band"] == list(FOLDED_BAND)  # config/footprints.yaml's band, not a copy
    np.testing.assert_array_equal(grid.data, _cells_at_5cm(FOLDED_BAND))
    arm = octomap_static_map(room_bt, "husky_arm", 0.05, "map")
    np.testing.assert_array_equal(arm.data, _cells_at_5cm(ARM_BAND))
    assert (arm.data != grid.data).any()  # the table top tells the bands apart


def test_the_octomap_explains_the_walls_and_keeps_the_walkers(room_bt):
    trk = ObstacleTracker(TrackerConfig())
    trk.set_static_map(octomap_static_map(room_bt, "husky_folded", 0.05, "map"))
    assert trk.has_map
    wall = [2.0, 0.15]  # a return off the south wall (y 0-0.1 m)
    leg = [1.12, 1.05]  # beside a table leg (x 1.0-1.1, y 1.0-1.1 m), 0.5 m high: the laser's plane
    open_floor = [2.5, 0.8]  # 0.5 m from every object, in the observed free space
    under_top = [1.5, 1.3]  # under the 0.7-0.8 m table top, which the scan plane passes below
    shelf = [0.4, 2.6]  # below the shelf: never observed in the band (unknown counts as static)
    kept = trk.dynamic_points(np.array([wall, leg, open_floor, under_top, shelf]))
    np.testing.assert_allclose(kept, [open_floor, under_top])
    arm = ObstacleTracker(TrackerConfig())
    arm.set_static_map(octomap_static_map(room_bt, "husky_arm", 0.05, "map"))
    # The arm's band holds the table top: a walker by the table would vanish into it.
    np.testing.assert_allclose(arm.dynamic_points(np.array([open_floor, under_top])), [open_floor])


def test_bad_files_fail_naming_the_file(tmp_path, room_bt):
    cut = tmp_path / "cut.bt"
    cut.write_bytes(room_bt.read_bytes()[:300])
    cases = {"missing": (tmp_path / "missing.bt", "husky_folded", "file not found"),
             "truncated": (cut, "husky_folded", "truncated"),
             "not an octomap": (tmp_path / "map.pgm", "husky_folded", "not an OctoMap file name"),
             "no such band": (room_bt, "husky_wide", "height bands: husky_folded, husky_arm")}
    for what, (path, footprint, why) in cases.items():
        with pytest.raises(TrackingError) as exc:
            octomap_static_map(path, footprint, 0.05, "map")
        msg = str(exc.value)
        assert msg.startswith("octomap_file") and str(path) in msg and why in msg, (what, msg)
        assert msg.count(str(path)) == 1, (what, msg)  # said once, not prefixed twice
