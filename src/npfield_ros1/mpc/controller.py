"""The neural-potential MPC's control cycle: crop the model's window, encode it, solve
(:mod:`.sqp`), check what will be executed (:mod:`.safety`, rolled out by
:mod:`.execution`), and fall back or evade when the plan is unusable.

Local window: a 50 x 50, 0.1 m sub-map, axes aligned with the map, whose centre is
``window_ahead`` metres ahead of the robot along its heading, snapped to map cells (so
that cells are copied, never interpolated). Cells outside the map are occupied. Poses
go from map to window frame by subtracting the window origin.
"""

import math
import time

import numpy as np

from npfield_ros1.geometry import ObstacleSet, reference_trajectory, validate_path
from npfield_ros1.geometry.path import wrap_angle
from npfield_ros1.geometry.polygon import validate_polygon
from npfield_ros1.maps import GridMap, crop_window
from npfield_ros1.mpc.config import MPCConfig
from npfield_ros1.mpc.corners import CornerTurns
from npfield_ros1.mpc.errors import MPCError
from npfield_ros1.mpc.execution import BaseExecution
from npfield_ros1.mpc.fallbacks import ExecutedPlan, Fallbacks
from npfield_ros1.mpc.passages import StallWatch, TightPassage
from npfield_ros1.mpc.safety import SafetyCheck
from npfield_ros1.mpc.sqp import GaussNewtonSQP, SQPResult
from npfield_ros1.mpc.walkers import as_planned, cautious_speed, obstacle_ahead, walker_discs


