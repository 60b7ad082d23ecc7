"""Which recorded topics a replay reads, found by the names the navigation stack uses
(under the robot's namespace, found from the bag or given), and what is missing."""

import re
from typing import Dict, List

from npfield_ros1.bag.errors import BagError

# role -> names relative to the robot namespace, first found wins ("/..." absolute)
NAMES = {
    "tf": ["/tf"],
    "tf_static": ["/tf_static"],
    "odom": ["odometry/filtered"],
    "scan": ["front/scan"],
    "obstacles": ["obstacles"],
    "map": ["map", "rtabmap/grid_map"],
    "map_updates": ["map_updates"],
    "global_costmap": ["move_base/global_costmap/costmap"],
    "global_costmap_updates": ["move_base/global_costmap/costmap_updates"],
    "local_costmap": ["move_base/local_costmap/costmap"],
    "local_costmap_updates": ["move_base/local_costmap/costmap_updates"],
    "stats": ["move_base/stats"],
    # with the driver shim in front, the navigation's own commands are npfield/cmd_vel
    "cmd_vel": ["npfield/cmd_vel", "cmd_vel"],
    "current_goal": ["move_base/current_goal"],
    "action_goal": ["move_base/goal"],
    "simple_goal": ["move_base_simple/goal"],
}
PATTERNS = {"global_plan": r"move_base/[^/]+/global_plan", "local_plan": r"move_base/[^/]+/local_plan"}
# What the namespace is read from, most specific first.
ANCHORS = ("move_base/stats", "odometry/filtered", "move_base/goal", "move_base/current_goal")


def find_namespace(topics: List[str], given: str = "") -> str:
    """The robot namespace ("/" or "/husky1/"): ``given``, else the one the bag's navigation
    topics live under; several robots in one bag need ``given``."""
    if given:
        return "/" + given.strip("/") + "/" if given.strip("/") else "/"
    for anchor in ANCHORS:
        found = sorted({t[:-len(anchor)] for t in topics if t.endswith("/" + anchor) and "/replay/" not in t})
        if len(found) > 1:
            raise BagError("%s topics of several robots (%s): choose one with --ns" % (anchor, ", ".join(found)))
        if found:
            return found[0]
    return "/"


def resolve(connections, ns: str) -> Dict[str, list]:
    """role -> the connections of the first name found for it (several publishers of one
    topic are one topic)."""
    by_topic: Dict[str, list] = {}
    for c in connections:
        by_topic.setdefault(c.topic, []).append(c)
    out: Dict[str, list] = {}
    for role, names in NAMES.items():
        for name in names:
            topic = name if name.startswith("/") else ns + name
            if topic in by_topic:
                out[role] = by_topic[topic]
                break
    for role, pat in PATTERNS.items():
        rx = re.compile("^" + re.escape(ns) + pat + "$")
        hits = sorted(t for t in by_topic if rx.match(t))
        if hits:
            out[role] = [c for t in hits[:1] for c in by_topic[t]]
    return out


def check(roles: Dict[str, list], ns: str, obstacles: str, path, topics: List[str]) -> List[str]:
    """The inputs a replay cannot do without, as a BagError naming each; returns notes on
    what it does without."""
    missing, notes = [], []
    if "tf" not in roles and "odom" not in roles:
        missing.append("the robot pose (/tf or %sodometry/filtered)" % ns)
    if "global_costmap" not in roles and "map" not in roles:
        missing.append("a map (%smove_base/global_costmap/costmap or %smap)" % (ns, ns))
    if not any(r in roles for r in ("current_goal", "action_goal", "simple_goal", "global_plan")):
        missing.append("the goal (%smove_base/current_goal, %smove_base/goal or %smove_base_simple/goal)" % (ns, ns, ns))
    if "stats" not in roles and "cmd_vel" not in roles:
        missing.append("the control instants (%smove_base/stats or %scmd_vel)" % (ns, ns))
    if obstacles == "recorded" and "obstacles" not in roles:
        missing.append("the tracked obstacles (%sobstacles; --obstacles tracker estimates them from the scans, "
                       "--obstacles none replays without)" % ns)
    if obstacles == "tracker":
        if "scan" not in roles:
            missing.append("the laser scans for --obstacles tracker (%sfront/scan)" % ns)
        if "map" not in roles:
            missing.append("the static map for --obstacles tracker (%smap)" % ns)
    if missing:
        raise BagError("%s: missing %s (the bag has: %s)" % (path, "; ".join(missing), ", ".join(topics) or "no topics"))
    if "global_costmap" not in roles:
        notes.append("no recorded costmaps: the planner sees the static map only (no laser obstacles)")
    if "global_plan" not in roles:
        notes.append("no recorded global plan: re-planned with the global planner for each goal")
    if "tf" not in roles:
        notes.append("no /tf: the odometry pose is taken as the pose in the global frame")
    return notes


def register_types(store, connections, path) -> None:
    """Types the typestore lacks (move_base_msgs, ...) from the definitions the bag carries;
    a BagError naming the topic when a needed type has none."""
    from rosbags.typesys import get_types_from_msg

    for c in connections:
        if c.msgtype in store.types:
            continue
        try:
            if not c.msgdef.data.strip():
                raise ValueError("no definition in the bag")
            store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        except Exception as exc:  # rosbags' parser raises several types for a bad definition
            raise BagError("%s: %s: unknown message type %s (%s)" % (path, c.topic, c.msgtype, exc)) from None
