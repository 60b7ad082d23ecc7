#!/usr/bin/env python3
"""rostest: a short simulated run recorded with record:=true and replayed.

The goal (2 m east, past the walkers' crossing) goes through actionlib's
SimpleActionClient; after its result the recorder is shut down (rosnode kill: it closes
and indexes the bag). Offline, without the master: npfield_ros1.bag.replay with the
same planner on the recorded inputs (the costmaps with their updates, tf, odometry, the
tracked walkers, the recorded global plan): most CONTROLLING cycles replayed, commands
close to the recorded ones, the report and the replay's bag written. Live: the bag
played with --clock into launch/playback.launch under a second master (sim time): the
navigation node in replay/ takes the recorded goal and publishes its own commands and
~stats on the recorded data.
"""

import json
import os
import shutil
import signal
import subprocess
import time
import unittest
from pathlib import Path

import actionlib
import rosnode
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from move_base_msgs.msg import MoveBaseAction

from ros_helpers import move_base_goal

PLANNER = "npfield_ros1/NPFieldDynamicMLP"
PLAYBACK_PORT = 11655


class TestRecordReplay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_record_replay")
        cls.dir = Path(os.path.expanduser(rospy.get_param("~record_dir")))
        client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        assert client.wait_for_server(rospy.Duration(60.0)), "no move_base action server"
        rospy.wait_for_message("/move_base/local_costmap/costmap", rospy.AnyMsg, timeout=30.0)
        time.sleep(1.0)  # the recorder's subscriptions
        client.send_goal(move_base_goal(4.0, 6.0, 0.0))
        cls.done = client.wait_for_result(rospy.Duration(45.0))
        cls.state = client.get_state()
        time.sleep(0.5)  # the result into the bag
        rosnode.kill_nodes(["/record"])
        end = time.time() + 20.0
        cls.bag = None
        while time.time() < end:
            bags = sorted(cls.dir.glob("run_*.bag"))
            if bags and not list(cls.dir.glob("*.active")):
                cls.bag = bags[-1]
                break
            time.sleep(0.2)

    passed = 0

    @classmethod
    def tearDownClass(cls):
        if cls.passed == 3:
            shutil.rmtree(cls.dir, ignore_errors=True)
            return
        for bag in cls.dir.glob("*.bag"):  # megabytes each; after a failure the logs and the report stay
            bag.unlink()

    def test_1_the_run_was_recorded(self):
        self.assertTrue(self.done, "no result within 45 s")
        self.assertEqual(self.state, GoalStatus.SUCCEEDED)
        self.assertIsNotNone(self.bag, "no closed bag in %s: %s" % (self.dir, list(self.dir.glob("*"))))
        type(self).passed += 1

    def test_2_offline_replay(self):
        from npfield_ros1.bag.replay import ReplayConfig, replay

        self.assertIsNotNone(self.bag)
        out = self.dir / "replayed.bag"
        r = replay(self.bag, ReplayConfig(planner=PLANNER), out_bag=out, report_dir=self.dir / "report")
        m = json.loads((self.dir / "report" / "replay.json").read_text())
        rospy.loginfo("record_replay: %s" % json.dumps(m))
        self.assertEqual(m["notes"], [], "the recorded costmaps, tf, plan and obstacles are all there")
        self.assertEqual(m["skipped_spans"], [])
        controlling = m["control_instants"] - sum(v for k, v in m["skipped_instants"].items()
                                                  if k.startswith("recorded state"))
        self.assertGreater(controlling, 30)
        self.assertGreaterEqual(m["replayed"], 0.9 * controlling, m["skipped_instants"])
        diff = m["command_difference"]
        self.assertEqual(diff["compared"], m["replayed"])
        # The same planner on the same inputs: close to what it commanded (not equal: the
        # node read its inputs at the start of each cycle, the replay at its end).
        self.assertLess(diff["rms_v_mps"], 0.15, diff)
        self.assertLess(diff["rms_w_radps"], 0.5, diff)
        self.assertGreater(m["predicted_clearance_m"]["min"], 0.0)
        self.assertGreater(m["replan_ms"]["median"], 0.0)
        self.assertTrue((self.dir / "report" / "replay.png").is_file())
        from npfield_ros1.bag.stream import BagStream

        with BagStream(out) as b:
            counts = {}
            for c in b.connections:
                counts[c.topic] = counts.get(c.topic, 0) + b.counts.get(c.id, 0)
        self.assertEqual(counts["/replay/cmd_vel"], m["replayed"])
        self.assertEqual(counts["/replay/local_plan"], m["replayed"])
        type(self).passed += 1

    def test_3_live_playback(self):
        """rosbag play --clock into playback.launch under a second master: the node in
        replay/ takes the recorded goal and commands on the recorded data."""
        self.assertIsNotNone(self.bag)
        env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % PLAYBACK_PORT)
        log = open(self.dir / "playback.log", "w")
        proc = subprocess.Popen(["roslaunch", "-p", str(PLAYBACK_PORT), "npfield_ros1", "playback.launch",
                                 "bag:=%s" % self.bag, "local_planner:=%s" % PLANNER], env=env,
                                stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            # The recording starts with the stack's start-up: the goal comes some 20 s into it.
            stats = _echo(env, "/replay/move_base/stats", "m.state == 'CONTROLLING'", 3, deadline=time.time() + 90.0)
            speeds = _echo(env, "/replay/cmd_vel", "True", 3, deadline=time.time() + 10.0)
            sim = subprocess.run(["rosparam", "get", "/use_sim_time"], env=env, capture_output=True, text=True,
                                 timeout=10.0)
        finally:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(20.0)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
            log.close()
        self.assertEqual(len(stats), 3, "no CONTROLLING ~stats from the replayed node (%s)" % (self.dir / "playback.log"))
        self.assertEqual(len(speeds), 3)
        self.assertEqual(sim.stdout.strip(), "true")
        type(self).passed += 1


def _echo(env, topic, condition, n, deadline):
    """The first n messages on ``topic`` (YAML texts) meeting the rostopic filter
    ``condition``, retried until the master and the publisher are up; [] at the deadline."""
    while time.time() < deadline:
        try:
            out = subprocess.run(["rostopic", "echo", "-n", str(n), "--filter", condition, topic], env=env,
                                 capture_output=True, text=True, timeout=max(1.0, deadline - time.time()))
        except subprocess.TimeoutExpired:
            return []
        msgs = [m for m in out.stdout.split("---") if m.strip()]
        if len(msgs) >= n:
            return msgs[:n]
        time.sleep(1.0)
    return []


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "test_record_replay", TestRecordReplay)
