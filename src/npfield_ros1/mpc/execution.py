"""What the base does with a plan: the model the safety check rolls fallbacks and
evasions out with.

Unlike the SQP's model (RK4, linear in v), this one stops inside a stage, saturates the
speed where cmd_vel is clipped, brakes at a_max with omega 0 once a plan's stages run
out, and ramps the yaw rate at the base's angular acceleration (the velocity controller
limits it: stopping a 1 rad/s turn at once would leave the heading 0.08 rad short of
where the base really ends, 4 cm at a body corner, more than the wall margin); a plan is
re-checked one control cycle (a fifth of a stage) after it was made.
"""

import math

import numpy as np

from npfield_ros1.geometry.kinematics import rk4_step
from npfield_ros1.geometry.path import path_length, point_at, project


class BaseExecution:
    # s: the longest piece a yaw-rate ramp is integrated in at a constant (mid-piece) rate;
    # the velocity controller's own 50 Hz loop
    RAMP_PIECE = 0.02

    def __init__(self, horizon: int, dt: float, limits, yaw_accel: float = 0.0):
        self.n, self.dt, self.limits = int(horizon), float(dt), limits
        self.yaw_accel = float(yaw_accel)  # rad/s^2 the base ramps its yaw rate at; 0: at once

    def braking(self, x0):
        """Controls (N, 2), omega = 0, whose stage averages stop the base: the warm start
        (and filler) of a braking plan."""
        lim, n = self.limits, self.n
        U = np.zeros((n, 2))
        v = x0[3]
        for k in range(n):
            U[k, 0] = -math.copysign(min(lim.a_max, abs(v) / self.dt), v) if v != 0 else 0.0
            v += U[k, 0] * self.dt
        return U

    def align(self, x0, heading: float):
        """(U (N, 2), n_plan): brake while turning in place onto ``heading``, then stop. The
        plan's stage yaw rates cover the heading error (each at most w_max); omega 0 after."""
        lim, n = self.limits, self.n
        U = self.braking(x0)
        left = math.remainder(heading - x0[2], 2 * math.pi)
        k = 0
        while k < n and abs(left) > 1e-3:
            w = math.copysign(min(lim.w_max, abs(left) / self.dt), left)
            U[k, 1] = w
            left -= w * self.dt
            k += 1
        return U, k

    def back_off(self, x0, distance: float, speed: float):
        """(U (N, 2), n_plan): from standing, back straight away ``distance`` at ``speed``
        (reaching it at a_max, braking at a_max), then stop; executed within limits that
        allow reverse (the escape's)."""
        lim, n, dt = self.limits, self.n, self.dt
        U = np.zeros((n, 2))
        a = min(lim.a_max, speed / dt)
        t_acc = speed / a
        cruise = max(0.0, distance - speed * t_acc) / speed  # s at speed between the ramps
        k_acc = int(math.ceil(t_acc / dt - 1e-9))
        U[:k_acc, 0] = -speed / (k_acc * dt)
        k_cruise = int(round(cruise / dt))
        k_brake = min(n, k_acc + k_cruise + k_acc)
        U[k_acc + k_cruise:k_brake, 0] = speed / (k_acc * dt)
        return U, k_brake

    def follow_path(self, x0, path, speed: float, lookahead: float):
        """(U (N, 2), n_plan): the global path tracked by pure pursuit, rolled forward
        stage by stage: turn onto the point ``lookahead`` beyond the projection (the whole
        error in one stage, within w_max), at ``speed`` times cos^2 of the heading error
        (standing to turn beyond 90 degrees). The path is one the footprint can drive, so
        where the optimised plan's potential and corner cut put it into a wall this one
        may still check safe."""
        lim, n, dt = self.limits, self.n, self.dt
        s = np.asarray(x0, dtype=np.float64).copy()
        total = path_length(path)
        U = np.zeros((n, 2))
        for k in range(n):
            sp = project(path, s[:2])
            tgt = point_at(path, [min(sp + lookahead, total)])[0]
            d = tgt[:2] - s[:2]
            e = math.remainder(math.atan2(d[1], d[0]) - s[2], 2 * math.pi) if np.hypot(*d) > 0.05 else 0.0
            w = max(-lim.w_max, min(lim.w_max, e / dt))
            v_t = min(speed, np.hypot(*d) / dt) * max(0.0, math.cos(e)) ** 2
            a = max(-lim.a_max, min(lim.a_max, (v_t - s[3]) / dt))
            U[k] = (a, w)
            s = self.segment(s, a, w, dt, lim.v_min, lim.v_max)
        return U, n

    @staticmethod
    def segment(s, a, w, T, lo, hi):
        """Integrate constant (a, omega) for T seconds; the speed stops at ``lo``/``hi``
        (cmd_vel saturates there) and omega goes on from that instant."""
        v_end = s[3] + a * T
        bound = hi if v_end > hi else lo if v_end < lo else None
        if bound is None or a == 0.0:
            return rk4_step(s, (a, w), T)
        t_hit = min(T, max(0.0, (bound - s[3]) / a))
        s = rk4_step(s, (a, w), t_hit)
        s[3] = bound
        return rk4_step(s, (0.0, w), T - t_hit)

    def control(self, U, n_plan, tau, v, limits=None):
        """(a, omega, v_lo, v_hi) executed at plan time ``tau`` with speed ``v``: stage j's
        controls while j < n_plan (speed within ``limits``, default the planner's), else
        braking at a_max with omega = 0 until the speed reaches 0."""
        lim = self.limits if limits is None else limits
        j = int(math.floor(tau / self.dt + 1e-9))
        if j < n_plan:
            return U[j, 0], U[j, 1], lim.v_min, lim.v_max
        a = -math.copysign(lim.a_max, v) if v != 0 else 0.0
        return a, 0.0, min(0.0, v), max(0.0, v)

    def ramped(self, s, a, w_now, w, T, lo, hi):
        """(state, yaw rate) after T seconds of acceleration ``a`` with the yaw rate moving
        from ``w_now`` towards ``w`` at yaw_accel (:meth:`segment` once it is there)."""
        if self.yaw_accel <= 0.0 or w_now == w:
            return self.segment(s, a, w, T, lo, hi), w
        if T <= 0.0:
            return s, w_now
        t_full = abs(w - w_now) / self.yaw_accel  # s until the rate reaches w
        t_ramp = min(T, t_full)
        pieces = max(1, int(math.ceil(t_ramp / self.RAMP_PIECE - 1e-9)))
        h = t_ramp / pieces
        step = math.copysign(self.yaw_accel * h, w - w_now)
        for i in range(pieces):
            s = self.segment(s, a, w_now + (i + 0.5) * step, h, lo, hi)
        if t_full > T + 1e-12:
            return s, w_now + pieces * step  # still ramping when the piece ends
        if T - t_ramp > 1e-12:
            s = self.segment(s, a, w, T - t_ramp, lo, hi)
        return s, w

    def rollout(self, x0, U, n_plan=None, shift=0.0, limits=None, w0=None):
        """(N+1, 4) states at t = 0, dt, .., N dt when the base executes plan time
        [shift, shift + N dt) of ``U`` (stage j on [j dt, (j + 1) dt)) from ``x0``, its
        yaw rate ``w0`` now (None: the first control's, as if it were there at once)."""
        n, dt = self.n, self.dt
        n_plan = n if n_plan is None else n_plan
        s = np.asarray(x0, dtype=np.float64).copy()
        out = [s.copy()]
        tau = float(shift)
        w_now = None if w0 is None else float(w0)
        for k in range(1, n + 1):
            t_out = shift + k * dt
            while tau < t_out - 1e-9:
                t_next = min(t_out, (math.floor(tau / dt + 1e-9) + 1) * dt)
                a, w, lo, hi = self.control(U, n_plan, tau, s[3], limits)
                s, w_now = self.ramped(s, a, w if w_now is None else w_now, w, t_next - tau, lo, hi)
                tau = t_next
            out.append(s.copy())
        return np.array(out)

    def evasions(self, escape):
        """Candidate escape plans (name, U (N, 2), n_plan) for a walker predicted to reach
        the robot, executed within the ``escape`` limits (the base's, not the planner's
        comfort limits: an escape is an emergency): pull over to either side (turn while
        speeding up for one or two seconds, then stop), turn away for the whole horizon,
        stop while turning in place, drive straight on, and, where escape.v_min < 0, back
        away for 1.5 s then stop, or for the whole horizon, straight or turning. The stop at
        the end is part of each plan: the check judges it too."""
        n = self.n
        a, w = escape.a_max, escape.w_max
        out = []
        for name, acc, yaw, stages, back in (
                ("ahead", a, 0.0, n, False),
                ("pull_left", a, w, 2, False), ("pull_right", a, -w, 2, False),
                ("veer_left", a, 0.5 * w, 4, False), ("veer_right", a, -0.5 * w, 4, False),
                ("left", a, w, n, False), ("right", a, -w, n, False),
                # Stop while turning: the body's extent across a walker's path shrinks.
                ("spin_left", -a, w, n, False), ("spin_right", -a, -w, n, False),
                ("back", -a, 0.0, 3, True), ("back_left", -a, 0.5 * w, 3, True), ("back_right", -a, -0.5 * w, 3, True),
                ("back_far", -a, 0.0, n, True), ("back_far_left", -a, 0.3 * w, n, True),
                ("back_far_right", -a, -0.3 * w, n, True)):
            if back and escape.v_min >= 0:
                continue
            out.append((name, np.tile([acc, yaw], (n, 1)), min(stages, n)))
        return out
