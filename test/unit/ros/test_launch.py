"""The launch files, loaded by roslaunch's own parser (no master): what each argument
starts and sets. The footprint files agree with config/footprints.yaml."""

import pytest
import yaml

from helpers import REPO, load_launch


def _polygon_key(poly):
    return sorted((round(float(x), 6), round(float(y), 6)) for x, y in poly)


def _footprints():
    return yaml.safe_load((REPO / "config" / "footprints.yaml").read_text())["footprints"]


def test_the_costmap_footprints_are_the_package_footprints():
    fps = _footprints()
    common = yaml.safe_load((REPO / "config" / "costmap_common.yaml").read_text())["footprint"]
    arm = yaml.safe_load((REPO / "config" / "footprint_outstretched.yaml").read_text())["footprint"]
    assert _polygon_key(common) == _polygon_key(fps["husky_folded"])
    assert _polygon_key(arm) == _polygon_key(fps["husky_arm"])


def test_husky_launch_defaults_publish_to_twist_mux_external_input():
    nodes, params = load_launch("husky_npfield.launch")
    assert set(nodes) == {"/move_base", "/move_base/global_costmap", "/move_base/local_costmap", "/obstacle_tracker"}
    assert ("cmd_vel", "cmd_vel") in nodes["/move_base"].remap_args
    assert params["/move_base/base_local_planner"] == "npfield_ros1/NPFieldGPT"
    assert _polygon_key(params["/move_base/local_costmap/footprint"]) == _polygon_key(_footprints()["husky_folded"])


def test_husky_launch_arguments():
    nodes, params = load_launch("husky_npfield.launch", "footprint:=outstretched", "shim:=true", "record:=true",
                          "map_source:=rtabmap", "local_planner:=npfield_ros1/NPFieldDynamicMLP", "ns:=husky1",
                          "tf_prefix:=husky1/")
    arm = _polygon_key(_footprints()["husky_arm"])
    for costmap in ("global_costmap", "local_costmap"):
        assert _polygon_key(params["/husky1/move_base/%s/footprint" % costmap]) == arm
        assert params["/husky1/move_base/%s/static/map_topic" % costmap] == "rtabmap/grid_map"  # in the robot's ns
        assert params["/husky1/move_base/%s/robot_base_frame" % costmap] == "husky1/base_link"
    assert ("cmd_vel", "npfield/cmd_vel") in nodes["/husky1/move_base"].remap_args
    shim = nodes["/husky1/husky_shim"]
    assert set(shim.remap_args) == {("cmd_vel", "npfield/cmd_vel"), ("husky_velocity_controller/cmd_vel", "cmd_vel")}
    assert ("map", "rtabmap/grid_map") in nodes["/husky1/obstacle_tracker"].remap_args
    rec = nodes["/husky1/record"]
    assert (rec.package, rec.type) == ("npfield_ros1", "bag_record") and "--lz4" in rec.args
    assert params["/husky1/move_base/base_local_planner"] == "npfield_ros1/NPFieldDynamicMLP"
    assert params["/husky1/move_base/robot_base_frame"] == "husky1/base_link"
    assert params["/husky1/move_base/local_costmap/global_frame"] == "husky1/odom"
    assert params["/husky1/move_base/global_costmap/global_frame"] == "map"  # the fleet's map is shared


def test_two_simulated_huskies_under_one_master_keep_apart():
    """What the fleet set-up needs: one sim_navigation.launch per robot, each under its
    namespace with prefixed frames; no node, parameter or frame is shared but the map's."""
    a_nodes, a = load_launch("sim_navigation.launch", "ns:=husky1", "tf_prefix:=husky1/")
    b_nodes, b = load_launch("sim_navigation.launch", "ns:=husky2", "tf_prefix:=husky2/")
    assert not set(a_nodes) & set(b_nodes) and not set(a) & set(b)
    assert all(n.startswith("/husky1/") for n in a_nodes)
    assert a["/husky1/husky_sim/odom_frame"] == "husky1/odom" and a["/husky1/husky_sim/base_frame"] == "husky1/base_link"
    assert a["/husky1/husky_sim/world/laser/frame_id"] == "husky1/front_laser"
    assert b["/husky2/move_base/local_costmap/robot_base_frame"] == "husky2/base_link"


@pytest.mark.parametrize("name", ["move_base.launch", "sim_navigation.launch", "costmaps.launch", "tracker.launch"])
def test_every_launch_file_loads_with_its_defaults(name):
    nodes, _ = load_launch(name)
    assert nodes


def test_octomap_file_reaches_both_costmaps_with_the_footprints_band():
    bands = yaml.safe_load((REPO / "config" / "footprints.yaml").read_text())["height_bands"]
    _, params = load_launch("husky_npfield.launch", "octomap_file:=/maps/office.bt", "footprint:=outstretched")
    for costmap in ("global_costmap", "local_costmap"):
        assert params["/move_base/%s/static/octomap_file" % costmap] == "/maps/office.bt"
        assert params["/move_base/%s/footprint_height_band" % costmap] == bands["husky_arm"]
    # The tracker too, with its base band whatever the footprint (the laser's plane).
    assert params["/obstacle_tracker/octomap_file"] == "/maps/office.bt"
    assert params["/obstacle_tracker/octomap_footprint"] == "husky_folded"
    _, params = load_launch("husky_npfield.launch")
    assert params["/obstacle_tracker/octomap_file"] == ""  # the map topic
    _, params = load_launch("move_base.launch")
    assert params["/move_base/local_costmap/static/octomap_file"] == ""  # the map topic
    assert params["/move_base/local_costmap/footprint_height_band"] == bands["husky_folded"]
