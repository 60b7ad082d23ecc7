"""The neural-potential MPC's configuration (the ``mpc:`` section of a plugin)."""

from dataclasses import dataclass, field

import casadi as ca

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry.kinematics import HUSKY_MAX_ALPHA, DiffDriveLimits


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
    qp_solver: str = "daqp"  # a CasADi conic plugin; daqp: exact and fastest here on the condensed QP (qrqp broke bounds, README)
    window_ahead: float = 1.0  # m the window centre leads the robot
    max_obstacles: int = 3  # M nearest obstacles summed
    wall_margin: float = 0.03  # m the exact footprint keeps from cell squares: a command acts up to a cycle late
    obstacle_margin: float = 0.1  # m kept from a walker's predicted box: tracked velocities are noisy
    walker_speed_margin: float = 0.4  # s: a walker's box grows by speed x this a side (turns, speed changes)
    # m/s a track coasting unseen (behind the laser, shadowed) may have strayed from its
    # prediction per second since its last measurement and of the plan, in the safety check:
    # a walker that turns behind the robot (0: a coasting track trusted as measured); the
    # tracker's own gate widens as fast. Tracks planned as standing are not grown
    unseen_growth: float = 0.5
    w_walker: float = 10.0  # weight on entering a walker's predicted disc (the model alone under-predicts fast walkers)
    walker_clearance: float = 0.9  # m centre to centre: the body's half-diagonal 0.6 + a walker's half-width 0.3
    walker_range: float = 6.0  # m: walkers farther than this do not enter the cost
    still_speed: float = 0.15  # m/s: slower tracks are planned as standing (a standing person's tracked velocity is noise)
    people_speed: float = 0.1  # m/s desired next to a tracked person: one can step out at 1.4 m/s, and a crawl leaves the escapes time
    people_near: float = 1.5  # m centre to centre: people_speed at or below this
    people_far: float = 3.0  # m: the full speed from this distance on (linear between)
    people_behind: float = 0.5  # m behind the robot's centre (its half-length) from which people no longer slow it
    check_substeps: int = 5  # samples per stage in the safety check (0.1 s at dt 0.5)
    # rad/s^2 the base's yaw rate ramps at (husky_velocity_controller's angular.z
    # max_acceleration): the check rolls plans out with it; 0: the rate changes at once
    base_yaw_accel: float = HUSKY_MAX_ALPHA
    align_angle: float = 0.35  # rad: a blocked plan this far off the path heading tries turning onto it in place first
    # Tight corners (mpc/corners.py): the reference stops at the vertex and turns there.
    corner_angle: float = 0.3  # rad: sharper path vertices are candidates (0: never); the MPC rounds gentler ones
    corner_room: float = 0.15  # m the in-place turn at a vertex keeps from walls for the plan to round it while driving
    corner_behind: float = 0.3  # m: a vertex this far behind the robot's projection still holds it (overshoot)
    corner_yaw_rate: float = 0.6  # rad/s of the reference's turn at the vertex (the navigator's final-turn rate)
    # Tight passages (mpc/passages.py): the path driven segment by segment, turning in place on the vertices.
    tight_room: float = 0.1  # m: the footprint along the path this close to a wall makes a passage tight (0: never); an 0.86 m door
    tight_reach: float = 2.0  # m of path ahead looked at: room to line up on the segment before the gap
    tight_margin: float = 0.015  # m kept from walls there: the search kept 0.03, the tracking is good to about 0.015
    tight_speed: float = 0.25  # m/s at most: stopping on a vertex within a stage at a_max
    tight_arrive: float = 0.02  # m from a vertex that counts as on it
    tight_align: float = 0.03  # rad: turning in place on a vertex until the body points this close along the next segment
    # A plan that stands still before a drivable path (mpc/passages.py, StallWatch).
    stall_time: float = 2.0  # s of standing plans before the path is followed (0: never); a crossing walker is waited for longer by its check
    stall_distance: float = 1.0  # m of path followed then: past a gap in front of the robot
    stall_progress: float = 0.05  # m the plan's first 1.5 s move under which it stands still
    follow_lookahead: float = 0.3  # m: the path-following fallback's pure-pursuit point (0: no such fallback); short, so it cuts no corner the body cannot
    # Stopped with a wall in every plan's way for stuck_time: back straight off (0: never);
    # a body stopped nose-in at a wall end can neither turn nor drive on.
    stuck_time: float = 1.5  # s: shorter than the navigator's 10 s oscillation timer, longer than a turn's start
    back_off_distance: float = 0.3  # m: a 1.0 m body turns clear of a corner it was 0.2 m from
    back_off_speed: float = 0.15  # m/s backwards (within the escape limits)
    # An evasion is an emergency: it may use the base's limits (Husky's controller: 1.0 m/s
    # either way, 3 m/s^2, 2 rad/s), not the comfort limits above; acceleration and turn rate
    # keep a margin below them.
    # m/s an evasion may back away at (0: never reverse): the base's 1.0, as forwards; at 0.5
    # a robot backing from a 1.1-1.4 m/s walker coming at it down a passage was caught
    evade_reverse_speed: float = 1.0
    evade_speed: float = 1.0  # m/s forward
    evade_accel: float = 2.0  # m/s^2
    evade_yaw_rate: float = 1.5  # rad/s
    # s an evasion goes on while it checks safe and keeps at least as far from the walkers
    # as the new plan would (0: re-decide every cycle, which dithers from side to side)
    evade_commit: float = 1.0
    # m of tracked clearance an escape under way may give up to a new one when no
    # candidate checks safe (0: the best each cycle, which alternates turning left and right)
    evade_hold: float = 0.1
    detour_offset: float = 1.0  # m: lateral shift of the reference tried when a walker blocks the plan
    # SQP steps for each detour candidate: 2, not 5, because an unsafe cycle solves two
    # and the time they take delays the very command that must evade
    detour_iterations: int = 2
    detour_release: float = 3.0  # m: a chosen detour side is kept until no obstacle is this close ahead
    # s of the cycle the detour solves may fill, counted from the cycle's start with a
    # side's expected cost (the main solve's time per SQP step) and fallback_reserve
    # (planners.yaml: 0.08 of the 10 Hz period). 0, the default: no limit, so a caller
    # that simulates no compute time (tests, the benchmark's ignore) plans alike anywhere
    cycle_budget: float = 0.0
    fallback_reserve: float = 0.03  # s the fallbacks' batched rollouts and checks take in an unsafe cycle

    def __post_init__(self):
        if self.horizon < 1 or not self.dt > 0:
            raise ConfigError("mpc: horizon >= 1 and dt > 0 required")
        if self.mode not in ("rti", "converged"):
            raise ConfigError("mpc.mode must be rti or converged, got %r" % self.mode)
        if not ca.has_conic(self.qp_solver):
            raise ConfigError("mpc.qp_solver: CasADi has no QP plugin %r (daqp, qpoases, qrqp, osqp, ...)" % self.qp_solver)
        if min(self.w_pos, self.w_heading, self.w_speed, self.w_a, self.w_w, self.w_obstacle) < 0:
            raise ConfigError("mpc weights must be >= 0")
        if min(self.wall_margin, self.obstacle_margin, self.evade_reverse_speed, self.walker_speed_margin,
               self.unseen_growth, self.w_walker, self.walker_clearance, self.walker_range, self.still_speed,
               self.people_behind, self.align_angle,
               self.corner_angle, self.corner_room, self.corner_behind, self.stuck_time, self.back_off_distance,
               self.follow_lookahead, self.evade_commit, self.evade_hold, self.tight_room, self.tight_reach,
               self.tight_margin, self.stall_time, self.cycle_budget, self.fallback_reserve, self.base_yaw_accel) < 0 \
                or not self.tight_speed > 0 or not self.tight_arrive > 0 or not self.tight_align > 0 \
                or not self.stall_distance > 0 or not self.stall_progress > 0 \
                or self.check_substeps < 1 or not self.corner_yaw_rate > 0 or not self.back_off_speed > 0:
            raise ConfigError("mpc: the margins, walker terms, corner and tight-passage terms, evade_reverse_speed, "
                              "cycle_budget, fallback_reserve and base_yaw_accel "
                              "must be >= 0, check_substeps >= 1, corner_yaw_rate, back_off_speed, tight_speed, "
                              "tight_arrive, tight_align, stall_distance and stall_progress > 0")
        try:
            self.escape_limits()
        except ConfigError as e:
            raise ConfigError("mpc: evade_speed, evade_accel, evade_yaw_rate, evade_reverse_speed: %s" % e) from None
        if not 0 <= self.people_speed <= self.speed or not 0 <= self.people_near <= self.people_far:
            raise ConfigError("mpc: need 0 <= people_speed <= speed and 0 <= people_near <= people_far")

    def escape_limits(self) -> DiffDriveLimits:
        """The limits an evasion executes within (never below the comfort limits)."""
        lim = self.limits
        return DiffDriveLimits(v_min=min(lim.v_min, -self.evade_reverse_speed), v_max=max(lim.v_max, self.evade_speed),
                               a_max=max(lim.a_max, self.evade_accel), w_max=max(lim.w_max, self.evade_yaw_rate),
                               allow_reverse=lim.allow_reverse or self.evade_reverse_speed > 0)
