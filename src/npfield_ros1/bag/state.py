"""The navigation node's view at a recorded instant: every input topic of a replay
updates its newest state here, and the instant asks for the pose, the velocity, the
planners' grid and the obstacles with the node's rules (a stale transform or odometry
is a reason not to plan; tracks older than ``obstacles_timeout`` are not used; the local
costmap is laid over the global one)."""

import math
from collections import Counter

import numpy as np

from npfield_ros1.bag.inputs import (CostmapInput, MapInput, TfTree, TrackedObstacles, compose, frame_of, in_frame,
                                     obstacles_of, stamp_of, yaw_of)

GOAL_ROLES = ("current_goal", "action_goal", "simple_goal")  # the first recorded one is the goal source


class RecordedState:
    def __init__(self, cfg, roles: dict):
        self.cfg, self.roles = cfg, roles
        self.tf = TfTree()
        self.gcm = CostmapInput(roles["global_costmap"][0].topic) if "global_costmap" in roles else None
        self.lcm = CostmapInput(roles["local_costmap"][0].topic) if "local_costmap" in roles else None
        self.map = MapInput(roles["map"][0].topic) if "map" in roles else None
        self.tracked = None
        if cfg.obstacles == "tracker":
            from npfield_ros1.config import from_dict, read_yaml
            from npfield_ros1.resources import config_file
            from npfield_ros1.tracking import TrackerConfig

            section = read_yaml(config_file("tracker.yaml")).get("tracker") or {}
            self.tracked = TrackedObstacles(from_dict(TrackerConfig, section, "tracker.yaml: tracker"), cfg.global_frame)
        self.goal_role = next((r for r in GOAL_ROLES if r in roles), None)
        self.odom = None  # (stamp, frame, (x, y, yaw), v, w)
        self.obstacles = None  # (stamp, frame, [MovingObstacle])
        self.goal = None  # (x, y, yaw) in the global frame
        self.new_goal = False  # set by a goal, cleared by the replayer
        self.new_plan = None  # ((N, 2) path, goal yaw): a recorded global plan not yet given to the plugin
        self.offset = None  # header time - bag time, from the newest stamped input
        self.prev_pose = None  # (stamp, pose): the velocity when no odometry was recorded
        self.rejected = Counter()
        self._world_key, self._world = None, None
        self.last_grid = None

    def handlers(self) -> dict:
        """role -> fn(msg, bag time [s]) for the roles this state reads."""
        h = {"tf": self._tf, "tf_static": self._tf, "odom": self._odom, "obstacles": self._obstacles,
             "map": self._map, "map_updates": lambda m, t: self.map.update(m), "global_plan": self._plan}
        if self.gcm is not None:
            h.update({"global_costmap": lambda m, t: self.gcm.full(m),
                      "global_costmap_updates": lambda m, t: self.gcm.update(m)})
        if self.lcm is not None:
            h.update({"local_costmap": lambda m, t: self.lcm.full(m),
                      "local_costmap_updates": lambda m, t: self.lcm.update(m)})
        if self.goal_role:
            h[self.goal_role] = self._goal
        if self.tracked is not None:
            h["scan"] = lambda m, t: self.tracked.scan(m, self.tf)
        return {r: fn for r, fn in h.items() if r in self.roles}

    # -- messages ---------------------------------------------------------------------------
    def clock(self, stamp: float, t: float) -> None:
        if stamp > 0:
            self.offset = stamp - t

    def _tf(self, m, t):
        self.tf.add(m)

    def _odom(self, m, t):
        p, tw = m.pose.pose, m.twist.twist
        stamp = stamp_of(m.header)
        self.clock(stamp, t)
        v, w = float(tw.linear.x), float(tw.angular.z)
        if math.isfinite(v) and math.isfinite(w):
            self.odom = (stamp, frame_of(m.header.frame_id), (p.position.x, p.position.y, yaw_of(p.orientation)), v, w)
        else:
            self.odom = None  # as the node: a NaN odometry stops the robot until a finite one arrives

    def _obstacles(self, m, t):
        self.obstacles = (stamp_of(m.header), frame_of(m.header.frame_id), obstacles_of(m, self.roles["obstacles"][0].topic))

    def _map(self, m, t):
        self.map.full(m)
        if self.tracked is not None:
            self.tracked.set_map(self.map.static_map())

    def _in_global(self, p, frame):
        """Pose ``p`` given in ``frame`` in the global frame; None without the transform."""
        if frame == self.cfg.global_frame:
            return p
        found = self.tf.lookup(self.cfg.global_frame, frame)
        return None if found is None else compose(found[0], p)

    def _goal(self, m, t):
        ps = m.goal.target_pose if self.goal_role == "action_goal" else m
        p = (float(ps.pose.position.x), float(ps.pose.position.y), yaw_of(ps.pose.orientation))
        g = self._in_global(p, frame_of(ps.header.frame_id) or self.cfg.global_frame)
        if g is None or not all(math.isfinite(v) for v in g):
            self.rejected[self.roles[self.goal_role][0].topic] += 1
            return
        self.goal, self.new_goal = g, True

    def _plan(self, m, t):
        if not m.poses:
            return
        path = np.array([[p.pose.position.x, p.pose.position.y] for p in m.poses], dtype=np.float64)
        yaw = self.goal[2] if self.goal is not None else yaw_of(m.poses[-1].pose.orientation)
        if self.goal is None:
            self.goal = (float(path[-1, 0]), float(path[-1, 1]), yaw)
        self.new_plan = (path, yaw)

    # -- the view at an instant (a str is the reason it is not there) -----------------------
    def pose(self, now):
        c = self.cfg
        if "tf" in self.roles:
            found = self.tf.lookup(c.global_frame, c.base_frame)
            if found is not None:
                pose, stamp = found
                if math.isfinite(stamp) and now - stamp > c.transform_tolerance:
                    return "stale transform %s <- %s" % (c.global_frame, c.base_frame)
                return pose
        if self.odom is None:
            return "no robot pose (tf %s <- %s or odometry)" % (c.global_frame, c.base_frame)
        stamp, frame, p, _, _ = self.odom
        if now - stamp > c.transform_tolerance:
            return "stale odometry"
        if "tf" not in self.roles:
            return p  # no tf recorded at all: the odometry frame is taken as the global one
        return self._in_global(p, frame) or "no transform %s <- %s for the odometry pose" % (c.global_frame, frame)

    def velocity(self, now, pose):
        if "odom" in self.roles:
            if self.odom is None:
                return "no finite odometry"
            if now - self.odom[0] > self.cfg.transform_tolerance:
                return "stale odometry"
            return self.odom[3], self.odom[4]
        # No odometry recorded: the velocity from the pose's change since the last instant.
        prev, self.prev_pose = self.prev_pose, (now, pose)
        if prev is None or now - prev[0] <= 1e-6:
            return 0.0, 0.0
        dt = now - prev[0]
        dx, dy = pose[0] - prev[1][0], pose[1] - prev[1][1]
        dyaw = math.atan2(math.sin(pose[2] - prev[1][2]), math.cos(pose[2] - prev[1][2]))
        return (dx * math.cos(pose[2]) + dy * math.sin(pose[2])) / dt, dyaw / dt

    def global_grid(self):
        src = self.gcm if self.gcm is not None else self.map
        return src.grid(), src.version

    def world_grid(self):
        """The planners' grid: the global costmap (or the map) with the local costmap over
        it, as the navigator builds it; the same object while nothing changed."""
        from npfield_ros1.navigation import overlay

        g, version = self.global_grid()
        if g is None:
            return "no %s yet" % ("global costmap" if self.gcm is not None else "map")
        local, lpose = (self.lcm.grid() if self.lcm is not None else None), None
        if local is not None:
            found = self.tf.lookup(self.cfg.global_frame, self.lcm.frame)
            if found is None:
                return "no transform %s <- %s for the local costmap" % (self.cfg.global_frame, self.lcm.frame)
            lpose = tuple(round(v, 9) for v in found[0])
        key = (id(g), version, None if local is None else (id(local), self.lcm.version), lpose)
        if key != self._world_key:
            self._world_key = key
            self._world = g if local is None else overlay(g, local, lpose)
        self.last_grid = g
        return self._world

    def current_obstacles(self, now):
        c = self.cfg
        if c.obstacles == "recorded":
            latest = self.obstacles
        elif self.tracked is not None and self.tracked.latest is not None:
            latest = (self.tracked.latest[0], c.global_frame, self.tracked.latest[1])
        else:
            latest = None
        if latest is None or now - latest[0] > c.obstacles_timeout:
            return []
        stamp, frame, obs = latest
        if obs and frame and frame != c.global_frame:
            found = self.tf.lookup(c.global_frame, frame)
            if found is None:
                return []
            obs = in_frame(obs, found[0])
        return list(obs)
