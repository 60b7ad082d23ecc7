"""Tight passages driven the way the footprint search planned them: along each segment,
stopping on the vertex and turning there in place.

An 0.8 m door leaves the 1.0 x 0.66 m body 7 cm a side: its centre must pass within a few
centimetres of the door's, square to it. The optimised plan cannot give that: the
reference runs round vertices at speed, the neural potential's 0.1 m cells and its error
of 0.02 push the plan off the line, and once the robot stands 10 cm off at the door no
plan of a base that cannot move sideways checks safe. So where the global path (one the
footprint can drive) comes within ``tight_room`` of the walls in the next
``tight_reach`` metres, the controller first tries this plan: pure pursuit on the current
segment only (its point ``follow_lookahead`` ahead, never past the segment's end vertex),
slowing onto the vertex, then turning in place there until the body points along the next
segment. It is checked like every plan (walkers included, against the map with
``tight_margin``, the play the search left minus the tracking error); when it is not safe
the optimised plan and the fallbacks decide as elsewhere.
"""

import math

import numpy as np

from npfield_ros1.geometry.path import project, wrap_angle

_STEP = 0.05  # m between checked poses along the path; rad through an in-place turn


class TightPassage:
    def __init__(self, cfg):
        self.cfg = cfg

    # -- is there one ahead ---------------------------------------------------------------
    def stretch(self, path, x0, safety, tight_only=True):
        """The path (M, 2) from the robot's segment to the end of the last segment within
        tight_reach, when the footprint driven along it (at each segment's heading, turning
        in place at the vertices) comes within tight_room of the map's cells somewhere
        ahead (or whatever the room, ``tight_only`` false); else None. ``safety`` is the
        cycle's prepared :class:`SafetyCheck`."""
        c = self.cfg
        if (tight_only and c.tight_room <= 0) or c.tight_reach <= 0 or len(path) < 2:
            return None
        seg = np.diff(path, axis=0)
        seg_len = np.hypot(seg[:, 0], seg[:, 1])
        cum = np.concatenate([[0.0], np.cumsum(seg_len)])
        s0 = project(path, x0[:2])
        # The segment holding the projection; at a vertex the one ending there (a robot in
        # the outside of a corner projects onto the vertex from both).
        i0 = min(max(int(np.searchsorted(cum, s0, side="left")) - 1, 0), len(seg) - 1)
        heads = np.arctan2(seg[:, 1], seg[:, 0])
        poses = []
        i = i0
        while i < len(seg) and cum[i] <= s0 + c.tight_reach:
            if seg_len[i] > 1e-9:
                a = max(s0 - cum[i], 0.0) if i == i0 else 0.0
                b = min(seg_len[i], s0 + c.tight_reach - cum[i])
                t = np.arange(a, b + 1e-9, _STEP)
                d = seg[i] / seg_len[i]
                poses.append(np.column_stack([path[i, 0] + t * d[0], path[i, 1] + t * d[1], np.full(len(t), heads[i])]))
                if i + 1 < len(seg) and cum[i + 1] <= s0 + c.tight_reach:
                    turn = float(wrap_angle(heads[i + 1] - heads[i]))
                    k = np.linspace(0.0, turn, max(2, int(math.ceil(abs(turn) / _STEP)) + 1))
                    poses.append(np.column_stack([np.full(len(k), path[i + 1, 0]), np.full(len(k), path[i + 1, 1]),
                                                  heads[i] + k]))
            i += 1
        if not poses:
            return None
        if tight_only and safety.checker.clear(safety.grid, np.vstack(poses), c.tight_room).all():
            return None
        return path[i0:min(i + 1, len(path))]

    # -- the plan --------------------------------------------------------------------------
    def plan(self, x0, stretch, execution, speed: float):
        """(U (N, 2), n_plan): ``stretch`` followed from ``x0``, rolled forward stage by
        stage as the base executes it (:class:`.execution.BaseExecution`)."""
        c, ex = self.cfg, execution
        lim, n, dt = ex.limits, ex.n, ex.dt
        s = np.asarray(x0, dtype=np.float64).copy()
        U = np.zeros((n, 2))
        seg = 0  # index of the segment being driven
        for k in range(n):
            while seg < len(stretch) - 2 and _done(s, stretch, seg, c.tight_arrive):
                seg += 1
            a_pt, b_pt = stretch[seg], stretch[seg + 1]
            h_seg = math.atan2(b_pt[1] - a_pt[1], b_pt[0] - a_pt[0])
            d_seg = np.hypot(*(b_pt - a_pt))
            u = (b_pt - a_pt) / max(d_seg, 1e-9)
            along = float(np.dot(s[:2] - a_pt, u))
            to_end = d_seg - along
            e_head = math.remainder(h_seg - s[2], 2 * math.pi)
            on_vertex = along < c.tight_arrive and np.hypot(*(s[:2] - a_pt)) < 2 * c.tight_arrive
            if on_vertex and abs(e_head) > c.tight_align:
                w, acc = e_head / dt, _stop(s[3], 0.0, lim.a_max, dt)  # on the vertex: turn in place first
            else:
                tgt = a_pt + u * min(max(along, 0.0) + c.follow_lookahead, d_seg)
                d = tgt - s[:2]
                # Close to the vertex its bearing swings: hold the segment's heading there.
                e = e_head
                if np.hypot(*d) > 2 * c.tight_arrive:
                    e = math.remainder(math.atan2(d[1], d[0]) - s[2], 2 * math.pi)
                w = e / dt
                v_t = speed * max(0.0, math.cos(e)) ** 2
                last = seg == len(stretch) - 2  # the MPC takes over past the stretch: no stop there
                acc = _approach(s[3], v_t, math.inf if last else to_end, lim.a_max, dt)
            w = max(-lim.w_max, min(lim.w_max, w))
            U[k] = (acc, w)
            s = ex.segment(s, acc, w, dt, lim.v_min, lim.v_max)
        return U, n


