"""Recorded inputs read as the nodes read them: a coasting track's unseen time."""

from types import SimpleNamespace

import pytest

from npfield_ros1.bag.inputs import obstacles_of, unseen_of


def _header(t):
    sec = int(t)
    return SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=int(round((t - sec) * 1e9))), frame_id="map")


def _obstacle(stamp, oid):
    pts = [SimpleNamespace(x=x, y=y) for x, y in ((1.35, 2.25), (0.65, 2.25), (0.65, 1.75), (1.35, 1.75))]
    return SimpleNamespace(header=_header(stamp), polygon=SimpleNamespace(points=pts), id=oid,
                           orientation=SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0), length=0.7, width=0.5,
                           velocities=SimpleNamespace(twist=SimpleNamespace(linear=SimpleNamespace(x=0.5, y=0.0))))


def test_a_track_stamped_before_its_array_has_gone_unseen_for_the_difference():
    arr = SimpleNamespace(header=_header(11.0), obstacles=[_obstacle(9.5, 1), _obstacle(11.0, 2), _obstacle(0.0, 3)])
    coasting, measured, unstamped = obstacles_of(arr, "obstacles")
    assert coasting.unseen == pytest.approx(1.5) and (coasting.x, coasting.y) == pytest.approx((1.0, 2.0))
    assert measured.unseen == 0.0 and unstamped.unseen == 0.0
    assert unseen_of(_header(11.0), _header(12.0)) == 0.0  # stamped after its array: not unseen
