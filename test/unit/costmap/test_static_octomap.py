"""The static layer with an OctoMap file as its map: the active footprint's height band
decides which voxels are lethal (the table top only for the outstretched arm)."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from npfield_ros1.config import ConfigError
from npfield_ros1.costmap import LETHAL_OBSTACLE, NO_INFORMATION, CostmapError, FREE_SPACE, LayeredCostmap
from npfield_ros1.maps.octomap import BUILD_HINT, binding_available
from octomap_scene import ARM_BAND, FOLDED_BAND, expected_grid, room_octomap

REPO = Path(__file__).resolve().parents[3]
pytestmark = pytest.mark.skipif(not binding_available(), reason=BUILD_HINT)


@pytest.fixture(scope="module")
def room_bt(tmp_path_factory):
    return room_octomap().write(tmp_path_factory.mktemp("octomap") / "room.bt")


def _husky(which, *extra):
    d = yaml.safe_load((REPO / "config" / "costmap_common.yaml").read_text())
    for name in ("costmap_%s.yaml" % which,) + extra:
        d.update(yaml.safe_load((REPO / "config" / name).read_text()))
    return d


def _expected_costs(band):
    g = expected_grid(band)
    return np.where(g == 100, LETHAL_OBSTACLE, np.where(g == 0, FREE_SPACE, NO_INFORMATION))


def test_the_costmap_bands_are_the_footprints_bands():
    bands = yaml.safe_load((REPO / "config" / "footprints.yaml").read_text())["height_bands"]
    assert _husky("global")["footprint_height_band"] == bands["husky_folded"]
    assert _husky("global", "footprint_outstretched.yaml")["footprint_height_band"] == bands["husky_arm"]


@pytest.mark.parametrize("extra,band", [((), FOLDED_BAND), (("footprint_outstretched.yaml",), ARM_BAND)],
                         ids=["folded", "outstretched"])
def test_global_costmap_takes_the_octomap_band_of_its_footprint(room_bt, extra, band):
    """The Husky's global costmap files as launched (footprint folded or outstretched),
    the static layer pointed at the OctoMap; the layer sets the costmap to the map's extent
    at 0.1 m (octomap_resolution) and marks exactly the band's cells."""
    d = _husky("global", *extra)
    d["static"].update(octomap_file=str(room_bt), octomap_resolution=0.1)
    d["plugins"] = [{"name": "static", "type": "costmap_2d::StaticLayer"}]  # without inflation: the raw cells
    cm = LayeredCostmap(d, name="global_costmap")
    static = cm.layer("static")
    assert static.map.name == "map" and static.maps_received == 1
    cm.update((2.0, 0.5, 0.0))
    assert cm.master.shape == (30, 40) and cm.master.resolution == 0.1 and tuple(cm.master.origin) == (0.0, 0.0)
    np.testing.assert_array_equal(cm.master.costs, _expected_costs(band))
    table_top = cm.master.costs[12, 14]  # under the table, between its legs
    assert table_top == (LETHAL_OBSTACLE if band == ARM_BAND else FREE_SPACE)


def test_local_rolling_window_reads_the_octomap_at_its_resolution(room_bt):
    """The local costmap (rolling window, 0.05 m) samples the projection at its own
    resolution: the table top ahead of the outstretched arm is lethal, not for the folded."""
    costs = {}
    for extra in ((), ("footprint_outstretched.yaml",)):
        d = _husky("local", *extra)
        d["static"].update(octomap_file=str(room_bt))
        d["plugins"] = [{"name": "static", "type": "costmap_2d::StaticLayer"}]
        d.update(global_frame="map", width=2.0, height=2.0)
        cm = LayeredCostmap(d, name="local_costmap")
        assert cm.layer("static").map.resolution == 0.05
        cm.update((1.5, 1.3, 0.0))  # the window covers x 0.5-2.5, y 0.3-2.3
        costs[extra] = cm.master.costs
        ij = np.floor((np.array([1.45, 1.25]) - np.asarray(cm.master.origin)[::-1]) / 0.05).astype(int)  # row, col of a table-top point
        costs[extra + ("cell",)] = cm.master.costs[tuple(ij)]
    assert costs[("cell",)] == FREE_SPACE
    assert costs[("footprint_outstretched.yaml", "cell")] == LETHAL_OBSTACLE
    assert (costs[("footprint_outstretched.yaml",)] == LETHAL_OBSTACLE).sum() > (costs[()] == LETHAL_OBSTACLE).sum()


def test_octomap_source_errors_name_the_layer_and_file(room_bt, tmp_path):
    d = _husky("global")
    d["static"].update(octomap_file=str(tmp_path / "none.bt"))
    with pytest.raises(CostmapError, match=r"global_costmap.static.octomap_file: .*none.bt: file not found"):
        LayeredCostmap(d, name="global_costmap")
    d = _husky("global")
    d.pop("footprint_height_band")
    d["static"].update(octomap_file=str(room_bt))
    with pytest.raises(CostmapError, match="needs the costmap's footprint_height_band"):
        LayeredCostmap(d, name="global_costmap")
    d = _husky("global")
    d["footprint_height_band"] = [0.6, 0.1]
    with pytest.raises(ConfigError, match="footprint_height_band: .*z_min < z_max"):
        LayeredCostmap(d, name="global_costmap")
    d = _husky("global")
    d["static"].update(octomap_file=str(room_bt), octomap_resolution=-1.0)
    with pytest.raises(ConfigError, match="octomap_resolution"):
        LayeredCostmap(d, name="global_costmap")
