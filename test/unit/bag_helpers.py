"""A small recorded run written with rosbags, for the bag tests."""

import math

import numpy as np

from npfield_ros1.bag import typestore


def write_run_bag(path, ns=""):
    from rosbags.rosbag1 import Writer

    ts = typestore()
    T = ts.types
    Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    Pose, Point, Quat = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]

    def header(t, frame="map"):
        return Header(seq=0, stamp=Time(sec=int(t), nanosec=int(round((t % 1) * 1e9))), frame_id=frame)

    def quat(yaw):
        return Quat(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))

    with Writer(path) as w:
        c_pose = w.add_connection(ns + "/husky_sim/ground_truth/pose", "geometry_msgs/msg/PoseStamped", typestore=ts)
        c_stats = w.add_connection(ns + "/move_base/stats", "npfield_ros1/msg/NavigationStats", typestore=ts)
        c_walk = w.add_connection(ns + "/husky_sim/ground_truth/walkers", "npfield_ros1/msg/DynamicObstacleArray",
                                  typestore=ts)
        c_map = w.add_connection(ns + "/map", "nav_msgs/msg/OccupancyGrid", typestore=ts)
        for k in range(5):
            t = 10.0 + 0.1 * k
            ps = T["geometry_msgs/msg/PoseStamped"](header=header(t), pose=Pose(
                position=Point(x=1.0 + 0.05 * k, y=2.0, z=0.0), orientation=quat(0.5)))
            w.write(c_pose, int(t * 1e9), ts.serialize_ros1(ps, "geometry_msgs/msg/PoseStamped"))
            st = T["npfield_ros1/msg/NavigationStats"](header=header(t), latency=0.03 + 0.001 * k, solve_time=0.02,
                                                       encode_time=0.0, cycle_time=0.025, iterations=2, missed_cycles=0,
                                                       fallback=k == 3, state="CONTROLLING", planner_status="ok",
                                                       message="following the plan")
            w.write(c_stats, int(t * 1e9), ts.serialize_ros1(st, "npfield_ros1/msg/NavigationStats"))
        Poly, P32 = T["geometry_msgs/msg/Polygon"], T["geometry_msgs/msg/Point32"]
        Twc, Tw, V3 = (T["geometry_msgs/msg/TwistWithCovariance"], T["geometry_msgs/msg/Twist"],
                       T["geometry_msgs/msg/Vector3"])
        ob = T["npfield_ros1/msg/DynamicObstacle"](
            header=header(10.0), polygon=Poly(points=[P32(x=4.0, y=1.0, z=0.0), P32(x=5.0, y=1.0, z=0.0),
                                                      P32(x=5.0, y=2.0, z=0.0), P32(x=4.0, y=2.0, z=0.0)]),
            radius=0.7, id=1, orientation=quat(0.0),
            velocities=Twc(twist=Tw(linear=V3(x=0.6, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0)),
                           covariance=np.zeros(36)), length=0.7, width=0.5)
        arr = T["npfield_ros1/msg/DynamicObstacleArray"](header=header(10.0), obstacles=[ob])
        w.write(c_walk, int(10e9), ts.serialize_ros1(arr, "npfield_ros1/msg/DynamicObstacleArray"))
        MapMeta = T["nav_msgs/msg/MapMetaData"]
        grid = T["nav_msgs/msg/OccupancyGrid"](header=header(9.0), info=MapMeta(
            map_load_time=Time(sec=9, nanosec=0), resolution=0.05, width=4, height=3,
            origin=Pose(position=Point(x=-1.0, y=-2.0, z=0.0), orientation=quat(0.0))),
            data=np.array([0, 100, -1, 0] * 3, dtype=np.int8))
        w.write(c_map, int(9e9), ts.serialize_ros1(grid, "nav_msgs/msg/OccupancyGrid"))


# The navigation run of the replay tests: an 8 x 6 m room with walls, the robot driving
# east at 0.3 m/s from (1, 3), a walker walking north at 0.3 m/s ahead of it.
ROOM = (8.0, 6.0, 0.05)  # m, m, m per cell
START, GOAL, SPEED = (1.0, 3.0, 0.0), (7.0, 3.0, 0.0), 0.3
WALKER = ((5.0, 1.5), (0.0, 0.3))  # position at t = 0, velocity


# Types a recorded bag brings its own definitions of (Noetic's store in rosbags lacks them).
NAV_TYPES = {
    "tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms",
    "map_msgs/msg/OccupancyGridUpdate": "std_msgs/Header header\nint32 x\nint32 y\nuint32 width\nuint32 height\nint8[] data",
}