class StallWatch:
    """The optimised plan standing still in front of a path the body can drive.

    Before a gap the walls on both sides push the plan back harder than the reference
    pulls at a crawl (the people speed next to a standing person): the SQP's optimum is to
    wait, its plan moves only in the last stages, and the next cycle's optimum is the same.
    Nothing is unsafe, so no fallback runs. After ``stall_time`` of such plans the path is
    followed as through a tight passage (:meth:`TightPassage.plan`), checked like every
    plan, for ``stall_distance`` along it; then the optimised plan takes over again.
    """

    def __init__(self, cfg):
        self.cfg = cfg
        self.since = None  # clock time since which the plans stand still
        self.start = None  # arc length at which following began; None: not following

    def reset(self):
        self.since = self.start = None

    def follow(self, x0, X, path, t) -> bool:
        """Whether to follow the path this cycle, given the optimised plan's states X."""
        c = self.cfg
        if c.stall_time <= 0 or len(path) < 2:
            return False
        s = project(path, x0[:2])
        remaining = float(np.hypot(*np.diff(path, axis=0).T).sum()) - s
        if self.start is not None:
            if s - self.start < c.stall_distance and remaining > c.stall_progress:
                return True
            self.reset()
        # Standing, and the plan's first three stages (1.5 s) go nowhere either.
        still = abs(x0[3]) < 0.05 and np.hypot(*(X[min(3, len(X) - 1), :2] - X[0, :2])) < c.stall_progress
        if not still or remaining <= c.stall_distance / 2:
            self.since = None
            return False
        self.since = t if self.since is None else self.since
        if t - self.since < c.stall_time:
            return False
        self.start = s
        return True


def _stop(v: float, d: float, a_max: float, dt: float) -> float:
    """The stage's acceleration that stops from ``v`` after ``d`` metres (the speed holds
    at 0 from then: :meth:`BaseExecution.segment`), at most a_max."""
    if v <= 0.0:
        return 0.0
    return -min(a_max, v * v / (2.0 * d) if d > 1e-4 else v / dt)


def _approach(v: float, v_t: float, d: float, a_max: float, dt: float) -> float:
    """The stage's acceleration towards ``v_t`` such that the base can still stop on the
    vertex ``d`` metres ahead in the stage after: a stage at speed changing linearly from
    v to v' covers (v + v') dt / 2 and a stop from v' within one stage v' dt / 2 more, so
    v' <= d / dt - v / 2; below that the stop comes in this stage."""
    if d <= 0.5 * max(v, 0.0) * dt:
        return _stop(v, max(d, 0.0), a_max, dt)
    v_next = max(0.0, min(v_t, d / dt - 0.5 * v))
    return max(-a_max, min(a_max, (v_next - v) / dt))


def _done(s, stretch, seg, arrive: float) -> bool:
    """Segment ``seg`` is driven: the robot is within ``arrive`` of its end vertex along
    it, or past it."""
    a_pt, b_pt = stretch[seg], stretch[seg + 1]
    u = b_pt - a_pt
    L = float(np.hypot(*u))
    if L < 1e-9:
        return True
    return float(np.dot(s[:2] - a_pt, u)) / L >= L - arrive
