#!/usr/bin/env python3
"""Benchmark: the navigation node's end-to-end latency with the whole simulated stack
running on this machine's cores (simulated world and Cartographer interface, tracker,
shim, two costmaps, move_base), per local planner, over 60 s of driving.

Each planner gets its own roslaunch (and master, on its own port) of
``sim_navigation.launch``; goals go back and forth across the default scene's walkers
through actionlib's SimpleActionClient until 60 s of CONTROLLING cycles are collected.
Reports from ``move_base/stats``: end-to-end latency (newest input stamp to the cmd_vel
publish) median / p95 / max, the plugin's solve time, missed control cycles, and
whether the simulator's ground truth reported a collision.

Run with the workspace sourced (``source .ws/devel/setup.bash``) on an otherwise idle
machine; writes benchmarks/results/stack/<planner>.json and prints a README table row.
    python benchmarks/bench_stack.py [--planners ...] [--seconds 60]
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "benchmarks" / "results" / "stack"
PLANNERS = ("npfield_ros1/NPFieldGPT", "npfield_ros1/NPFieldDynamicMLP", "npfield_ros1/MPPI")
PERIOD = 0.1  # s: sim_navigation.launch's controller_frequency, 10 Hz
GOALS = ((7.0, 2.0, 0.0), (2.0, 6.0, math.pi))  # across walker 1's track and back (the rostest's goal)


def _one(planner: str, port: int, seconds: float, nav_config: str) -> dict:
    os.environ["ROS_MASTER_URI"] = "http://localhost:%d" % port
    logs = REPO / "out" / "bench_stack"
    logs.mkdir(parents=True, exist_ok=True)
    log = open(logs / ("%s.log" % planner.split("/")[-1]), "w")
    launch = subprocess.Popen(["roslaunch", "-p", str(port), "npfield_ros1", "sim_navigation.launch",
                               "local_planner:=%s" % planner] + (["nav_config:=%s" % nav_config] if nav_config else []),
                              stdout=log, stderr=subprocess.STDOUT,
                              start_new_session=True)
    try:
        return _drive(planner, seconds)
    finally:
        os.killpg(launch.pid, signal.SIGINT)
        try:
            launch.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)


def _drive(planner: str, seconds: float) -> dict:
    import actionlib
    import rospy
    from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
    from std_msgs.msg import Bool

    from npfield_ros1.msg import NavigationStats

    end = time.time() + 60.0
    while True:  # the master comes up with roslaunch
        try:
            rospy.init_node("bench_stack", anonymous=True)
            break
        except Exception:
            if time.time() > end:
                raise
            time.sleep(0.5)
    lock = threading.Lock()
    rows, collided, overran = [], [False], {}

    def on_stats(m):
        if m.state == "CONTROLLING":
            with lock:
                rows.append((m.latency, m.solve_time, m.cycle_time, m.missed_cycles, m.header.stamp.to_sec()))
                if m.cycle_time > PERIOD:  # which cycles overran: the plugin's status says why
                    kind = m.planner_status.split(":")[0] + (":fallback" if m.fallback else "")
                    overran[kind] = overran.get(kind, 0) + 1

    rospy.Subscriber("/move_base/stats", NavigationStats, on_stats, queue_size=100)
    rospy.Subscriber("/husky_sim/ground_truth/collision", Bool, lambda m: collided.__setitem__(0, collided[0] or m.data))
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    if not client.wait_for_server(rospy.Duration(120.0)):
        raise RuntimeError("%s: no move_base action server" % planner)
    time.sleep(5.0)  # costmaps and tracks settle
    results, k, t0 = [], 0, time.time()
    missed0 = None
    while len(rows) < seconds * 10 and time.time() - t0 < 6 * seconds:
        g = MoveBaseGoal()
        x, y, yaw = GOALS[k % len(GOALS)]
        g.target_pose.header.frame_id, g.target_pose.header.stamp = "map", rospy.Time.now()
        g.target_pose.pose.position.x, g.target_pose.pose.position.y = x, y
        g.target_pose.pose.orientation.z, g.target_pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        with lock:
            if missed0 is None and rows:
                missed0 = rows[0][3]
        client.send_goal(g)
        client.wait_for_result(rospy.Duration(120.0))
        results.append(client.get_state())
        k += 1
    with lock:
        a = np.array(rows, dtype=float)
    lat, solve, cycle = 1e3 * a[:, 0], 1e3 * a[:, 1], 1e3 * a[:, 2]
    gaps = 1e3 * np.diff(a[:, 4])
    gaps = gaps[gaps < 5 * 1e3 * PERIOD]  # between consecutive CONTROLLING cycles (not across goals)
    return {"planner": planner, "cycles": len(a), "goals": len(results),
            "succeeded": int(sum(s == 3 for s in results)),
            "latency_ms": {"median": round(float(np.median(lat)), 1), "p95": round(float(np.percentile(lat, 95)), 1),
                           "max": round(float(lat.max()), 1)},
            "solve_ms": {"median": round(float(np.median(solve)), 1), "p95": round(float(np.percentile(solve, 95)), 1)},
            # the whole control cycle (inputs, navigator, plugin, publishing): latency minus this is the inputs' age
            "cycle_ms": {"median": round(float(np.median(cycle)), 1), "p95": round(float(np.percentile(cycle, 95)), 1)},
            "cycle_max_ms": round(float(cycle.max()), 1),
            # the newest input's age when the cycle started (latency less the cycle)
            "input_age_ms": {"median": round(float(np.median(lat - cycle)), 1),
                             "p95": round(float(np.percentile(lat - cycle, 95)), 1)},
            "missed_cycles": int(a[-1, 3] - a[0, 3]),
            # cmd_vel's period: the cycles start on odometry (odometry_sync_window), within half its interval of the tick
            "cmd_period_ms": {"mean": round(float(gaps.mean()), 1), "p5": round(float(np.percentile(gaps, 5)), 1),
                              "p95": round(float(np.percentile(gaps, 95)), 1)},
            # cycles whose own time passed the period, by plugin status (the rest of the missed
            # ones started late: the loop's thread waited for the CPU or the interpreter)
            "overran_by_status": dict(sorted(overran.items())), "collision": bool(collided[0]),
            "load_average": [round(v, 2) for v in os.getloadavg()]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS))
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--nav-config", default="", help="the navigation node's YAML (default: config/navigation.yaml)")
    ap.add_argument("--tag", default="", help="results go to <planner><tag>.json")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--port", type=int, default=11411, help=argparse.SUPPRESS)
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    if args.one:  # a child: one planner, its own master and rospy
        r = _one(args.one, args.port, args.seconds, args.nav_config)
        (OUT / ("%s%s.json" % (args.one.split("/")[-1], args.tag))).write_text(json.dumps(r, indent=1) + "\n")
        return
    print("| local planner | cycles | goals reached | end-to-end latency median / p95 / max [ms] | plugin solve "
          "median / p95 [ms] | control cycle median / p95 [ms] | missed cycles | collision |")
    print("|---|---|---|---|---|---|---|---|")
    for i, p in enumerate(args.planners):
        subprocess.run([sys.executable, __file__, "--one", p, "--port", str(args.port + i), "--seconds",
                        str(args.seconds), "--nav-config", args.nav_config, "--tag", args.tag], check=True)
        r = json.loads((OUT / ("%s%s.json" % (p.split("/")[-1], args.tag))).read_text())
        print("| %s | %d | %d / %d | %.1f / %.1f / %.1f | %.1f / %.1f | %.1f / %.1f | %d | %s |" % (
            p.split("/")[-1], r["cycles"], r["succeeded"], r["goals"], r["latency_ms"]["median"],
            r["latency_ms"]["p95"], r["latency_ms"]["max"], r["solve_ms"]["median"], r["solve_ms"]["p95"],
            r["cycle_ms"]["median"], r["cycle_ms"]["p95"], r["missed_cycles"], "yes" if r["collision"] else "no"),
            flush=True)


if __name__ == "__main__":
    main()
