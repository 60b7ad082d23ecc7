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
