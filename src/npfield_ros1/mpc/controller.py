"""Nonlinear MPC for the Husky with a neural potential as a differentiable cost, solved by
sequential quadratic programming with a Gauss-Newton Hessian.

Problem: x = (x, y, theta, v), u = (a, omega), stages k = 1..N at time k*dt (the models'
horizon steps). Cost sum_k ||x_k - x_ref,k||^2_Wx + ||u_k||^2_Wu + w_o J_o(x_k, k), plus a
terminal weight. The potential enters as the residual sqrt(w_o J) so only first
derivatives of the network are needed (its exact Jacobian comes from autograd).

Why the SQP loop is written here: CasADi's sqpmethod wants an exact or BFGS Hessian of an
expression graph; a Gauss-Newton Hessian of an external network is assembled explicitly
in a few lines, and the QP itself is CasADi's (qrqp by default; osqp selectable).

Local window: a 50 x 50, 0.1 m sub-map, axes aligned with the map, whose centre is
``window_ahead`` metres ahead of the robot along its heading, snapped to map cells (so
that cells are copied, never interpolated). Cells outside the map are occupied. Poses
go from map to window frame by subtracting the window origin; stage poses outside the
window are evaluated at the nearest window point with zero gradient across the border.
"""

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import ObstacleSet, reference_trajectory, transform_points, validate_path
from npfield_ros1.geometry.kinematics import DiffDriveLimits, rk4_step
from npfield_ros1.geometry.path import wrap_angle
from npfield_ros1.geometry.polygon import validate_polygon
from npfield_ros1.maps import GridMap, crop_cells, resample
from npfield_ros1.mpc.dynamics import casadi_rk4
from npfield_ros1.potential import min_sdf_under_footprint, occupancy_mask, sdf_cells


class MPCError(RuntimeError):
    """Raised for bad MPC configuration or input (solver trouble is a flagged result)."""


@dataclass
class MPCConfig:
    horizon: int = 10  # N stages = the models' H
    dt: float = 0.5  # s per stage = the dataset's step
    speed: float = 0.4  # m/s desired along the path
    limits: DiffDriveLimits = field(default_factory=DiffDriveLimits)
    w_pos: float = 2.0  # [1/m^2]
    w_heading: float = 0.3  # [1/rad^2]
    w_speed: float = 0.5
    w_a: float = 0.5
    w_w: float = 0.3
    w_terminal: float = 4.0  # multiplies the last stage's tracking weights
    w_obstacle: float = 4.0  # w_o on the neural potential (J in (0, 1) per obstacle context)
    mode: str = "rti"  # rti: few QP steps per cycle, warm-started; converged: iterate to tol
    rti_iterations: int = 2
    max_iterations: int = 15
    tol: float = 1e-3  # step norm for "converged"
    qp_solver: str = "qrqp"  # a CasADi conic plugin: qrqp, osqp, ...
    window_ahead: float = 1.0  # m the window centre leads the robot
    max_obstacles: int = 3  # M nearest obstacles summed
    safety_margin_cells: float = 0.0  # required min SDF under the footprint (> this) for execution
    check_substeps: int = 5  # map-collision samples per stage in the safety check
    detour_offset: float = 1.0  # m: lateral shift of the reference tried when a walker blocks the plan
    detour_iterations: int = 5  # SQP steps for a detour candidate (it starts far from the warm start)
    detour_release: float = 3.0  # m: a chosen detour side is kept until no obstacle is this close ahead

    def __post_init__(self):
        if self.horizon < 1 or not self.dt > 0:
            raise ConfigError("mpc: horizon >= 1 and dt > 0 required")
        if self.mode not in ("rti", "converged"):
            raise ConfigError("mpc.mode must be rti or converged, got %r" % self.mode)
        if min(self.w_pos, self.w_heading, self.w_speed, self.w_a, self.w_w, self.w_obstacle) < 0:
            raise ConfigError("mpc weights must be >= 0")


@dataclass
class LocalWindow:
    """The model's sub-map and where it sits in the map frame."""

    grid: np.ndarray  # (S, S) int8
    origin: np.ndarray  # (2,) map-frame position of the window's lower-left corner [m]
    size_m: float

    def to_local(self, poses_map):
        p = np.array(poses_map, dtype=np.float64)
        p[..., :2] -= self.origin
        return p


