"""Polylines: projection of the robot onto a path and arc-length resampling of the reference.

Shared by every local planner: the reference ``x_ref`` is the global path resampled along
arc length at the desired speed, starting from the robot's projection onto it.
"""

import math

import numpy as np

from npfield_ros1.geometry.errors import GeometryError


def validate_path(path, name: str = "path") -> np.ndarray:
    """(N, 2) finite float64, N >= 1; consecutive duplicates removed."""
    p = np.asarray(path, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] < 2 or len(p) == 0:
        raise GeometryError("%s: expected (N, 2) points, got shape %s" % (name, p.shape))
    p = p[:, :2]
    if not np.all(np.isfinite(p)):
        raise GeometryError("%s: contains NaN or infinite points" % name)
    keep = np.ones(len(p), bool)
    keep[1:] = np.any(np.abs(np.diff(p, axis=0)) > 1e-12, axis=1)
    return p[keep]


def project(path: np.ndarray, point) -> float:
    """Arc length [m] of the closest point of ``path`` (N, 2) to ``point`` (x, y)."""
    if len(path) == 1:
        return 0.0
    a, b = path[:-1], path[1:]
    ab = b - a
    seg_len = np.hypot(ab[:, 0], ab[:, 1])
    t = np.clip(((point[0] - a[:, 0]) * ab[:, 0] + (point[1] - a[:, 1]) * ab[:, 1]) / seg_len ** 2, 0.0, 1.0)
    d = np.hypot(a[:, 0] + t * ab[:, 0] - point[0], a[:, 1] + t * ab[:, 1] - point[1])
    i = int(np.argmin(d))
    return float(np.concatenate([[0.0], np.cumsum(seg_len)])[i] + t[i] * seg_len[i])


def point_at(path: np.ndarray, s) -> np.ndarray:
    """Points (M, 2) and headings at arc lengths ``s`` (M,), clamped to the path's ends.

    Returns (M, 3): x, y, heading of the segment [rad].
    """
    s = np.atleast_1d(np.asarray(s, dtype=np.float64))
    if len(path) == 1:
        return np.column_stack([np.repeat(path[:1], len(s), 0), np.zeros(len(s))])
    seg = np.diff(path, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    s = np.clip(s, 0.0, cum[-1])
    i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    t = (s - cum[i]) / seg_len[i]
    xy = path[i] + t[:, None] * seg[i]
    return np.column_stack([xy, np.arctan2(seg[i, 1], seg[i, 0])])


def path_length(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0


def reference_trajectory(path: np.ndarray, position, speed: float, dt: float, steps: int) -> np.ndarray:
    """x_ref for stages k = 1..steps: (steps, 4) x, y, heading, speed [map frame].

    Resampled at ``speed * dt`` spacing from the robot's projection; the speed falls to
    zero where the reference reaches the end of the path (the goal).
    """
    if speed < 0 or dt <= 0 or steps < 1:
        raise GeometryError("reference_trajectory: need speed >= 0, dt > 0, steps >= 1")
    s0 = project(path, position)
    total = path_length(path)
    s = s0 + speed * dt * np.arange(1, steps + 1)
    pts = point_at(path, s)
    v = np.where(s < total, speed, 0.0)
    if len(path) > 1 and total - s0 < 1e-9:
        pts[:, 2] = point_at(path, [total])[0, 2]
    return np.column_stack([pts, v])


def wrap_angle(a):
    """Angles to (-pi, pi]."""
    return (np.asarray(a) + math.pi) % (2 * math.pi) - math.pi
