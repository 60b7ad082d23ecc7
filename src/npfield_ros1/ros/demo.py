"""``make demo``: the simulated Husky stack driven the way a fleet operator drives it,
headless. One roslaunch of ``sim_navigation.launch`` (its own master) on an office floor
with walkers (scene ``multi-020`` of the benchmark's report set: a generated office, five
walkers crossing the route back and forth), a goal sent through actionlib's SimpleActionClient, the run
recorded with ``rosbag record``, then read back without ROS
(:mod:`npfield_ros1.bag`) into ``trajectory.png`` (the executed trajectory over the map,
the predicted potential), ``replans.gif`` (the re-plans with the predicted horizon) and
``metrics.json``; the metrics are printed at the end.

    python -m npfield_ros1.ros.demo [--out out/demo] [--planner npfield_ros1/NPFieldDynamicMLP]
"""

import argparse
import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from npfield_ros1.bag import BagError
from npfield_ros1.resources import config_file, share_dir
from npfield_ros1.ros.errors import DemoError

# The first wide office scene of the multi set whose start and goal keep 0.8 m from the
# walls at the simulator's 0.05 m (multi-007's goal is 0.35 m from one: move_base rejects it).
SCENE = ("benchmarks/scenarios/multi.json", "multi-020")
# launch/record.launch's topics (the costmaps too: npfield replay rebuilds the planner's
# inputs from them), the predicted potential and the ground truth.
TOPICS = ["/tf", "/tf_static", "/map", "/odometry/filtered", "/front/scan", "/obstacles", "/cmd_vel",
          "/move_base/global_costmap/costmap", "/move_base/global_costmap/costmap_updates",
          "/move_base/local_costmap/costmap", "/move_base/local_costmap/costmap_updates",
          "/move_base/stats", "/move_base/potential", "/move_base/goal", "/move_base/cancel", "/move_base/result",
          "/move_base/feedback", "/move_base/status", "/move_base/current_goal",
          "/husky_sim/ground_truth/pose", "/husky_sim/ground_truth/walkers", "/husky_sim/ground_truth/collision",
          "/husky_sim/ground_truth/min_clearance", "/diagnostics"]


def _scene(name):
    from npfield_ros1.bench.scenes import load_scenes

    path = share_dir() / SCENE[0]
    if not path.is_file():
        raise DemoError("%s: the demo's scene set is in the source checkout" % path)
    scenes = {s.id: s for s in load_scenes(path)}
    if name not in scenes:
        raise DemoError("%s: no scene %r" % (path, name))
    return scenes[name]


def _sim_config(scene, out: Path) -> Path:
    """config/sim.yaml with the scene's world: its map (at the simulator's 0.05 m), start
    and walkers."""
    cfg = yaml.safe_load(config_file("sim.yaml").read_text())
    world = dict(cfg["world"])
    world["map"] = {"generator": scene.map["generator"], "seed": int(scene.map["seed"]),
                    "size": float(scene.map["size"]), "resolution": 0.05}
    world["start"] = [float(v) for v in scene.start]
    # The scene's walkers are timed to cross where a robot starting at t = 0 would be; here
    # the world runs before the goal is sent, so they walk their routes back and forth.
    world["walkers"] = [dict(dataclasses.asdict(w), mode="pingpong", start_delay=0.0) for w in scene.walkers]
    cfg["world"] = world
    path = out / "sim_world.yaml"
    path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return path


def _stop(proc, sig=signal.SIGINT, wait=20.0):
    if proc is None or proc.poll() is not None:
        return
    os.killpg(proc.pid, sig)
    try:
        proc.wait(wait)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(5.0)


