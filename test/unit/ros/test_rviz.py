"""rviz/npfield.rviz against the stack it is meant for, statically (no master, no RViz):
every display's topic is one a node of sim_navigation.launch publishes, with the message
type the display reads; the views the package promises are all there; the fixed frame is
map. What each node publishes is read from its source (the ``rospy.Publisher`` calls of
its module and the package's ROS modules it imports) and resolved with the namespace,
name and remappings roslaunch's parser gives it, so a renamed topic fails here."""

import ast
import fnmatch
import re

import pytest
import yaml

from helpers import REPO, load_launch

RVIZ = REPO / "rviz" / "npfield.rviz"
# RViz (ROS 1) display class -> the message type it subscribes to; a display class not
# listed here fails the test (add it with its type).
DISPLAY_TYPES = {"rviz/Map": "OccupancyGrid", "rviz/Path": "Path", "rviz/MarkerArray": "MarkerArray",
                 "rviz/Marker": "Marker", "rviz/Polygon": "PolygonStamped", "rviz/LaserScan": "LaserScan",
                 "rviz/PoseArray": "PoseArray", "rviz/Pose": "PoseStamped", "rviz/Odometry": "Odometry"}
TOPIC_KEYS = ("Topic", "Marker Topic")
# What the package promises RViz shows (display name -> where its topic comes from).
REQUIRED = {
    "map": ("husky_sim", "map"),
    "global costmap": ("global_costmap", "~costmap"),
    "local costmap": ("local_costmap", "~costmap"),
    "global plan": ("move_base", "~{planner}/global_plan"),
    "local plan": ("move_base", "~{planner}/local_plan"),
    "potential": ("move_base", "~potential"),
    "horizon": ("move_base", "~horizon"),
    "scan": ("husky_sim", "front/scan"),
    "tracked obstacles": ("obstacle_tracker", "~markers"),
}


def _eval(node, consts):
    """A topic-name expression as a glob: literals and known string constants kept, any other
    part ``*`` (e.g. the local planner's name, known only at run time)."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.Name) and node.id in consts:
        return consts[node.id]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        return _eval(node.left, consts) + _eval(node.right, consts)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mod) and isinstance(node.left, ast.Constant):
        args = node.right.elts if isinstance(node.right, ast.Tuple) else [node.right]
        return node.left.value % tuple(_eval(a, consts) for a in args)
    if isinstance(node, ast.JoinedStr):
        return "".join(v.value if isinstance(v, ast.Constant) else "*" for v in node.values)
    return "*"


def _type_name(node):
    return node.attr if isinstance(node, ast.Attribute) else getattr(node, "id", "?")


def _modules(module, seen=None):
    """``module`` and the npfield_ros1.ros modules it imports, transitively."""
    seen = set() if seen is None else seen
    if module in seen:
        return seen
    path = REPO / "src" / (module.replace(".", "/") + ".py")
    if not path.is_file():
        return seen
    seen.add(module)
    for n in ast.walk(ast.parse(path.read_text())):
        if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("npfield_ros1.ros"):
            _modules(n.module, seen)
    return seen


def _calls(executable, what):
    """(name glob, message type) of every ``rospy.<what>(...)`` in the executable's modules."""
    script = (REPO / "nodes" / executable).read_text()
    main = re.search(r"from (npfield_ros1\.ros\.\w+) import main", script)
    assert main, "nodes/%s: no npfield_ros1.ros module" % executable
    out = set()
    for module in _modules(main.group(1)):
        tree = ast.parse((REPO / "src" / (module.replace(".", "/") + ".py")).read_text())
        assigned = {}
        for n in ast.walk(tree):
            if (isinstance(n, ast.Assign) and len(n.targets) == 1 and isinstance(n.targets[0], ast.Name)
                    and isinstance(n.value, ast.Constant) and isinstance(n.value.value, str)):
                assigned.setdefault(n.targets[0].id, set()).add(n.value.value)
        consts = {k: next(iter(v)) for k, v in assigned.items() if len(v) == 1}
        for n in ast.walk(tree):
            if (isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute) and n.func.attr == what
                    and getattr(n.func.value, "id", "") == "rospy" and len(n.args) >= 2):
                out.add((_eval(n.args[0], consts), _type_name(n.args[1])))
    return out


