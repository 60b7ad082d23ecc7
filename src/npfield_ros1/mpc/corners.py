"""Tight corners of the global path taken as a diff-drive base takes them: drive to the
vertex, stop, turn in place onto the next segment, go on.

The reference of :func:`geometry.reference_trajectory` runs round a vertex at the desired
speed, so the optimised plan cuts the corner. Where there is room that is what a driver
does; at a turn inside a doorway or at a corridor's end the cut puts the 1.0 m body into
the wall, the safety check rejects every plan and the fallbacks stop the robot half turned
in the gap, where it can neither turn nor go on. So at a vertex whose in-place turn does
not keep ``corner_room`` from the walls, the reference stops at the vertex and turns there
(speed 0, the heading rotating at ``corner_yaw_rate``) until the robot points within
``align_angle`` of the next segment; then the plain reference takes over.
"""

import math

import numpy as np

from npfield_ros1.geometry.path import project, wrap_angle


class CornerTurns:
    def __init__(self, cfg):
        self.cfg = cfg

    def _corner_ahead(self, path, s0, reach):
        """(arc length, vertex (2,), heading in, heading out) of the first vertex sharper
        than corner_angle within [s0 - corner_behind, s0 + reach], or None."""
        if len(path) < 3:
            return None
        seg = np.diff(path, axis=0)
        seg_len = np.hypot(seg[:, 0], seg[:, 1])
        cum = np.concatenate([[0.0], np.cumsum(seg_len)])
        heads = np.arctan2(seg[:, 1], seg[:, 0])
        turn = np.abs(wrap_angle(heads[1:] - heads[:-1]))  # at vertices 1 .. N-2
        behind = self.cfg.corner_behind
        for i in range(1, len(path) - 1):
            if cum[i] < s0 - behind:
                continue
            if cum[i] > s0 + reach:
                break
            if turn[i - 1] > self.cfg.corner_angle:
                return cum[i], path[i], float(heads[i - 1]), float(heads[i])
        return None

    def _roomy(self, safety, p, h_in, h_out) -> bool:
        """The in-place turn at ``p`` keeps corner_room from the map's cells."""
        d = float(wrap_angle(h_out - h_in))
        n = max(2, int(math.ceil(abs(d) / 0.05)) + 1)
        poses = np.column_stack([np.full(n, p[0]), np.full(n, p[1]), h_in + np.linspace(0.0, d, n)])
        return bool(safety.checker.clear(safety.grid, poses, self.cfg.corner_room).all())

    def apply(self, ref, path, x0, safety):
        """``ref`` (N, 4) with its stages from the next tight corner on held at the vertex,
        turning there; unchanged when no tight corner is ahead. ``safety`` is the cycle's
        prepared :class:`SafetyCheck` (its map crop and footprint checker)."""
        c = self.cfg
        if c.corner_angle <= 0 or len(path) < 3:
            return ref
        s0 = project(path, x0[:2])
        corner = self._corner_ahead(path, s0, c.speed * c.dt * len(ref))
        if corner is None:
            return ref
        s_v, p, h_in, h_out = corner
        if abs(float(wrap_angle(h_out - x0[2]))) <= c.align_angle or self._roomy(safety, p, h_in, h_out):
            return ref
        # Stages that would pass the vertex stay on it, turning from the robot's heading
        # once it is there (else from the incoming segment's).
        at_vertex = math.hypot(x0[0] - p[0], x0[1] - p[1]) < 0.3
        h0 = float(x0[2]) if at_vertex else h_in
        left = float(wrap_angle(h_out - h0))
        step = c.corner_yaw_rate * c.dt
        out = ref.copy()
        s_stage = s0 + c.speed * c.dt * np.arange(1, len(ref) + 1)
        j = 0
        for k in range(len(ref)):
            if s_stage[k] < s_v and not at_vertex:
                continue
            j += 1
            out[k, 0], out[k, 1] = p[0], p[1]
            out[k, 2] = h0 + math.copysign(min(abs(left), step * j), left)
            out[k, 3] = 0.0
        return out