def _drive(scene, planner: str, out: Path, env) -> tuple:
    import actionlib
    import rospy
    from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal

    end = time.time() + 60.0
    while True:
        try:
            rospy.init_node("npfield_demo", anonymous=True, disable_signals=True)
            break
        except Exception:
            if time.time() > end:
                raise DemoError("no ROS master came up (see %s)" % (out / "roslaunch.log"))
            time.sleep(0.5)
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    if not client.wait_for_server(rospy.Duration(120.0)):
        raise DemoError("no move_base action server within 120 s (see %s)" % (out / "roslaunch.log"))
    short = planner.split("/")[-1]
    topics = TOPICS + ["/move_base/%s/local_plan" % short, "/move_base/%s/global_plan" % short]
    bag = out / "run.bag"
    rec = subprocess.Popen(["rosbag", "record", "-O", str(bag), "--lz4"] + topics, env=env,
                           stdout=open(out / "rosbag.log", "w"), stderr=subprocess.STDOUT, start_new_session=True)
    try:
        time.sleep(4.0)  # the recorder's subscriptions, the costmaps and the first tracks
        g = MoveBaseGoal()
        g.target_pose.header.frame_id, g.target_pose.header.stamp = "map", rospy.Time.now()
        g.target_pose.pose.position.x, g.target_pose.pose.position.y = scene.goal[0], scene.goal[1]
        yaw = scene.goal[2] if len(scene.goal) > 2 else 0.0
        g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        print("demo: goal (%.2f, %.2f, %.2f) sent to move_base (%s, %d walkers)" % (
            scene.goal[0], scene.goal[1], yaw, planner, len(scene.walkers)), flush=True)
        client.send_goal(g)
        done = client.wait_for_result(rospy.Duration(scene.max_time + 30.0))
        if not done:
            client.cancel_goal()
        state, text = client.get_state(), client.get_goal_status_text()
        time.sleep(1.0)  # the result into the bag
    finally:
        _stop(rec)
    # rosbag's recorder closes the bag (run.bag.active -> run.bag) after its wrapper exits.
    end = time.time() + 15.0
    while time.time() < end and not (bag.is_file() and not Path(str(bag) + ".active").exists()):
        time.sleep(0.2)
    if not bag.is_file():
        raise DemoError("rosbag wrote no %s (see %s)" % (bag, out / "rosbag.log"))
    return done, state, text, bag


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="the simulated Husky stack, one goal, recorded and reported")
    ap.add_argument("--out", default="out/demo")
    ap.add_argument("--planner", default="npfield_ros1/NPFieldDynamicMLP")
    ap.add_argument("--scene", default=SCENE[1])
    ap.add_argument("--port", type=int, default=11611, help="the demo's own ROS master")
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    try:
        scene = _scene(args.scene)
        sim = _sim_config(scene, out)
        env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % args.port)
        os.environ["ROS_MASTER_URI"] = env["ROS_MASTER_URI"]
        launch = subprocess.Popen(["roslaunch", "-p", str(args.port), "npfield_ros1", "sim_navigation.launch",
                                   "local_planner:=%s" % args.planner, "sim_config:=%s" % sim], env=env,
                                  stdout=open(out / "roslaunch.log", "w"), stderr=subprocess.STDOUT,
                                  start_new_session=True)
        try:
            done, state, text, bag = _drive(scene, args.planner, out, env)
        finally:
            _stop(launch)
        from npfield_ros1.bag import read_run
        from npfield_ros1.bag.report import write_report
        from npfield_ros1.geometry.polygon import DEFAULT_FOOTPRINTS, load_footprints

        footprint = load_footprints(DEFAULT_FOOTPRINTS)["husky_folded"].polygon
        run = read_run(bag)
        m = write_report(run, footprint, out, title="%s on %s: %s" % (args.planner.split("/")[-1], scene.id, text))
    except (DemoError, BagError) as exc:
        print("demo: error: %s" % exc, file=sys.stderr)
        return 2
    print("demo: %s in %.0f s wall; bag %s (%.1f MB)" % (m.get("result"), time.time() - t0, bag,
                                                         bag.stat().st_size / 1e6))
    print(json.dumps(m, indent=1))
    print("demo: wrote %s/trajectory.png, replans.gif, metrics.json" % out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