class NPFieldMPC:
    """One controller per configuration: ``step(state, path, grid, obstacles, t)``."""

    def __init__(self, cfg: MPCConfig, potential, footprint):
        self.cfg = cfg
        self.pot = potential  # npfield_ros1.models.inference.NeuralPotential
        if potential.horizon != cfg.horizon:
            raise MPCError("mpc.horizon %d != the model's horizon %d" % (cfg.horizon, potential.horizon))
        self.footprint = validate_polygon(footprint, "mpc.footprint")
        n = cfg.horizon
        self.sqp = GaussNewtonSQP(cfg)
        self.plan = None  # ExecutedPlan
        self.prev_X = None
        self.last_view = None  # (context, window, robot heading) of the last cycle
        self.detour = None  # (name, sign) of the side kept while a walker is being passed
        self.exec = BaseExecution(n, cfg.dt, cfg.limits, cfg.base_yaw_accel)
        self.escape = cfg.escape_limits()
        # The farthest a plan can go, an evasion at the base's limits included: the check's
        # map crop counts everything outside it as a wall, so a shorter reach failed every
        # escape that drives on for the horizon.
        reach = max(cfg.limits.v_max, self.escape.v_max, -self.escape.v_min) * n * cfg.dt
        self.safety = SafetyCheck(self.footprint, cfg.dt, cfg.check_substeps, cfg.wall_margin, cfg.obstacle_margin, reach,
                                  cfg.walker_speed_margin, cfg.unseen_growth)
        self.corners = CornerTurns(cfg)
        self.passage = TightPassage(cfg)
        self.stall = StallWatch(cfg)
        self.fallbacks = Fallbacks(cfg, self.exec, self.safety, self.escape)
        self.stuck_since = None  # clock time since which the robot has stood with a wall in every plan's way
        self.evading_since = None  # clock time at which the evasion being executed was chosen

    # -- helpers --------------------------------------------------------------------------
    def _shifted(self, ref, sign):
        """The reference moved sideways by detour_offset (eased in over three stages)."""
        n = len(ref)
        normal = np.column_stack([-np.sin(ref[:, 2]), np.cos(ref[:, 2])])
        ramp = np.minimum(1.0, np.arange(1, n + 1) / 3.0)[:, None]
        out = ref.copy()
        out[:, :2] += sign * self.cfg.detour_offset * ramp * normal
        return out

    def _plan_shift(self, t):
        """Time [s] since the executed plan began: the clock when the caller gives one, else
        one stage per call (callers that step without time)."""
        if self.plan is not None and t > self.plan.t0:
            return t - self.plan.t0
        return self.cfg.dt

    def _warm_start(self, tau):
        """The executed plan's controls re-sampled at plan time tau + k dt (stage averages:
        a cycle of 0.1 s moves a fifth of a 0.5 s stage); the last control is held."""
        n, dt = self.cfg.horizon, self.cfg.dt
        U = self.plan.U
        pos = tau / dt + np.arange(n)  # (N,) in stages
        j = np.minimum(np.floor(pos).astype(int), n - 1)
        f = (pos - np.floor(pos))[:, None]
        return (1 - f) * U[j] + f * U[np.minimum(j + 1, n - 1)]

    def step(self, state, reference_path, grid: GridMap, obstacles: ObstacleSet = ObstacleSet(), t: float = 0.0,
             yaw_rate=None):
        """state (x, y, theta, v) map frame; reference_path (K, 2) map frame; obstacles now;
        ``yaw_rate`` the base's now [rad/s] (odometry), which the check's rollouts ramp
        from (None: each plan's first yaw rate, as if reached at once).

        Returns (u (2,), predicted trajectory (N+1, 4), info dict). The trajectory and
        info describe the plan executed: after a fallback (``ok`` false, ``status``
        "<reason>:<fallback>") its states, safety verdict and stage potentials.
        """
        c, n = self.cfg, self.cfg.horizon
        t_start = time.perf_counter()
        x0 = np.asarray(state, dtype=np.float64)
        if x0.shape != (4,) or not np.all(np.isfinite(x0)):
            raise MPCError("state must be 4 finite numbers (x, y, theta, v)")
        if yaw_rate is not None and not math.isfinite(yaw_rate):
            raise MPCError("yaw_rate must be finite, got %r" % (yaw_rate,))
        w0 = None if yaw_rate is None else float(yaw_rate)
        path = validate_path(reference_path, "reference_path")
        obstacles = as_planned(c, obstacles)
        ref = reference_trajectory(path, x0[:2], cautious_speed(c, x0, obstacles), c.dt, n)
        # Every tracked obstacle counts for safety, not only the model's nearest few.
        self.safety.prepare(grid, x0[:2])
        ref = self.corners.apply(ref, path, x0, self.safety)
        # Unwrap reference headings next to the robot's so the residual is continuous.
        ref[:, 2] = x0[2] + wrap_angle(ref[:, 2] - x0[2])
        centre = x0[:2] + c.window_ahead * np.array([math.cos(x0[2]), math.sin(x0[2])])
        window = crop_window(grid, centre, self.pot.size, self.pot.res)
        near = obstacles.nearest(x0[:2], c.max_obstacles)
        obs_local = np.array([[o.x - window.origin[0], o.y - window.origin[1],
                               math.atan2(o.vy, o.vx) if o.speed > 1e-3 else o.theta, o.speed] for o in near.obstacles])
        obs_local = obs_local.reshape(-1, 4)
        inside = ((obs_local[:, :2] >= 0) & (obs_local[:, :2] <= window.size_m)).all(axis=1)
        t_crop = time.perf_counter()
        ctx = self.pot.encode(window.grid, self.footprint, obs_local[inside])
        self.last_view = (ctx, window, float(x0[2]))  # for a viewer of the predicted potential
        t_enc = time.perf_counter()
        # Warm start: the executed plan moved on by the time since it began.
        tau = self._plan_shift(t)
        U0 = self._warm_start(tau) if self.plan is not None else np.zeros((n, 2))
        # A side chosen to pass a walker is kept while the walker is near and ahead: one
        # solve per cycle instead of re-deciding (two extra solves) every cycle.
        if self.detour is not None and not obstacle_ahead(c, x0, near):
            self.detour = None
        ref_main = ref if self.detour is None else self._shifted(ref, self.detour[1])
        walkers = walker_discs(c, x0, obstacles)
        tight = self._path_plan(x0, path, obstacles, t, w0=w0)
        if tight is None:
            sol = self.sqp.solve(x0, ref_main, ctx, window, U0, walkers=walkers)
        else:
            Ut, Xt = tight[0]
            sol = SQPResult(Ut, Xt, self.sqp.potential_values(ctx, Xt, window), 0, "ok:passage")
        U, X, vals, iters, status = sol.U, sol.X, sol.potential, sol.iterations, sol.status
        if self.detour is not None and status == "ok":
            status = "ok:detour_%s" % self.detour[0]
        t_solve = time.perf_counter()
        fallback = None
        verdict = None
        t_detour = 0.0
        skipped = 0  # detour sides left out for the cycle budget
        known = {}  # candidates already rolled out and checked this cycle: name -> (X, verdict)
        if status == "solver_failed" or not np.all(np.isfinite(U)):
            fallback = "solver_failed"
        elif tight is not None:
            verdict = tight[1]  # checked with the passage's margin
        else:
            verdict = self.safety.check(X, obstacles)
            t_detour = time.perf_counter()
            if not verdict.safe and verdict.wall_clear and c.detour_offset > 0:
                # Blocked by a moving obstacle: a local cost cannot pick a side when the
                # walker comes head-on, so try the reference shifted to either side.
                per_step = (t_solve - t_enc) / max(1, iters)  # s per SQP step, measured now
                for side, sign in (("right", -1.0), ("left", 1.0)):
                    if self.detour is not None and self.detour[0] == side:
                        continue  # that is what was just solved
                    if c.cycle_budget > 0 and (time.perf_counter() - t_start + per_step * c.detour_iterations
                                               + c.fallback_reserve > c.cycle_budget):
                        # No time left for this side: the command that must brake or evade
                        # would come a cycle late, which the walker does not wait for.
                        skipped += 1
                        continue
                    det = self.sqp.solve(x0, self._shifted(ref, sign), ctx, window, U,
                                         budget=c.detour_iterations, walkers=walkers)
                    iters += det.iterations
                    if det.status == "solver_failed":
                        continue
                    det_verdict = self.safety.check(det.X, obstacles)
                    if det_verdict.safe:
                        U, X, vals, verdict = det.U, det.X, det.potential, det_verdict
                        status = "ok:detour_%s" % side
                        self.detour = (side, sign)
                        break
            t_detour = time.perf_counter() - t_detour
            if not verdict.safe:
                fallback = "unsafe_plan"
            elif self.evading_since is not None and t - self.evading_since < c.evade_commit:
                # A safe plan back towards the path right after an evasion turns the robot
                # into the walker's way again: the evasion (continued as the fallbacks'
                # shifted_previous) goes on while it is safe and no closer to the walkers.
                Xe = self.exec.rollout(x0, self.plan.U, self.plan.n_plan, tau, self.plan.limits, w0)
                ve = self.safety.check(Xe, obstacles)
                known["shifted_previous"] = (Xe, ve)
                if ve.safe and ve.clearance >= verdict.clearance:
                    fallback = "evading"
        if fallback is None and tight is None and self.stall.follow(x0, X, path, t):
            follow = self._path_plan(x0, path, obstacles, t, tight_only=False, w0=w0)
            if follow is None:
                self.stall.reset()  # the optimised plan decides; the clock restarts
            else:
                (U, X), verdict = follow
                vals, status = self.sqp.potential_values(ctx, X, window), "ok:follow"
        # Standing with a wall in the optimised plan's way: how long (for the back-off).
        blocked = fallback is not None and verdict is not None and not verdict.wall_clear and abs(x0[3]) < 0.05
        self.stuck_since = (self.stuck_since if self.stuck_since is not None else t) if blocked else None
        u0 = U[0].copy()
        limits, v_bounds = None, None
        t_fb = time.perf_counter()
        plan = ExecutedPlan(U, n, t)  # what the next cycle continues from
        if fallback is not None:
            fb = self._fallback(x0, U, X, verdict, fallback, tau, t, obstacles, ref, path, known, w0)
            U, X, u0, limits, plan, status, verdict = fb.U, fb.X, fb.u0, fb.limits, fb.plan, fb.status, fb.verdict
            v_bounds = fb.v_bounds
            # info describes the plan executed, not the optimised one it replaced.
            vals = self.sqp.potential_values(ctx, X, window)
        t_fb = time.perf_counter() - t_fb
        if plan is not None:  # a continued plan keeps its controls and start time
            self.plan = plan
        if ":evade_" in status:
            self.evading_since = t
        elif fallback is None or not status.endswith(":shifted_previous"):  # the evasion no longer executed
            self.evading_since = None
        self.prev_X = X
        t_end = time.perf_counter()
        info = {
            "status": status, "iterations": iters, "ok": fallback is None,
            "time_crop": t_crop - t_start, "time_encode": t_enc - t_crop, "time_solve": t_solve - t_enc,
            "time_check": t_end - t_solve,  # safety check, detour candidates and fallbacks
            "time_detour": t_detour, "time_fallback": t_fb, "detours_skipped": skipped,
            "time_total": t_end - t_start, "safe": verdict.safe, "wall_clear": verdict.wall_clear,
            "min_obstacle_distance": verdict.min_obstacle_distance, "limits": limits, "v_bounds": v_bounds,
            "potential": vals.tolist(), "reference": ref, "window_origin": window.origin.tolist(),
        }
        return u0, X, info

    def _path_plan(self, x0, path, obstacles, t, tight_only=True, w0=None):
        """The path driven segment by segment (:mod:`.passages`) when that checks safe:
        ((U, X), verdict); else None. ``tight_only``: only in a tight passage, checked with
        its margin. Not during an evasion's commitment (that goes on first)."""
        c = self.cfg
        if self.evading_since is not None and t - self.evading_since < c.evade_commit:
            return None
        stretch = self.passage.stretch(path, x0, self.safety, tight_only)
        if stretch is None:
            return None
        speed = min(c.tight_speed, cautious_speed(c, x0, obstacles))
        U, k = self.passage.plan(x0, stretch, self.exec, speed)
        X = self.exec.rollout(x0, U, k, w0=w0)
        verdict = self.safety.check(X, obstacles, wall_margin=c.tight_margin if tight_only else None)
        if not verdict.safe:
            return None
        return (U, X), verdict

    def _align_heading(self, x0, ref):
        """The path's heading a little ahead (the third reference stage), or None when
        the robot already points within align_angle of it or is still moving."""
        if ref is None or abs(x0[3]) > 0.05 or self.cfg.align_angle <= 0:
            return None
        h = float(ref[min(2, len(ref) - 1), 2])
        return h if abs(wrap_angle(h - x0[2])) > self.cfg.align_angle else None

    def _fallback(self, x0, U, X, verdict, fallback, tau, t, obstacles, ref=None, path=None, known=None, w0=None):
        """The executed plan when the optimised one is unusable (:class:`.fallbacks.Fallbacks`):
        a :class:`Fallback`."""
        return self.fallbacks.choose(x0, U, X, verdict, fallback, tau, t, obstacles, self.plan, self.stuck_since,
                                     self._align_heading(x0, ref), path, known, w0)

    def reset(self):
        self.plan = self.prev_X = self.detour = self.stuck_since = self.evading_since = None
        self.stall.reset()