def _resolve(name, node):
    import rosgraph.names

    caller = rosgraph.names.ns_join(node.namespace, node.name)
    remaps = {rosgraph.names.resolve_name(a, caller): rosgraph.names.resolve_name(b, caller)
              for a, b in node.remap_args}
    return rosgraph.names.resolve_name(name, caller, remaps)


@pytest.fixture(scope="module")
def stack():
    """(nodes by name, published and subscribed (glob, type) per node name, the local planner)."""
    launched, params = load_launch("sim_navigation.launch")
    nodes = {n.name: n for n in launched.values() if n.package == "npfield_ros1"}
    assert {"husky_sim", "obstacle_tracker", "move_base", "global_costmap", "local_costmap"} <= set(nodes)
    pubs, subs = {}, {}
    for name, node in nodes.items():
        pubs[name] = {(_resolve(g, node), t) for g, t in _calls(node.type, "Publisher") if g != "*"}
        subs[name] = {(_resolve(g, node), t) for g, t in _calls(node.type, "Subscriber") if g != "*"}
    planner = params["/move_base/base_local_planner"].split("/")[-1]
    return nodes, pubs, subs, planner


def _displays(items):
    for d in items:
        yield d
        yield from _displays(d.get("Displays", []))  # rviz/Group


@pytest.fixture(scope="module")
def rviz():
    return yaml.safe_load(RVIZ.read_text())["Visualization Manager"]


def _topic(display):
    keys = [k for k in TOPIC_KEYS if k in display]
    return display[keys[0]] if keys else None


def test_the_fixed_frame_is_map(rviz):
    assert rviz["Global Options"]["Fixed Frame"] == "map"


def test_every_display_topic_is_published_with_its_type(rviz, stack):
    _, pubs, _, _ = stack
    published = set().union(*pubs.values())
    shown = [d for d in _displays(rviz["Displays"]) if _topic(d) is not None]
    assert len(shown) >= len(REQUIRED)
    for d in shown:
        assert d["Class"] in DISPLAY_TYPES, "%s: display class %s has no known message type" % (d["Name"], d["Class"])
        want = DISPLAY_TYPES[d["Class"]]
        topic = _topic(d)
        matches = [(g, t) for g, t in published if fnmatch.fnmatchcase(topic, g)]
        assert matches, "%s: nothing in sim_navigation.launch publishes %s" % (d["Name"], topic)
        assert any(t == want for _, t in matches), "%s: %s is %s, %s reads %s" % (
            d["Name"], topic, sorted({t for _, t in matches}), d["Class"], want)


def test_the_promised_views_are_there(rviz, stack):
    nodes, pubs, _, planner = stack
    topics = {_topic(d) for d in _displays(rviz["Displays"])}
    for what, (node, name) in REQUIRED.items():
        resolved = _resolve(name.format(planner=planner), nodes[node])
        assert resolved in topics, "no display of the %s (%s)" % (what, resolved)
        assert any(fnmatch.fnmatchcase(resolved, g) for g, _ in pubs[node]), \
            "%s does not publish %s" % (node, resolved)


def test_the_goal_tool_reaches_move_base(rviz, stack):
    _, _, subs, _ = stack
    tools = [t for t in rviz["Tools"] if t["Class"] == "rviz/SetGoal"]
    assert len(tools) == 1
    assert (tools[0]["Topic"], "PoseStamped") in subs["move_base"]


def test_a_renamed_topic_is_caught(rviz, stack):
    """The check above can fail: a display topic nobody publishes matches no publisher."""
    _, pubs, _, _ = stack
    published = set().union(*pubs.values())
    assert not any(fnmatch.fnmatchcase("/move_base/local_costmap/costmapp", g) for g, _ in published)
    assert not any(fnmatch.fnmatchcase("/scan", g) for g, _ in published)