def _register_nav_types(ts):
    from rosbags.typesys import get_types_from_msg

    for name, text in NAV_TYPES.items():
        if name not in ts.types:
            ts.register(get_types_from_msg(text, name))


def room_grid():
    w, h, res = ROOM
    data = np.zeros((int(round(h / res)), int(round(w / res))), np.int8)
    data[:2, :] = data[-2:, :] = data[:, :2] = data[:, -2:] = 100
    data[80:100, 120:124] = 100  # a pillar north of the route
    return data, res


def write_nav_bag(path, seconds=1.5, ns="", costmaps=True, plan=True, obstacles=True, scans=False, stats=True,
                  chunk_threshold=None, abort=False, t0=100.0, stats_first=()):
    """The room run as the recorder stores it: tf (map -> odom -> base_link, base_link ->
    front_laser static), odometry, the map, both costmaps (full grids and updates), the
    tracked walker, the goal, the global plan, and per 0.1 s control cycle a cmd_vel then
    ~stats (``stats_first``: the cycles whose ~stats the recorder read first). ``abort``: the
    writer stops without its index (a killed recorder)."""
    from rosbags.rosbag1 import Writer

    ts = typestore()
    _register_nav_types(ts)
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Pose, Point, Quat, V3 = (T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Point"],
                             T["geometry_msgs/msg/Quaternion"], T["geometry_msgs/msg/Vector3"])

    def stamp(t):
        return Time(sec=int(t), nanosec=int(round((t % 1) * 1e9)) % 1000000000)

    def header(t, frame="map"):
        return Header(seq=0, stamp=stamp(t), frame_id=frame)

    def quat(yaw):
        return Quat(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))

    def tfs(t, parent, child, x, y, yaw):
        return T["geometry_msgs/msg/TransformStamped"](header=header(t, parent), child_frame_id=child, transform=T[
            "geometry_msgs/msg/Transform"](translation=V3(x=x, y=y, z=0.0), rotation=quat(yaw)))

    def grid_msg(t, frame, data, res, origin):
        h, w = data.shape
        return T["nav_msgs/msg/OccupancyGrid"](header=header(t, frame), info=T["nav_msgs/msg/MapMetaData"](
            map_load_time=stamp(t), resolution=res, width=w, height=h,
            origin=Pose(position=Point(x=origin[0], y=origin[1], z=0.0), orientation=quat(0.0))),
            data=data.ravel().astype(np.int8))

    def pose_stamped(t, x, y, yaw, frame="map"):
        return T["geometry_msgs/msg/PoseStamped"](header=header(t, frame), pose=Pose(
            position=Point(x=x, y=y, z=0.0), orientation=quat(yaw)))

    room, res = room_grid()
    w = Writer(path)
    if chunk_threshold:
        w.chunk_threshold = chunk_threshold
    w.open()
    conns = {}

    def put(topic, typ, msg, t, latching=None):
        key = topic if topic in ("/tf", "/tf_static") else ns + "/" + topic.lstrip("/")
        if key not in conns:
            conns[key] = w.add_connection(key, typ, typestore=ts, latching=latching)
        w.write(conns[key], int(round(t * 1e9)), ts.serialize_ros1(msg, typ))

    TF = "tf2_msgs/msg/TFMessage"
    put("/tf_static", TF, T[TF](transforms=[tfs(t0, "base_link", "front_laser", 0.2206, 0.0, 0.0)]), t0, 1)
    put("/map", "nav_msgs/msg/OccupancyGrid", grid_msg(t0, "map", room, res, (0.0, 0.0)), t0, 1)
    if costmaps:
        put("/move_base/global_costmap/costmap", "nav_msgs/msg/OccupancyGrid",
            grid_msg(t0, "map", room, res, (0.0, 0.0)), t0)
    put("/move_base/current_goal", "geometry_msgs/msg/PoseStamped", pose_stamped(t0, *GOAL), t0, 1)
    if plan:
        xs = np.linspace(START[0], GOAL[0], 25)
        path_msg = T["nav_msgs/msg/Path"](header=header(t0), poses=[pose_stamped(t0, float(x), 3.0, 0.0) for x in xs])
        put("/move_base/NPFieldDynamicMLP/global_plan", "nav_msgs/msg/Path", path_msg, t0, 1)
    rng = np.random.default_rng(0)
    n = int(round(seconds / 0.1))
    for k in range(n + 1):
        t = t0 + 0.05 + 0.1 * k
        x = START[0] + SPEED * (t - t0)
        put("/tf", TF, T[TF](transforms=[tfs(t, "map", "odom", 0.0, 0.0, 0.0),
                                          tfs(t, "odom", "base_link", x, 3.0, 0.0)]), t)
        odom = T["nav_msgs/msg/Odometry"](header=header(t, "odom"), child_frame_id="base_link", pose=T[
            "geometry_msgs/msg/PoseWithCovariance"](pose=Pose(position=Point(x=x, y=3.0, z=0.0), orientation=quat(0.0)),
                                                     covariance=np.zeros(36)), twist=T[
            "geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](
                linear=V3(x=SPEED, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.0)), covariance=np.zeros(36)))
        put("odometry/filtered", "nav_msgs/msg/Odometry", odom, t)
        wx, wy = WALKER[0][0] + WALKER[1][0] * (t - t0), WALKER[0][1] + WALKER[1][1] * (t - t0)
        if obstacles:
            P32 = T["geometry_msgs/msg/Point32"]
            box = [P32(x=wx + dx, y=wy + dy, z=0.0) for dx, dy in ((0.25, 0.35), (-0.25, 0.35), (-0.25, -0.35),
                                                                   (0.25, -0.35))]
            ob = T["npfield_ros1/msg/DynamicObstacle"](
                header=header(t), polygon=T["geometry_msgs/msg/Polygon"](points=box), radius=0.43, id=7,
                orientation=quat(0.5 * math.pi), velocities=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=V3(x=WALKER[1][0], y=WALKER[1][1], z=0.0),
                                                       angular=V3(x=0.0, y=0.0, z=0.0)), covariance=np.zeros(36)),
                length=0.7, width=0.5)
            put("obstacles", "npfield_ros1/msg/DynamicObstacleArray",
                T["npfield_ros1/msg/DynamicObstacleArray"](header=header(t), obstacles=[ob]), t)
        if scans:
            from npfield_ros1.geometry import MovingObstacle
            from npfield_ros1.sim.laser import LaserConfig, scan

            lc = LaserConfig(noise=0.0)
            ranges = scan(lc, room >= 50, res, (0.0, 0.0), (x, 3.0, 0.0),
                          [MovingObstacle(wx, wy, 0.5 * math.pi, 0.0, 0.3, 0.7, 0.5)], 0.0, rng)
            sc = T["sensor_msgs/msg/LaserScan"](header=header(t, "front_laser"), angle_min=float(lc.angles[0]),
                                                angle_max=float(lc.angles[-1]),
                                                angle_increment=float(lc.angles[1] - lc.angles[0]), time_increment=0.0,
                                                scan_time=0.1, range_min=lc.range_min, range_max=lc.range_max,
                                                ranges=ranges.astype(np.float32), intensities=np.zeros(0, np.float32))
            put("front/scan", "sensor_msgs/msg/LaserScan", sc, t)
        if costmaps and k % 5 == 0:
            # The local costmap: a 4 x 4 m rolling window in odom, a full grid when it moves,
            # an update box in between (a box the laser saw east of the pillar).
            local = np.zeros((80, 80), np.int8)
            ox, oy = round((x - 2.0) / res) * res, 1.0
            put("move_base/local_costmap/costmap", "nav_msgs/msg/OccupancyGrid",
                grid_msg(t, "odom", local, res, (ox, oy)), t)
        elif costmaps and k % 5 == 2:
            upd = T["map_msgs/msg/OccupancyGridUpdate"](header=header(t, "odom"), x=60, y=70, width=4, height=4,
                                                        data=np.full(16, 100, np.int8))
            put("move_base/local_costmap/costmap_updates", "map_msgs/msg/OccupancyGridUpdate", upd, t)
        cmd = T["geometry_msgs/msg/Twist"](linear=V3(x=SPEED, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=0.01 * k))
        put("cmd_vel", "geometry_msgs/msg/Twist", cmd, t + (0.022 if k in stats_first else 0.02))
        if stats:
            st = T["npfield_ros1/msg/NavigationStats"](header=header(t + 0.021), latency=0.03, solve_time=0.02,
                                                       encode_time=0.0, cycle_time=0.025, iterations=2, missed_cycles=0,
                                                       fallback=False, state="PLANNING" if k == 0 else "CONTROLLING",
                                                       planner_status="ok", message="")
            put("move_base/stats", "npfield_ros1/msg/NavigationStats", st, t + 0.021)
    if abort:
        w.abort()
    else:
        w.close()
