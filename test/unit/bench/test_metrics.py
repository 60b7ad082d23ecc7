"""Bench-MR path metrics on trajectories whose values are known by hand."""

import math

import numpy as np
import pytest

from npfield_ros1.bench.metrics import angle_over_length, run_metrics, smoothness, summarise


def _traj(xy, theta):
    xy = np.asarray(xy, float)
    return np.column_stack([np.arange(len(xy)) * 0.1, xy, theta])


def test_straight_line_is_perfectly_smooth():
    xy = np.column_stack([np.linspace(0, 5, 51), np.full(51, 2.0)])
    m = run_metrics(_traj(xy, np.zeros(51)))
    assert m["path_length"] == pytest.approx(5.0)
    assert m["smoothness"] == pytest.approx(0.0, abs=1e-12)
    assert m["aol"] == pytest.approx(0.0, abs=1e-12)


def test_right_angle():
    # Resampled every 0.25 m the corner is one vertex between two 0.25 m segments:
    # (2 (pi/2) / (0.25 + 0.25))^2 = (2 pi)^2.
    xy = [[0, 0], [1, 0], [1, 1]]
    assert smoothness(xy, spacing=0.25) == pytest.approx((2 * math.pi) ** 2)
    # The robot turned by pi/2 in place at the corner over 2 m of path.
    assert angle_over_length([0.0, 0.0, math.pi / 2, math.pi / 2], 2.0) == pytest.approx(math.pi / 4)


def test_circle_arc():
    R, L, h = 2.0, math.pi, 0.1  # a quarter circle of radius 2 m, resampled every 0.1 m
    s = np.linspace(0, L, 2001)
    xy = np.column_stack([R * np.sin(s / R), R * (1 - np.cos(s / R))])
    theta = s / R
    m = run_metrics(_traj(xy, theta), spacing=h)
    assert m["path_length"] == pytest.approx(L, rel=1e-5)
    # Every resampled vertex turns by the chord angle h / R over 2 h: (2 (h/R) / 2h)^2 = 1 / R^2.
    vertices = int(L / h)  # interior vertices of the resampled polyline (the last segment is shorter)
    assert m["smoothness"] == pytest.approx((vertices - 1) / R ** 2, rel=0.05)
    assert m["aol"] == pytest.approx(1.0 / R, rel=1e-4)


def test_heading_changes_wrap_around_pi():
    # Crossing +-pi is a small turn, not a 2 pi one.
    assert angle_over_length([math.pi - 0.05, -math.pi + 0.05], 1.0) == pytest.approx(0.1)


def test_summary_counts_collisions_by_kind_and_speed():
    base = {"latencies_ms": [10.0, 20.0], "time": 10.0, "path_length": 4.0, "smoothness": 1.0, "aol": 0.1,
            "safety_distance": 0.3}
    runs = [dict(base, outcome="goal", collided=False, collision_with="", collision_speed=None),
            dict(base, outcome="collision", collided=True, collision_with="walker", collision_speed=0.0, safety_distance=0.0,
                 collision_avoidable=False),
            dict(base, outcome="collision", collided=True, collision_with="wall", collision_speed=0.4, safety_distance=0.0),
            dict(base, outcome="timeout", collided=False, collision_with="", collision_speed=None)]
    s = summarise(runs)
    assert s["success_rate"] == 0.25 and s["collision_rate"] == 0.5 and s["timeout_rate"] == 0.25
    assert (s["collisions_wall"], s["collisions_walker"], s["collisions_moving"]) == (1, 1, 1)
    assert (s["collisions_walker_avoidable"], s["collisions_walker_unavoidable"]) == (0, 1)
    assert s["time_to_goal"] == 10.0 and s["path_length"] == 4.0  # over the successful run only
    assert s["safety_distance_min"] == 0.0 and s["planning_ms_median"] == 15.0
