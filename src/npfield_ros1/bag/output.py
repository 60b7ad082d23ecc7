"""The replay's bag: the input's messages copied as they are (raw bytes, the input's
connections with their definitions, callers and latching) plus the replayed planner's
``replay/local_plan`` (nav_msgs/Path) and ``replay/cmd_vel`` (geometry_msgs/Twist), with
rosbags' writer. Written to a hidden temporary beside the target and renamed into place
when complete; an error removes it."""

import math
import os
from pathlib import Path

from npfield_ros1.bag.errors import BagError

PLAN_TOPIC, CMD_TOPIC = "replay/local_plan", "replay/cmd_vel"


class OutputBag:
    def __init__(self, path, input_path, connections, store, ns: str = "/"):
        from rosbags.rosbag1 import Writer, WriterError

        self.path = Path(path)
        if self.path.resolve() == Path(input_path).resolve():
            raise BagError("%s: the replay's bag must not be the input bag" % self.path)
        if not self.path.parent.is_dir():
            raise BagError("%s: no such directory" % self.path.parent)
        self.tmp = self.path.with_name(".%s.partial-%d" % (self.path.name, os.getpid()))
        if self.tmp.exists():
            self.tmp.unlink()
        self.store = store
        self.plan_topic, self.cmd_topic = ns + PLAN_TOPIC, ns + CMD_TOPIC
        self.writer = Writer(self.tmp)
        self.writer.set_compression(Writer.CompressionFormat.LZ4)
        try:
            self.writer.open()
            self.conns, seen = {}, {}
            for c in connections:
                if c.topic in (self.plan_topic, self.cmd_topic):
                    continue  # an earlier replay's output: replaced by this one's
                key = (c.topic, c.msgtype, c.msgdef.data, c.digest, c.ext.callerid, c.ext.latching)
                if key not in seen:
                    seen[key] = self.writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest,
                                                           callerid=c.ext.callerid, latching=c.ext.latching)
                self.conns[c.id] = seen[key]
            self.plan = self.writer.add_connection(self.plan_topic, "nav_msgs/msg/Path", typestore=store)
            self.cmd = self.writer.add_connection(self.cmd_topic, "geometry_msgs/msg/Twist", typestore=store)
        except (WriterError, OSError) as exc:
            self.abort()
            raise BagError("%s: cannot write: %s" % (self.path, exc)) from None

    def copy(self, conn, t_ns: int, raw: bytes) -> None:
        out = self.conns.get(conn.id)
        if out is not None:
            self.writer.write(out, t_ns, raw)

    def write_command(self, t_ns: int, v: float, w: float) -> None:
        T = self.store.types
        V3 = T["geometry_msgs/msg/Vector3"]
        msg = T["geometry_msgs/msg/Twist"](linear=V3(x=float(v), y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=float(w)))
        self.writer.write(self.cmd, t_ns, self.store.serialize_ros1(msg, "geometry_msgs/msg/Twist"))

    def write_plan(self, t_ns: int, stamp: float, frame: str, poses) -> None:
        """poses (K, >= 3) x, y, yaw in ``frame``."""
        T = self.store.types
        Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
        Pose, Point, Quat = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
        sec = int(math.floor(stamp))
        header = Header(seq=0, stamp=Time(sec=sec, nanosec=min(int(round((stamp - sec) * 1e9)), 999999999)),
                        frame_id=frame)
        items = [T["geometry_msgs/msg/PoseStamped"](header=header, pose=Pose(
            position=Point(x=float(p[0]), y=float(p[1]), z=0.0),
            orientation=Quat(x=0.0, y=0.0, z=math.sin(0.5 * float(p[2])), w=math.cos(0.5 * float(p[2])))))
            for p in poses]
        msg = T["nav_msgs/msg/Path"](header=header, poses=items)
        self.writer.write(self.plan, t_ns, self.store.serialize_ros1(msg, "nav_msgs/msg/Path"))

    def close(self) -> Path:
        try:
            self.writer.close()
        except Exception as exc:
            self.abort()
            raise BagError("%s: cannot write: %s" % (self.path, exc)) from None
        os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        try:
            self.writer.abort()
        finally:
            if self.tmp.exists():
                self.tmp.unlink()
