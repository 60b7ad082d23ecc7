"""OccupancyGrid conversion at the node edge (message classes only, no master)."""

import numpy as np
import pytest

from npfield_ros1.ros.conversions import grid_from_msg, msg_from_grid
from npfield_ros1.ros.errors import RosInterfaceError


def test_round_trip():
    vals = np.array([[0, 100, -1], [50, 0, 0]], np.int8)
    msg = msg_from_grid(vals, 0.05, (1.5, -2.0), "map")
    g = grid_from_msg(msg)
    assert np.array_equal(g.data, vals) and g.resolution == pytest.approx(0.05) and g.origin == (1.5, -2.0)


def test_malformed_grids_rejected_with_topic_name():
    msg = msg_from_grid(np.zeros((3, 3), np.int8), 0.1, (0, 0), "map")
    msg.data = msg.data[:-1]
    with pytest.raises(RosInterfaceError, match="/map: data length 8"):
        grid_from_msg(msg, "/map")
    msg = msg_from_grid(np.zeros((3, 3), np.int8), 0.0, (0, 0), "map")
    with pytest.raises(RosInterfaceError, match="resolution"):
        grid_from_msg(msg, "/map")
    msg = msg_from_grid(np.zeros((3, 3), np.int8), 0.1, (float("nan"), 0), "map")
    with pytest.raises(RosInterfaceError, match="origin"):
        grid_from_msg(msg, "/map")
    msg = msg_from_grid(np.zeros((3, 3), np.int8), 0.1, (0, 0), "map")
    msg.info.origin.orientation.w = 0.0  # all four zero: no rotation at all
    with pytest.raises(RosInterfaceError, match="/map: origin orientation is not a unit quaternion"):
        grid_from_msg(msg, "/map")


def test_scan_validation_and_nan_beams():
    import math

    from sensor_msgs.msg import LaserScan

    from npfield_ros1.ros.conversions import scan_from_msg

    m = LaserScan()
    m.header.frame_id = "front_laser"
    m.angle_min, m.angle_max, m.angle_increment = -1.0, 1.0, 0.5
    m.range_min, m.range_max = 0.1, 10.0
    m.ranges = [1.0, float("nan"), float("inf"), 0.05, 11.0]
    ang, r = scan_from_msg(m, "/front/scan")
    assert np.allclose(ang, [-1.0, -0.5, 0.0, 0.5, 1.0])
    assert r[0] == 1.0 and np.all(np.isnan(r[1:]))  # invalid, no return, too near, too far
    m.ranges = [1.0] * 3
    with pytest.raises(RosInterfaceError, match="/front/scan: 3 ranges"):
        scan_from_msg(m, "/front/scan")
    m.ranges, m.angle_increment = [1.0] * 5, math.nan
    with pytest.raises(RosInterfaceError, match="finite"):
        scan_from_msg(m, "/front/scan")
    m.angle_increment, m.header.frame_id = 0.5, ""
    with pytest.raises(RosInterfaceError, match="frame_id"):
        scan_from_msg(m, "/front/scan")


def test_obstacle_message_fields():
    import math

    from std_msgs.msg import Header

    from npfield_ros1.ros.conversions import obstacle_msg, yaw_from_quaternion

    m = obstacle_msg(7, 1.0, 2.0, math.pi / 2, 0.3, -0.1, 0.7, 0.5, Header(frame_id="map"), np.diag([0.01, 0.02]))
    assert m.id == 7 and m.header.frame_id == "map" and (m.length, m.width) == (0.7, 0.5)
    assert yaw_from_quaternion(m.orientation) == pytest.approx(math.pi / 2)
    assert m.radius == pytest.approx(math.hypot(0.35, 0.25))
    xs = sorted(round(p.x, 6) for p in m.polygon.points)
    assert xs == [0.75, 0.75, 1.25, 1.25]  # length along y after the quarter turn
    assert (m.velocities.twist.linear.x, m.velocities.twist.linear.y) == (0.3, -0.1)
    assert m.velocities.covariance[0] == 0.01 and m.velocities.covariance[7] == 0.02


def test_a_coasting_track_is_read_with_the_time_it_has_gone_unseen():
    import rospy
    from std_msgs.msg import Header

    from npfield_ros1.ros.conversions import obstacle_from_msg, obstacle_msg

    # The tracker stamps a coasting track with its last measurement, the array with the scan.
    coasting = obstacle_msg(3, 1.0, 2.0, 0.0, 0.5, 0.0, 0.7, 0.5, Header(frame_id="map", stamp=rospy.Time(9.5)))
    assert obstacle_from_msg(coasting, "obstacles", stamp=11.0).unseen == pytest.approx(1.5)
    measured = obstacle_msg(4, 1.0, 2.0, 0.0, 0.5, 0.0, 0.7, 0.5, Header(frame_id="map", stamp=rospy.Time(11.0)))
    assert obstacle_from_msg(measured, "obstacles", stamp=11.0).unseen == 0.0
    unstamped = obstacle_msg(5, 1.0, 2.0, 0.0, 0.5, 0.0, 0.7, 0.5, Header(frame_id="map"))
    assert obstacle_from_msg(unstamped, "obstacles", stamp=11.0).unseen == 0.0
    assert obstacle_from_msg(coasting).unseen == 0.0  # no array stamp given: nothing to compare with
