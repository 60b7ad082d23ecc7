"""What the neural-potential MPC executes when its optimised plan is unusable: the
fallbacks tried in order and the evasions, each rolled out as the base executes it
(:mod:`.execution`) and judged by the safety check (:mod:`.safety`)."""

from dataclasses import dataclass

import numpy as np

from npfield_ros1.mpc.walkers import cautious_speed


@dataclass
class Fallback:
    """What is executed instead of an unusable optimised plan."""

    U: np.ndarray  # (N, 2) its controls
    X: np.ndarray  # (N+1, 4) its states, rolled out as the base executes them
    u0: np.ndarray  # (2,) the control sent now
    limits: object  # DiffDriveLimits an escape executes within (the base's); None: the planner's
    plan: object  # the ExecutedPlan the next cycle continues from; None: the current one goes on
    status: str  # "<reason>:<fallback name>"
    verdict: object  # its SafetyVerdict
    # (lo, hi) m/s the speed sent now stays within: a plan braking past its stages stops
    # at 0, where a_max over a control period would send it the other way
    v_bounds: tuple = (-float("inf"), float("inf"))


@dataclass
class ExecutedPlan:
    """The plan the base is executing: the next cycle continues from it."""

    U: np.ndarray  # (N, 2) controls
    n_plan: int  # its first n_plan stages are plan controls; the base brakes after them
    t0: float  # clock time at which its stage 0 began
    limits: object = None  # DiffDriveLimits it executes within (None: the planner's; an escape's own)


def iter_growing(items):
    """Iterate over a list that the loop body may append to."""
    i = 0
    while i < len(items):
        yield items[i]
        i += 1


