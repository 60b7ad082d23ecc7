"""The obstacle_tracker node's parameters (no master): config/tracker.yaml with an OctoMap
file, the parameters that must be refused, and the node's start on a bad file."""

import pytest
import yaml

from helpers import REPO
from npfield_ros1.config import ConfigError, from_dict


def _params(**extra):
    d = yaml.safe_load((REPO / "config" / "tracker.yaml").read_text())
    d.update(extra)
    return d


def test_tracker_yaml_takes_an_octomap_file():
    from npfield_ros1.ros.obstacle_tracker_node import TrackerNodeConfig

    cfg = from_dict(TrackerNodeConfig, _params(), "obstacle_tracker")
    assert cfg.octomap_file == ""  # the map topic, as before
    cfg = from_dict(TrackerNodeConfig, _params(octomap_file="/maps/office.bt"), "obstacle_tracker")
    assert (cfg.octomap_file, cfg.octomap_footprint, cfg.octomap_resolution) == ("/maps/office.bt", "husky_folded", 0.05)
    bands = yaml.safe_load((REPO / "config" / "footprints.yaml").read_text())["height_bands"]
    assert cfg.octomap_footprint in bands


@pytest.mark.parametrize("extra, why", [
    ({"octomap_resolution": 0.4}, "finer than twice tracker.static_margin (0.4 m)"),
    ({"octomap_resolution": 0.0}, "octomap_resolution must be > 0"),
    ({"octomap_resolution": float("nan")}, "octomap_resolution"),
    ({"octomap_footprint": ""}, "octomap_footprint must name a height band"),
    ({"octomap_file": 3}, "obstacle_tracker.octomap_file: expected a string"),
])
def test_bad_octomap_parameters_are_refused(extra, why):
    from npfield_ros1.ros.obstacle_tracker_node import TrackerNodeConfig

    with pytest.raises(ConfigError, match="^obstacle_tracker") as exc:
        from_dict(TrackerNodeConfig, _params(**dict({"octomap_file": "/maps/office.bt"}, **extra)), "obstacle_tracker")
    assert why in str(exc.value)


def test_a_coarse_resolution_without_an_octomap_is_no_fault():
    from npfield_ros1.ros.obstacle_tracker_node import TrackerNodeConfig

    assert from_dict(TrackerNodeConfig, _params(octomap_resolution=1.0), "obstacle_tracker").octomap_resolution == 1.0


def test_the_node_refuses_a_missing_octomap_before_touching_ros(tmp_path):
    """The file is read first in the constructor: the error (the node's exit 2) names it
    before any publisher, subscriber or TF listener exists (none would work without
    init_node)."""
    from npfield_ros1.ros.obstacle_tracker_node import ObstacleTrackerNode, TrackerNodeConfig
    from npfield_ros1.tracking import TrackingError

    missing = tmp_path / "gone.bt"
    cfg = from_dict(TrackerNodeConfig, _params(octomap_file=str(missing)), "obstacle_tracker")
    with pytest.raises(TrackingError, match="octomap_file: %s: file not found" % missing):
        ObstacleTrackerNode(cfg)
