#!/usr/bin/env python3
"""rostest: the costmap node reads ``static/octomap_file`` and projects the OctoMap over its
footprint's height band (costmap_common.yaml's folded band, footprint_outstretched.yaml's arm
band); no map topic is needed. The obstacle tracker reads ``~octomap_file`` as its static
map (it reports holding it on /diagnostics) and exits 2 naming a missing file."""

import shutil
import subprocess
import tempfile
import threading
import time
import unittest
from pathlib import Path

import numpy as np
import roslaunch.core
import roslaunch.scriptapi
import rospkg
import rospy
import rostest
import tf2_ros
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import OccupancyGrid

from npfield_ros1.maps.octomap import OctoMap
from ros_helpers import Latest

VOXEL = 0.05


def _box(x0, x1, y0, y1, z0, z1):
    axes = [np.arange(round(a / VOXEL), round(b / VOXEL)) * VOXEL + VOXEL / 2 for a, b in ((x0, x1), (y0, y1), (z0, z1))]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


class TestCostmapOctomap(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_costmap_octomap")
        cls.dir = Path(tempfile.mkdtemp(prefix="npfield_octomap_"))
        # A wall at y 0-0.1 m (0-1.5 m high) and a table top at 0.70-0.80 m over x 1-2, y 1-1.6 m.
        pts = np.concatenate([_box(0.0, 3.0, 0.0, 0.1, 0.05, 1.5), _box(1.0, 2.0, 1.0, 1.6, 0.70, 0.80)])
        cls.octomap = OctoMap.from_points(VOXEL, pts).write(cls.dir / "room.bt")
        config = Path(rospkg.RosPack().get_path("npfield_ros1")) / "config"
        cls.launch = roslaunch.scriptapi.ROSLaunch()
        cls.launch.start()
        cls.processes = []
        for name, extra in (("octo_folded", ()), ("octo_arm", ("footprint_outstretched.yaml",))):
            params = yaml.safe_load((config / "costmap_common.yaml").read_text())
            for f in ("costmap_global.yaml",) + extra:
                params.update(yaml.safe_load((config / f).read_text()))
            params["static"]["octomap_file"] = str(cls.octomap)
            params["plugins"] = [{"name": "static", "type": "costmap_2d::StaticLayer"}]  # the raw cells
            rospy.set_param("/%s" % name, params)
            cls.processes.append(cls.launch.launch(roslaunch.core.Node("npfield_ros1", "costmap", name=name,
                                                                       output="screen")))
        # The tracker on the same file, as husky_npfield.launch octomap_file:= starts it.
        params = yaml.safe_load((config / "tracker.yaml").read_text())
        params["octomap_file"] = str(cls.octomap)
        rospy.set_param("/octo_tracker", params)
        cls.processes.append(cls.launch.launch(roslaunch.core.Node("npfield_ros1", "obstacle_tracker",
                                                                   name="octo_tracker", output="screen")))
        cls.diag = Latest("/diagnostics", DiagnosticArray)
        cls.tf = tf2_ros.TransformBroadcaster()
        cls.stop = threading.Event()
        threading.Thread(target=cls._broadcast, daemon=True).start()
        cls.grids = {n: Latest("/%s/costmap" % n, OccupancyGrid) for n in ("octo_folded", "octo_arm")}

    @classmethod
    def tearDownClass(cls):
        cls.stop.set()
        for p in cls.processes:
            p.stop()
        cls.launch.stop()
        shutil.rmtree(cls.dir, ignore_errors=True)

    @classmethod
    def _broadcast(cls):
        while not cls.stop.is_set() and not rospy.is_shutdown():
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = rospy.Time.now(), "map", "base_link"
            t.transform.translation.x, t.transform.translation.y, t.transform.rotation.w = 2.5, 0.6, 1.0
            cls.tf.sendTransform(t)
            time.sleep(0.05)

    def _cells(self, name):
        msg = self.grids[name].wait(timeout=45.0)
        self.assertIsNotNone(msg, "no /%s/costmap" % name)
        v = np.asarray(msg.data, np.int8).reshape(msg.info.height, msg.info.width)
        o, r = msg.info.origin.position, msg.info.resolution
        return lambda x, y: int(v[int((y - o.y) / r), int((x - o.x) / r)]), msg

    def test_each_footprint_sees_its_band(self):
        folded, msg = self._cells("octo_folded")
        arm, msg_arm = self._cells("octo_arm")
        for m in (msg, msg_arm):  # the static map's extent at the costmap's 0.05 m
            self.assertEqual((m.info.width, m.info.height, round(m.info.resolution, 6)), (60, 32, 0.05))
        self.assertEqual(folded(1.5, 0.05), 100)  # the wall: both
        self.assertEqual(arm(1.5, 0.05), 100)
        self.assertEqual(arm(1.5, 1.3), 100)  # the table top: the outstretched arm only
        self.assertNotEqual(folded(1.5, 1.3), 100)
        self.assertNotEqual(folded(0.5, 1.3), 100)  # beside the table: neither
        self.assertNotEqual(arm(0.5, 1.3), 100)

    def test_the_tracker_holds_the_octomap_as_its_static_map(self):
        def tracker(arr):
            return [st for st in arr.status if st.hardware_id == "/octo_tracker"]

        arr = self.diag.wait(lambda a: tracker(a), timeout=30.0)
        self.assertIsNotNone(arr, "no /diagnostics from the tracker")
        st = tracker(arr)[0]
        values = {kv.key: kv.value for kv in st.values}
        # No scans come: the map is there, the first scan is awaited (not "waiting for a map").
        self.assertTrue(st.message.startswith("waiting for the first scan"), st.message)
        self.assertTrue(values["static map"].startswith("%s (husky_folded band 0.1-0.6 m), 60 x 32 cells at 0.05 m"
                                                        % self.octomap), values["static map"])

    def test_the_tracker_exits_2_naming_a_missing_file(self):
        missing = self.dir / "missing.bt"
        r = subprocess.run(["rosrun", "npfield_ros1", "obstacle_tracker", "__name:=octo_tracker_bad",
                            "_octomap_file:=%s" % missing], capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("octomap_file: %s: file not found" % missing, r.stderr)


if __name__ == "__main__":
    rostest.rosrun("npfield_ros1", "costmap_octomap", TestCostmapOctomap)