class Fallbacks:
    """``choose(...)``: the first candidate that checks safe, else the least bad."""

    def __init__(self, cfg, execution, safety, escape):
        self.cfg, self.exec, self.safety, self.escape = cfg, execution, safety, escape

    def choose(self, x0, U, X, verdict, fallback, tau, t, obstacles, plan, stuck_since, heading, path=None, known=None,
               w0=None):
        """The executed plan when the optimised one is unusable, the first that checks safe
        of: 0) with a wall in its way, the global path followed by pure pursuit; 1) the
        optimised plan up to its first unsafe stage, braking from there (keeps
        progress while stopping short of the predicted contact); 2) when stopped off the
        path's heading with a wall in the way, turning in place onto it; 2b) after standing
        so for stuck_time, backing straight off; 3) the plan being
        executed, continued from now (it checked safe when chosen); 4) braking now;
        5) an evasion, when even a stop is reached by a walker's predicted box. With none
        safe: the wall-clear candidate that keeps farthest from the obstacles (braking
        when none is wall-clear). All are rolled out as the base executes them; ``known``
        holds the (X, verdict) of candidates the cycle already rolled out and checked;
        ``w0`` is the base's yaw rate now, which the rollouts ramp from.

        Returns a :class:`Fallback`."""
        c, n = self.cfg, self.cfg.horizon
        ex = self.exec
        candidates = []
        if path is not None and c.follow_lookahead > 0 and verdict is not None and not verdict.wall_clear:
            # A wall in the optimised plan's way: the global path itself (footprint-checked)
            # followed closely, before stopping short of the wall.
            Uf, kf = ex.follow_path(x0, path, cautious_speed(c, x0, obstacles), c.follow_lookahead)
            candidates.append(("follow_path", Uf, kf, 0.0, None, ExecutedPlan(Uf, kf, t)))
        if fallback == "unsafe_plan" and verdict.first_bad is not None and verdict.first_bad >= 3:
            keep = verdict.first_bad - 2
            Ut = np.vstack([U[:keep], ex.braking(X[keep])[: n - keep]])
            candidates.append(("truncated", Ut, keep, 0.0, None, ExecutedPlan(Ut, keep, t)))
        if heading is not None and (verdict is None or not verdict.wall_clear):
            # Stopped across the path at a turn the body cannot drive round (a gap, a
            # corridor corner): a diff-drive base turns in place where its footprint allows,
            # and the next cycle's plan starts along the path.
            Ua, ka = ex.align(x0, heading)
            candidates.append(("align", Ua, ka, 0.0, None, ExecutedPlan(Ua, ka, t)))
        if (c.back_off_distance > 0 and stuck_since is not None and t - stuck_since >= c.stuck_time
                and self.escape.v_min < 0):
            # Stood that long nose-in at a wall end where neither turning nor driving on
            # checks safe: back straight off, so the next plans have room to turn.
            Ub, kb = ex.back_off(x0, c.back_off_distance, min(c.back_off_speed, -self.escape.v_min))
            candidates.append(("back_off", Ub, kb, 0.0, self.escape, ExecutedPlan(Ub, kb, t, self.escape)))
        if plan is not None:
            candidates.append(("shifted_previous", plan.U, plan.n_plan, tau, plan.limits, None))
        Ub = ex.braking(x0)
        candidates.append(("braking", Ub, 0, 0.0, None, ExecutedPlan(Ub, 0, t)))
        evasions = [("evade_" + name, Ue, k, 0.0, self.escape, ExecutedPlan(Ue, k, t, self.escape))
                    for name, Ue, k in ex.evasions(self.escape)]
        chosen, best_key, safe_escapes, held = None, None, [], None
        escaping = plan is not None and plan.limits is self.escape
        queue = candidates + evasions
        checked = dict(known or {})  # name -> (X, verdict)
        for i, cand in enumerate(iter_growing(queue)):
            name, Uc, n_plan, shift, lim, _ = cand
            if name not in checked:
                # This candidate and the rest of its kind (the fallbacks, or the escapes)
                # in one batched check: the order of the choice is unchanged, the checks
                # cost a fraction of one by one.
                kind = name.startswith("evade_")
                todo = [q for q in queue[i:] if q[0].startswith("evade_") == kind and q[0] not in checked]
                Xs = [ex.rollout(x0, q[1], q[2], q[3], q[4], w0) for q in todo]
                for q, Xq, vq in zip(todo, Xs, self.safety.check_many(Xs, obstacles)):
                    checked[q[0]] = (Xq, vq)
            Xc, v = checked[name]
            if name.startswith("evade_") and not name.endswith("_short") and v.first_wall is not None \
                    and min(n_plan, v.first_wall - 2) >= 1:
                # An escape that meets a wall only seconds on (backing down a corridor from a
                # walker): the same escape stopped a stage before that wall. Ranked as it
                # is, a walker's contact in one second would beat a wall three seconds off.
                k = min(n_plan, v.first_wall - 2)
                queue.append((name + "_short", Uc, k, 0.0, lim, ExecutedPlan(Uc, k, t, lim)))
            if v.safe and not name.startswith("evade_"):
                chosen = (cand, Xc, v)
                break
            if v.safe:
                safe_escapes.append((min(v.min_obstacle_distance, 1.0), -len(safe_escapes), cand, Xc, v))
                continue
            braking = name == "braking"
            # Wall-clear first; then clear of the walkers as tracked (only the margins
            # failed), farthest from them; then the latest predicted contact (time for the
            # walker or the next cycle to do better); among wall contacts, stop.
            key = ((1, v.clearance > 0, min(v.clearance, 1.0), v.first_obstacle, v.min_obstacle_distance, braking)
                   if v.wall_clear else (0, braking, v.first_obstacle, v.min_obstacle_distance))
            if best_key is None or key > best_key:
                best_key, best = key, (cand, Xc, v)
            if escaping and name == "shifted_previous" and v.wall_clear:
                held = (key, (cand, Xc, v))
        if chosen is None and safe_escapes:  # the escape that keeps farthest from the walkers
            chosen = max(safe_escapes, key=lambda e: e[:2])[2:]
        if chosen is None and held is not None and held[0][:2] == best_key[:2] \
                and held[0][2] >= best_key[2] - c.evade_hold:
            # None checks safe: the escape under way goes on unless another keeps clearly
            # farther from the walkers; a new pick each cycle (left, then right) cancels out.
            chosen = held[1]
        if chosen is None:
            chosen = best
        (name, Uc, n_plan, shift, lim, new_plan), Xc, v = chosen
        a0, w0, lo, hi = ex.control(Uc, n_plan, shift, x0[3], lim)
        return Fallback(Uc, Xc, np.array([a0, w0], dtype=np.float64), lim, new_plan, "%s:%s" % (fallback, name), v,
                        (lo, hi))