def crop_window(gmap: GridMap, centre_xy, size: int, resolution: float) -> LocalWindow:
    """Crop ``size`` x ``size`` cells around ``centre_xy`` (snapped to cells); outside = occupied."""
    if abs(gmap.resolution - resolution) > 1e-9:
        gmap = resample(gmap, resolution)
    c0 = int(round((centre_xy[0] - gmap.origin[0]) / resolution)) - size // 2
    r0 = int(round((centre_xy[1] - gmap.origin[1]) / resolution)) - size // 2
    win = crop_cells(gmap, r0, c0, size, size)
    return LocalWindow(win.data, np.array(win.origin), size * resolution)


class NPFieldMPC:
    """One controller per configuration: ``step(state, path, grid, obstacles, t)``."""

    def __init__(self, cfg: MPCConfig, potential, footprint):
        self.cfg = cfg
        self.pot = potential  # npfield_ros1.models.inference.NeuralPotential
        if potential.horizon != cfg.horizon:
            raise MPCError("mpc.horizon %d != the model's horizon %d" % (cfg.horizon, potential.horizon))
        self.footprint = validate_polygon(footprint, "mpc.footprint")
        n = cfg.horizon
        self.F = casadi_rk4(cfg.dt, 4)
        x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 2)
        fx = self.F(x, u)
        self.lin = ca.Function("lin", [x, u], [fx, ca.jacobian(fx, x), ca.jacobian(fx, u)]).map(n)
        self.sim = self.F.mapaccum("sim", n)  # one call simulates all N stages
        nv = 6 * n  # w = [u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N]
        self.nv = nv
        self.qp = ca.conic("mpc_qp", cfg.qp_solver, {"h": ca.Sparsity.dense(nv, nv), "a": ca.Sparsity.dense(4 * n, nv)},
                           {"print_iter": False, "print_header": False} if cfg.qp_solver == "qrqp" else {})
        self.prev_U = None  # controls (N, 2) of the plan being executed
        self.prev_X = None
        self.plan_t0 = None  # clock time at which that plan's stage 0 began
        self.plan_n = n  # its first plan_n stages are plan controls; the base brakes after them
        self.detour = None  # (name, sign) of the side kept while a walker is being passed
        self.force_failure = False  # test hook: make the next solve fail

    # -- helpers --------------------------------------------------------------------------
    def _rollout(self, x0, U):
        """(N+1, 4) states from x0 under controls U (N, 2): the same RK4 as the QP's model."""
        xs = np.array(self.sim(np.asarray(x0, float), np.asarray(U, float).T))  # (4, N)
        return np.vstack([np.asarray(x0, float)[None], xs.T])

    def _weights(self):
        c = self.cfg
        w = np.tile([c.w_pos, c.w_pos, c.w_heading, c.w_speed], (c.horizon, 1))
        w[-1] *= c.w_terminal
        return w  # (N, 4)

    def _potential(self, ctx, X, window):
        """Stage potentials J_k(x_k) (N,) and gradients (N, 3) in the map frame."""
        local = window.to_local(X[1:, :3])
        lo, hi = 1e-6, window.size_m - 1e-6
        clamped = local.copy()
        clamped[:, :2] = np.clip(local[:, :2], lo, hi)
        vals, jac = ctx.stage_potential(clamped)
        jac = jac.copy()
        outside = (local[:, :2] < lo) | (local[:, :2] > hi)
        jac[:, :2][outside] = 0.0  # the clamp's derivative across the border
        return vals, jac

    def _cost(self, X, U, ref, vals):
        c = self.cfg
        e = X[1:] - ref
        e[:, 2] = wrap_angle(e[:, 2])
        return float((self._weights() * e ** 2).sum() + c.w_a * (U[:, 0] ** 2).sum() + c.w_w * (U[:, 1] ** 2).sum()
                     + c.w_obstacle * vals.sum())

    def _qp_step(self, x0, X, U, ref, vals, jac):
        """Solve the Gauss-Newton QP in the deltas; returns (dU (N, 2), dX (N, 4)) or None."""
        c, n = self.cfg, self.cfg.horizon
        fx, A, B = self.lin(X[:-1].T, U.T)
        fx, A, B = np.array(fx), np.array(A), np.array(B)  # (4, N), (4, 4N), (4, 2N)
        H = np.zeros((self.nv, self.nv))
        g = np.zeros(self.nv)
        wt = self._weights()
        for k in range(n):
            iu, ix = 6 * k, 6 * k + 2
            H[iu, iu] += 2 * c.w_a
            H[iu + 1, iu + 1] += 2 * c.w_w
            g[iu] += 2 * c.w_a * U[k, 0]
            g[iu + 1] += 2 * c.w_w * U[k, 1]
            e = X[k + 1] - ref[k]
            e[2] = wrap_angle(e[2])
            H[ix:ix + 4, ix:ix + 4] += 2 * np.diag(wt[k])
            g[ix:ix + 4] += 2 * wt[k] * e
            # Gauss-Newton on r = sqrt(w_o J): r r' = w_o J' J' / (4 J), r r_x = w_o J' / 2.
            jk = max(vals[k], 1e-6)
            grad = np.zeros(4)
            grad[:3] = jac[k]
            H[ix:ix + 4, ix:ix + 4] += 2 * c.w_obstacle * np.outer(grad, grad) / (4 * jk)
            g[ix:ix + 4] += c.w_obstacle * grad
        H += 1e-6 * np.eye(self.nv)
        # Linearised dynamics: dx_{k+1} - A_k dx_k - B_k du_k = f(x_k, u_k) - x_{k+1}, dx_0 = 0.
        Aeq = np.zeros((4 * n, self.nv))
        beq = np.zeros(4 * n)
        for k in range(n):
            r = slice(4 * k, 4 * k + 4)
            Aeq[r, 6 * k + 2:6 * k + 6] = np.eye(4)
            Aeq[r, 6 * k:6 * k + 2] = -B[:, 2 * k:2 * k + 2]
            if k > 0:
                Aeq[r, 6 * (k - 1) + 2:6 * (k - 1) + 6] = -A[:, 4 * k:4 * k + 4]
            beq[r] = fx[:, k] - X[k + 1]
        lim = c.limits
        lbx, ubx = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        for k in range(n):
            lbx[6 * k] = -lim.a_max - U[k, 0]
            ubx[6 * k] = lim.a_max - U[k, 0]
            lbx[6 * k + 1] = -lim.w_max - U[k, 1]
            ubx[6 * k + 1] = lim.w_max - U[k, 1]
            lbx[6 * k + 5] = lim.v_min - X[k + 1, 3]
            ubx[6 * k + 5] = lim.v_max - X[k + 1, 3]
        try:
            sol = self.qp(h=H, g=g, a=Aeq, lba=beq, uba=beq, lbx=lbx, ubx=ubx)
        except RuntimeError:
            return None
        if not self.qp.stats().get("success", False):
            return None
        dw = np.array(sol["x"]).ravel()
        if not np.all(np.isfinite(dw)):
            return None
        d = dw.reshape(n, 6)
        return d[:, :2], d[:, 2:]

    def _safety(self, X, window_grid_map: GridMap, obstacles: ObstacleSet, sdf):
        """Exact footprint check of stages 1..N against the window map and the obstacles
        predicted at each stage's time.

        Returns (safe, min SDF [cells], min obstacle distance [m], first unsafe stage index
        into X or None).
        """
        g = window_grid_map
        # The map check also samples between stages: a 1 m footprint turning near a corner
        # can touch it between two 0.5 s samples.
        sub = self.cfg.check_substeps
        t = np.linspace(0.0, 1.0, sub, endpoint=False)[1:]
        between = X[:-1, None, :3] + t[None, :, None] * (X[1:, None, :3] - X[:-1, None, :3])  # (N, sub-1, 3)
        dense = np.concatenate([between, X[1:, None, :3]], axis=1)  # (N, sub, 3): ends at stage k
        poses = dense.reshape(-1, 3) - np.array([g.origin[0], g.origin[1], 0.0])
        inside = (poses[:, 0] >= 0) & (poses[:, 1] >= 0) & (poses[:, 0] < g.shape[1] * g.resolution) & (
            poses[:, 1] < g.shape[0] * g.resolution)
        m = np.full(len(poses), -np.inf)
        if inside.any():
            m[inside] = min_sdf_under_footprint(sdf, g.resolution, self.footprint, poses[inside])
        m = m.reshape(len(X) - 1, sub).min(axis=1)  # (N,) worst sample up to each stage
        n = len(X) - 1
        rob = np.stack([transform_points(self.footprint, X[k + 1, :3]) for k in range(n)])  # (N, K, 2)
        d_stage = obstacles.footprint_distances(rob, np.arange(1, n + 1) * self.cfg.dt)  # (N,)
        bad = (m <= self.cfg.safety_margin_cells) | (d_stage <= 0.0)
        first = int(np.argmax(bad)) + 1 if bad.any() else None
        return not bad.any(), float(m.min()), float(d_stage.min()), first

    def _shifted(self, ref, sign):
        """The reference moved sideways by detour_offset (eased in over three stages)."""
        n = len(ref)
        normal = np.column_stack([-np.sin(ref[:, 2]), np.cos(ref[:, 2])])
        ramp = np.minimum(1.0, np.arange(1, n + 1) / 3.0)[:, None]
        out = ref.copy()
        out[:, :2] += sign * self.cfg.detour_offset * ramp * normal
        return out

    def _obstacle_ahead(self, x0, obstacles: ObstacleSet) -> bool:
        h = np.array([math.cos(x0[2]), math.sin(x0[2])])
        for o in obstacles.obstacles:
            d = np.array([o.x, o.y]) - x0[:2]
            if np.hypot(*d) < self.cfg.detour_release and d @ h > -0.5:
                return True
        return False

    def _braking(self, x0):
        """Controls (N, 2), omega = 0, whose stage averages stop the base: the warm start
        (and filler) of a braking plan. What the base executes and :meth:`_rollout_exec`
        rolls out for stages past the plan is :meth:`_control`'s braking at a_max."""
        lim, n = self.cfg.limits, self.cfg.horizon
        U = np.zeros((n, 2))
        v = x0[3]
        for k in range(n):
            U[k, 0] = -math.copysign(min(lim.a_max, abs(v) / self.cfg.dt), v) if v != 0 else 0.0
            v += U[k, 0] * self.cfg.dt
        return U

    def _segment(self, s, a, w, T, lo, hi):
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

    def _control(self, U, n_plan, tau, v):
        """(a, omega, v_lo, v_hi) executed at plan time ``tau`` with speed ``v``: stage j's
        controls while j < n_plan (speed within the limits), else braking at a_max with
        omega = 0 until the speed reaches 0."""
        lim = self.cfg.limits
        j = int(math.floor(tau / self.cfg.dt + 1e-9))
        if j < n_plan:
            return U[j, 0], U[j, 1], lim.v_min, lim.v_max
        a = -math.copysign(lim.a_max, v) if v != 0 else 0.0
        return a, 0.0, min(0.0, v), max(0.0, v)

    def _rollout_exec(self, x0, U, n_plan=None, shift=0.0):
        """(N+1, 4) states at t = 0, dt, .., N dt of what the base does when it executes
        plan time [shift, shift + N dt) of ``U`` (stage j on [j dt, (j + 1) dt)) from the
        measured state ``x0``: the speed saturates at the limits as velocity_command clips
        it, and from plan time n_plan * dt on the base brakes at a_max to a stop, omega 0.

        Unlike :meth:`_rollout` (the SQP's model, linear in v), this is what the safety
        check needs for fallbacks: a stop inside a stage, and a plan re-checked 0.1 s
        after it was made (one control cycle, a fifth of a stage)."""
        n, dt = self.cfg.horizon, self.cfg.dt
        n_plan = n if n_plan is None else n_plan
        s = np.asarray(x0, dtype=np.float64).copy()
        out = [s.copy()]
        tau = float(shift)
        for k in range(1, n + 1):
            t_out = shift + k * dt
            while tau < t_out - 1e-9:
                t_next = min(t_out, (math.floor(tau / dt + 1e-9) + 1) * dt)
                a, w, lo, hi = self._control(U, n_plan, tau, s[3])
                s = self._segment(s, a, w, t_next - tau, lo, hi)
                tau = t_next
            out.append(s.copy())
        return np.array(out)

    def _plan_shift(self, t):
        """Time [s] since the executed plan began: the clock when the caller gives one, else
        one stage per call (callers that step without time)."""
        if self.plan_t0 is not None and t > self.plan_t0:
            return t - self.plan_t0
        return self.cfg.dt

    def _warm_start(self, tau):
        """The executed plan's controls re-sampled at plan time tau + k dt (stage averages:
        a cycle of 0.1 s moves a fifth of a 0.5 s stage); the last control is held."""
        n, dt = self.cfg.horizon, self.cfg.dt
        U = self.prev_U
        pos = tau / dt + np.arange(n)  # (N,) in stages
        j = np.minimum(np.floor(pos).astype(int), n - 1)
        f = (pos - np.floor(pos))[:, None]
        return (1 - f) * U[j] + f * U[np.minimum(j + 1, n - 1)]

    def _solve(self, x0, ref, ctx, window, U, budget=None):
        """SQP from controls ``U``: returns (U, X, stage potentials, iterations, status)."""
        c = self.cfg
        X = self._rollout(x0, U)
        iters, status = 0, "ok"
        vals, jac = self._potential(ctx, X, window)
        if budget is None:
            budget = c.rti_iterations if c.mode == "rti" else c.max_iterations
        for it in range(budget):
            step = None if self.force_failure else self._qp_step(x0, X, U, ref, vals, jac)
            if step is None:
                status = "solver_failed"
                break
            dU, dX = step
            iters += 1
            alpha = 1.0
            if c.mode == "converged":  # backtracking on the cost of the re-simulated trajectory
                cur = self._cost(X, U, ref, vals)
                while alpha > 1e-3:
                    Ut = U + alpha * dU
                    Xt = self._rollout(x0, Ut)
                    vt, jt = self._potential(ctx, Xt, window)
                    if self._cost(Xt, Ut, ref, vt) <= cur:
                        break
                    alpha *= 0.5
            U = U + alpha * dU
            U[:, 0] = np.clip(U[:, 0], -c.limits.a_max, c.limits.a_max)
            U[:, 1] = np.clip(U[:, 1], -c.limits.w_max, c.limits.w_max)
            X = self._rollout(x0, U)
            X[:, 3] = np.clip(X[:, 3], c.limits.v_min, c.limits.v_max)
            vals, jac = self._potential(ctx, X, window)
            if np.linalg.norm(alpha * dU) < c.tol:
                break
        else:
            if c.mode == "converged" and budget > 0:
                status = "not_converged"
        return U, X, vals, iters, status

    # -- the control cycle ------------------------------------------------------------------
    def step(self, state, reference_path, grid: GridMap, obstacles: ObstacleSet = ObstacleSet(), t: float = 0.0):
        """state (x, y, theta, v) map frame; reference_path (K, 2) map frame; obstacles now.

        Returns (u (2,), predicted trajectory (N+1, 4), info dict).
        """
        c, n = self.cfg, self.cfg.horizon
        t_start = time.perf_counter()
        x0 = np.asarray(state, dtype=np.float64)
        if x0.shape != (4,) or not np.all(np.isfinite(x0)):
            raise MPCError("state must be 4 finite numbers (x, y, theta, v)")
        path = validate_path(reference_path, "reference_path")
        ref = reference_trajectory(path, x0[:2], c.speed, c.dt, n)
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
        t_enc = time.perf_counter()
        # Warm start: the executed plan moved on by the time since it began.
        tau = self._plan_shift(t)
        U0 = self._warm_start(tau) if self.prev_U is not None else np.zeros((n, 2))
        # A side chosen to pass a walker is kept while the walker is near and ahead: one
        # solve per cycle instead of re-deciding (two extra solves) every cycle.
        if self.detour is not None and not self._obstacle_ahead(x0, near):
            self.detour = None
        ref_main = ref if self.detour is None else self._shifted(ref, self.detour[1])
        U, X, vals, iters, status = self._solve(x0, ref_main, ctx, window, U0)
        if self.detour is not None and status == "ok":
            status = "ok:detour_%s" % self.detour[0]
        t_solve = time.perf_counter()
        wmap = GridMap(window.grid, self.pot.res, tuple(window.origin))
        sdf = sdf_cells(occupancy_mask(window.grid))
        fallback = None
        if status == "solver_failed" or not np.all(np.isfinite(U)):
            fallback = "solver_failed"
        else:
            safe, min_sdf, d_obs, first_bad = self._safety(X, wmap, near, sdf)
            if not safe and d_obs <= 0.0 and c.detour_offset > 0:
                # Blocked by a moving obstacle: a local cost cannot pick a side when the
                # walker comes head-on, so try the reference shifted to either side.
                for side, sign in (("right", -1.0), ("left", 1.0)):
                    if self.detour is not None and self.detour[0] == side:
                        continue  # that is what was just solved
                    Ud, Xd, vd, itd, std = self._solve(x0, self._shifted(ref, sign), ctx, window, U,
                                                       budget=c.detour_iterations)
                    iters += itd
                    if std == "solver_failed":
                        continue
                    ok_d, m_d, o_d, fb_d = self._safety(Xd, wmap, near, sdf)
                    if ok_d:
                        U, X, vals, safe, min_sdf, d_obs, first_bad = Ud, Xd, vd, True, m_d, o_d, None
                        status = "ok:detour_%s" % side
                        self.detour = (side, sign)
                        break
            if not safe:
                fallback = "unsafe_plan"
        u0 = U[0].copy()
        plan = (U, n, t)  # what the next cycle continues from: (controls, plan stages, start)
        if fallback is not None:
            # 1) the optimised plan up to its first unsafe stage, braking from there (keeps
            #    progress while stopping short of the predicted contact); 2) the plan being
            #    executed, continued from now (it checked safe when chosen); 3) brake now.
            #    The first that checks safe is used. All three are rolled out as the base
            #    executes them (speed saturating, stops inside a stage).
            candidates = []
            if fallback == "unsafe_plan" and first_bad is not None and first_bad >= 3:
                keep = first_bad - 2
                Ut = np.vstack([U[:keep], self._braking(X[keep])[: n - keep]])
                candidates.append(("truncated", Ut, keep, 0.0, (Ut, keep, t)))
            if self.prev_U is not None:
                candidates.append(("shifted_previous", self.prev_U, self.plan_n, tau, None))
            Ub = self._braking(x0)
            candidates.append(("braking", Ub, 0, 0.0, (Ub, 0, t)))
            for name, Uc, n_plan, shift, new_plan in candidates:
                Xc = self._rollout_exec(x0, Uc, n_plan, shift)
                safe, min_sdf, d_obs, _ = self._safety(Xc, wmap, near, sdf)
                if safe or name == "braking":
                    u0 = np.array(self._control(Uc, n_plan, shift, x0[3])[:2], dtype=np.float64)
                    U, X, plan = Uc, Xc, new_plan
                    status = "%s:%s" % (fallback, name)
                    break
        if plan is not None:  # a continued plan keeps its controls and start time
            self.prev_U, self.plan_n, self.plan_t0 = plan
        self.prev_X = X
        t_end = time.perf_counter()
        info = {
            "status": status, "iterations": iters, "ok": fallback is None,
            "time_crop": t_crop - t_start, "time_encode": t_enc - t_crop, "time_solve": t_solve - t_enc,
            "time_check": t_end - t_solve,  # safety check, detour candidates and fallbacks
            "time_total": t_end - t_start, "min_clearance_cells": min_sdf, "min_obstacle_distance": d_obs,
            "potential": vals.tolist(), "reference": ref, "window_origin": window.origin.tolist(),
        }
        return u0, X, info

    def reset(self):
        self.prev_U = self.prev_X = self.detour = self.plan_t0 = None
        self.plan_n = self.cfg.horizon
