"""record:=true and playback.launch, loaded by roslaunch's own parser (no master): the real
robot and the simulated stack record the same topics into the record folder; playback
feeds the recorded topics to a navigation stack in replay/ on the bag's clock. The
bag_record wrapper makes the folder and becomes rosbag's recorder."""

import os

import pytest

from helpers import load_launch


def _topics(node):
    args = node.args.split()
    assert args[2] == "--lz4"
    return args[0], args[1], args[3:]


def test_the_robot_and_the_simulation_record_the_same_topics():
    robot, _ = load_launch("husky_npfield.launch", "record:=true", "local_planner:=npfield_ros1/NPFieldDynamicMLP")
    sim, _ = load_launch("sim_navigation.launch", "record:=true", "local_planner:=npfield_ros1/NPFieldDynamicMLP",
                   "record_dir:=/tmp/bags", "bag_prefix:=run")
    r_dir, r_prefix, r_topics = _topics(robot["/record"])
    s_dir, s_prefix, s_topics = _topics(sim["/record"])
    assert (robot["/record"].package, robot["/record"].type) == ("npfield_ros1", "bag_record")
    assert r_dir.endswith("/npfield_bags") and r_prefix == "npfield" and (s_dir, s_prefix) == ("/tmp/bags", "run")
    extra = [t for t in s_topics if t.startswith("/husky_sim/ground_truth/")]
    assert [t for t in s_topics if t not in extra] == r_topics and len(extra) == 4
    # What npfield replay rebuilds the planner's inputs from, and its outputs; absolute
    # names (rosbag keeps a relative name relative, without its namespace).
    assert all(t.startswith("/") for t in r_topics)
    for t in ("/tf", "/tf_static", "/map", "/move_base/global_costmap/costmap", "/move_base/local_costmap/costmap_updates",
              "/odometry/filtered", "/front/scan", "/obstacles", "/cmd_vel", "/move_base/stats", "/move_base/goal",
              "/move_base/current_goal", "/move_base/NPFieldDynamicMLP/global_plan",
              "/move_base/NPFieldDynamicMLP/local_plan"):
        assert t in r_topics, t


def test_no_recorder_without_record():
    nodes, _ = load_launch("husky_npfield.launch")
    assert "/record" not in nodes
    nodes, _ = load_launch("sim_navigation.launch")
    assert "/record" not in nodes


def test_a_namespaced_robot_records_in_its_namespace():
    nodes, _ = load_launch("sim_navigation.launch", "record:=true", "ns:=husky1", "tf_prefix:=husky1/")
    rec = nodes["/husky1/record"]
    topics = _topics(rec)[2]
    assert rec.namespace == "/husky1/" and "/husky1/move_base/stats" in topics and "/tf" in topics
    assert "/husky1/husky_sim/ground_truth/pose" in topics
    assert all(t.startswith("/husky1/") for t in topics if t not in ("/tf", "/tf_static", "/diagnostics"))


def test_playback_runs_the_stack_in_replay_on_the_recorded_topics():
    nodes, params = load_launch("playback.launch", "bag:=/tmp/run.bag")
    assert params["/use_sim_time"] is True
    assert {"/replay/move_base", "/replay/move_base/global_costmap", "/replay/move_base/local_costmap",
            "/player"} == set(nodes)
    player = nodes["/player"]
    assert (player.package, player.type) == ("rosbag", "play") and player.required
    assert "--clock" in player.args.split() and player.args.split()[-1] == "/tmp/run.bag"
    remaps = dict(nodes["/replay/move_base"].remap_args)
    assert remaps["/replay/odometry/filtered"] == "/odometry/filtered"
    assert remaps["/replay/obstacles"] == "/obstacles"
    assert remaps["/replay/move_base_simple/goal"] == "/move_base/current_goal"
    costmap = dict(nodes["/replay/move_base/local_costmap"].remap_args)
    assert costmap["/replay/front/scan"] == "/front/scan" and costmap["/replay/map"] == "/map"
    # Nothing the live stack publishes is remapped onto a recorded topic: its commands are
    # relative (/replay/cmd_vel), every absolute target is a recorded input.
    assert remaps["cmd_vel"] == "cmd_vel"
    inputs = {"/map", "/map_updates", "/rtabmap/grid_map", "/rtabmap_local/grid_map", "/front/scan",
              "/odometry/filtered", "/obstacles", "/move_base/current_goal"}
    assert {v for v in remaps.values() if v.startswith("/")} == inputs


def test_playback_with_the_tracker_on_the_recorded_scans():
    nodes, _ = load_launch("playback.launch", "bag:=/tmp/run.bag", "tracker:=true")
    assert "/replay/obstacle_tracker" in nodes
    assert "/replay/obstacles" not in dict(nodes["/replay/move_base"].remap_args)
    assert dict(nodes["/replay/obstacle_tracker"].remap_args)["/replay/front/scan"] == "/front/scan"


def test_bag_record_makes_the_folder_and_becomes_the_recorder(tmp_path, monkeypatch):
    from npfield_ros1.ros import bag_record

    calls = []

    class Exec(Exception):
        pass

    def fake_exec(path, argv):
        calls.append((path, argv))
        raise Exec()

    monkeypatch.setattr(os, "execv", fake_exec)
    folder = tmp_path / "a" / "b"
    with pytest.raises(Exec):
        bag_record.main([str(folder), "run", "--lz4", "/tf", "__name:=record"])
    assert folder.is_dir()
    path, argv = calls[0]
    assert path.endswith("/record") and argv[1:] == ["-o", str(folder / "run"), "--lz4", "/tf", "__name:=record"]
    assert bag_record.main(["--lz4"]) == 2
