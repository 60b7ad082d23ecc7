"""The MPC's safety check and fallbacks: exact footprint against cell squares, turns
sub-stepped, standing still judged by the same walker prediction as moving."""

import math
from dataclasses import replace

import numpy as np
import pytest

from npfield_ros1.geometry import MovingObstacle, ObstacleSet, transform_points
from npfield_ros1.maps import GridMap
from npfield_ros1.mpc import MPCConfig, NPFieldMPC
from npfield_ros1.mpc.safety import SafetyCheck
from npfield_ros1.mpc.walkers import cautious_speed
from npfield_ros1.potential import min_sdf_under_footprint, occupancy_mask, sdf_cells

from helpers import FOLDED, REPO


def _wall_below(y_top=2.6):
    data = np.zeros((60, 80), np.int8)
    data[: int(round(y_top / 0.1)), :] = 100  # occupied for y < y_top
    return GridMap(data, 0.1)


def _check(grid, margin=0.0):
    chk = SafetyCheck(FOLDED, 0.5, 5, margin, 0.1, 2.5)
    chk.prepare(grid, (3.0, 3.0))
    return chk


def test_a_body_two_centimetres_into_a_cell_square_is_unsafe():
    grid = _wall_below()
    y = 2.6 + 0.33 - 0.02  # the lower edge 2 cm into the wall row; no cell centre under the body
    X = np.array([[3.0, y + 0.2, 0.0, 0.0], [3.0, y, 0.0, 0.0]])
    sdf = sdf_cells(occupancy_mask(grid.data))
    assert min_sdf_under_footprint(sdf, 0.1, FOLDED, X[1:, :3])[0] > 0  # a cell-centre test passes it
    v = _check(grid).check(X, ObstacleSet())
    assert not v.safe and not v.wall_clear and v.first_bad == 1


def test_a_turn_that_swings_a_corner_into_the_wall_between_stages_is_unsafe():
    grid = _wall_below()
    # Heading 0 and heading pi both keep 7 cm from the wall; the half-turn between them
    # sweeps the 1 m body's corner 0.6 m out, into it.
    X = np.array([[3.0, 3.0, 0.0, 0.0], [3.0, 3.0, math.pi - 1e-6, 0.0]])
    chk = _check(grid)
    assert chk.checker.clear(grid, X[:, :3]).all()
    v = chk.check(X, ObstacleSet())
    assert not v.safe and v.first_bad == 1
    # Turning the body where it can: away from the wall, 0.2 rad.
    assert chk.check(np.array([[3.0, 3.0, 0.0, 0.0], [3.0, 3.1, 0.2, 0.0]]), ObstacleSet()).safe


def test_plans_checked_together_get_the_verdicts_of_the_exact_test_pose_by_pose():
    # Random plans in a room with clutter, two walkers: the batched check, whose exact wall
    # test runs only next to walls, against the footprint tested at every sub-step pose.
    rng = np.random.default_rng(3)
    data = (rng.random((60, 80)) < 0.004).astype(np.int8) * 100
    data[:, 70:] = 100
    grid = GridMap(data, 0.1)
    chk = SafetyCheck(FOLDED, 0.5, 5, 0.03, 0.1, 2.5, 0.25)
    chk.prepare(grid, (3.0, 3.0))
    walkers = ObstacleSet([MovingObstacle(x=5.0, y=3.5, theta=math.pi, vx=-1.2, vy=0.0, id=1),
                           MovingObstacle(x=3.5, y=1.0, theta=1.6, vx=0.0, vy=0.8, id=2)])
    plans = []
    for _ in range(40):
        th = 3.0 * rng.random() + np.cumsum(rng.normal(0.0, 0.4, 11))
        v = rng.uniform(-0.5, 1.0, 11)
        plans.append(np.column_stack([3.0 + np.cumsum(np.cos(th) * v * 0.5), 3.0 + np.cumsum(np.sin(th) * v * 0.5),
                                      th, v]))
    together = chk.check_many(plans, walkers)
    kinds = set()
    for X, v in zip(plans, together):
        dense = chk._dense(X[None])[0]  # (N, S, 3)
        exact = chk.checker.clear(chk.grid, dense.reshape(-1, 3), 0.03).reshape(len(X) - 1, -1).all(axis=1)
        assert v.wall_clear == bool(exact.all())
        assert v.first_wall == (None if exact.all() else int(np.argmax(~exact)) + 1)
        # The walkers as tracked, every footprint-box pair computed: the nearest is the same.
        rob = transform_points(FOLDED, dense.reshape(-1, 3))
        t = ((np.arange(len(X) - 1)[:, None] + np.linspace(0.0, 1.0, 6)[1:][None, :]) * 0.5).ravel()
        assert v.clearance == float(walkers.footprint_distances(rob, t).min())
        assert v == chk.check(X, walkers)
        kinds.add((v.safe, v.wall_clear))
    assert len(kinds) >= 3  # safe, walls hit and walkers hit all occur
    assert chk.check_many([], walkers) == []


@pytest.fixture(scope="module")
def mpc():
    from npfield_ros1.models.inference import NeuralPotential

    pot = NeuralPotential.load(REPO / "models" / "dynamic_mlp.pt", threads=1)
    return NPFieldMPC(MPCConfig(), pot, FOLDED)


def test_a_walker_heading_at_the_stopped_robot_is_evaded_not_waited_for(mpc):
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    x0 = np.array([3.0, 3.0, 0.0, 0.0])
    walker = ObstacleSet([MovingObstacle(3.0, 7.5, -math.pi / 2, 0.0, -1.0)])  # from the left, at the robot, 4 s away
    mpc.reset()
    mpc.safety.prepare(grid, x0[:2])
    braking = mpc.exec.rollout(x0, mpc.exec.braking(x0), n_plan=0)
    assert not mpc.safety.check(braking, walker).safe  # standing still is hit
    U = np.zeros((10, 2))
    X = mpc.exec.rollout(x0, U)
    verdict = mpc.safety.check(X, walker)
    fb = mpc._fallback(x0, U, X, verdict, "unsafe_plan", 0.0, 0.0, walker)
    X, status = fb.X, fb.status
    assert status.startswith("unsafe_plan:evade_"), status
    assert mpc.safety.check(X, walker).safe  # the escape keeps clear of the predicted walker
    assert np.hypot(*(X[-1, :2] - x0[:2])) > 0.5


def test_every_escape_is_judged_on_the_map_not_on_the_check_window(mpc):
    """In open space each evasion, rolled out at the base's limits (1 m/s for the 5 s
    horizon: farther than a comfort-speed plan goes), is wall-clear."""
    grid = GridMap(np.zeros((200, 200), np.int8), 0.1)
    x0 = np.array([10.0, 10.0, 0.0, 0.0])
    mpc.reset()
    mpc.safety.prepare(grid, x0[:2])
    reach = {}
    for name, U, k in mpc.exec.evasions(mpc.escape):
        X = mpc.exec.rollout(x0, U, k, 0.0, mpc.escape)
        reach[name] = np.hypot(*(X[-1, :2] - x0[:2]))
        assert mpc.safety.check(X, ObstacleSet()).wall_clear, name
    assert reach["ahead"] > 4.0


def test_braking_is_kept_when_no_walker_threatens(mpc):
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    x0 = np.array([3.0, 3.0, 0.0, 0.3])
    mpc.reset()
    mpc.safety.prepare(grid, x0[:2])
    U = np.tile([0.5, 0.0], (10, 1))
    X = mpc.exec.rollout(x0, U)
    verdict = mpc.safety.check(X, ObstacleSet())
    fb = mpc._fallback(x0, U, X, verdict, "solver_failed", 0.0, 0.0, ObstacleSet())
    assert fb.status == "solver_failed:braking" and fb.u0[0] < 0 and fb.limits is None


def test_an_unavoidable_walker_is_met_as_late_as_possible(mpc):
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    x0 = np.array([3.0, 3.0, 0.0, 0.0])
    walker = ObstacleSet([MovingObstacle(3.0, 4.9, -math.pi / 2, 0.0, -1.0)])  # 1.2 s away: too soon even at the base's limits
    mpc.reset()
    mpc.safety.prepare(grid, x0[:2])
    braking = mpc.safety.check(mpc.exec.rollout(x0, mpc.exec.braking(x0), n_plan=0), walker)
    U = np.zeros((10, 2))
    X = mpc.exec.rollout(x0, U)
    fb = mpc._fallback(x0, U, X, mpc.safety.check(X, walker), "unsafe_plan", 0.0, 0.0, walker)
    X, status = fb.X, fb.status
    chosen = mpc.safety.check(X, walker)
    assert not chosen.safe and status.startswith("unsafe_plan:evade_")
    # Ranked first by the room kept from the walker as tracked (its box not grown): braking
    # is walked into, the escape is not; with that equal, by the latest contact.
    assert braking.clearance == 0.0
    assert chosen.clearance > 0.0 or (chosen.first_obstacle, chosen.min_obstacle_distance) > (
        braking.first_obstacle, braking.min_obstacle_distance)


@pytest.mark.parametrize("reverse, short", [(0.5, True), (1.0, False)])
def test_a_walker_head_on_in_a_dead_end_corridor_is_backed_away_from_short_of_the_end(mpc, reverse, short):
    # A 1.6 m corridor along x, closed 2.1 m behind the robot's rear; a 0.3 m/s walker
    # comes head-on. Every turn or pull-over meets the side walls: the escape is a retreat
    # that stops before the end wall, not standing still to be walked into. Backing at
    # 0.5 m/s for the whole horizon (2.4 m) would meet the end wall after 4 s, so it is the
    # escape stopped short of it; at the base's 1.0 m/s the 1.5 s back-up already stops there.
    data = np.full((60, 120), 100, np.int8)
    data[22:38, 40:120] = 0  # free: y 2.2-3.8, x from 4.0 on
    grid = GridMap(data, 0.1)
    x0 = np.array([6.6, 3.0, 0.0, 0.0])  # facing +x, the open end
    walker = ObstacleSet([MovingObstacle(8.9, 3.05, math.pi, -0.3, 0.0)])  # 1.45 m ahead of the nose
    m = NPFieldMPC(replace(mpc.cfg, evade_reverse_speed=reverse), mpc.pot, FOLDED)
    m.safety.prepare(grid, x0[:2])
    braking = m.safety.check(m.exec.rollout(x0, m.exec.braking(x0), n_plan=0), walker)
    assert braking.wall_clear and not braking.safe  # standing still is walked into
    U = np.zeros((10, 2))
    X = m.exec.rollout(x0, U)
    fb = m._fallback(x0, U, X, m.safety.check(X, walker), "unsafe_plan", 0.0, 0.0, walker)
    assert fb.status.startswith("unsafe_plan:evade_back") and fb.status.endswith("_short") == short, fb.status
    assert fb.verdict.wall_clear and fb.X[-1, 0] < x0[0] - 1.0  # backed more than a metre, clear of the end wall
    assert fb.verdict.first_obstacle > braking.first_obstacle


def test_escapes_that_all_fail_the_margins_are_graded_by_the_walker_as_tracked():
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    chk = SafetyCheck(FOLDED, 0.5, 5, 0.0, 0.1, 2.5, speed_margin=0.25)
    chk.prepare(grid, (3.0, 3.0))
    # A 1.2 m/s walker (0.5 m across) crossing 0.2 m ahead of the robot's front: its box,
    # grown by 0.3 m a side for the speed margin, reaches the stopped robot.
    walker = ObstacleSet([MovingObstacle(3.95, 5.5, -math.pi / 2, 0.0, -1.2)])
    stopped = np.tile([3.0, 3.0, 0.0, 0.0], (11, 1))
    v = chk.check(stopped, walker)
    assert not v.safe and 0.15 < v.clearance < 0.25
    ahead = stopped.copy()
    ahead[:, 0] += 0.5
    assert chk.check(ahead, walker).clearance == 0.0  # driving on meets it


def test_the_desired_speed_drops_next_to_a_person_and_recovers_away_from_them(mpc):
    c = mpc.cfg
    x0 = np.array([3.0, 3.0, 0.0, 0.3])
    def at(d):
        return cautious_speed(mpc.cfg, x0, ObstacleSet([MovingObstacle(3.0, 3.0 + d, 0.0, 0.0, 0.0)]))
    assert at(c.people_near - 0.1) == pytest.approx(c.people_speed)
    assert c.people_speed < at(0.5 * (c.people_near + c.people_far)) < c.speed
    assert at(c.people_far + 0.1) == c.speed == cautious_speed(mpc.cfg, x0, ObstacleSet())
    # Passed: a person 1 m behind the robot, beside its track, no longer slows it.
    behind = ObstacleSet([MovingObstacle(2.0, 3.0 + c.people_near - 0.1, 0.0, 0.0, 0.0)])
    assert cautious_speed(mpc.cfg, x0, behind) == c.speed
    assert cautious_speed(MPCConfig(people_behind=2.0), x0, behind) < c.speed


def test_an_escape_uses_the_base_limits_where_the_comfort_limits_are_too_slow(mpc):
    """A 1 m/s walker 1.8 s from a stopped robot: within the planner's comfort limits
    (0.5 m/s², 0.5 m/s) every escape is still reached; within the base's (2 m/s², 1 m/s,
    backing at 1 m/s) one keeps clear, and the command it sends is beyond the comfort
    limits."""
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    x0 = np.array([3.0, 3.0, 0.0, 0.0])
    walker = ObstacleSet([MovingObstacle(3.0, 5.5, -math.pi / 2, 0.0, -1.0)])
    safe = {}
    for name, cfg in (("comfort", MPCConfig(evade_speed=0.5, evade_accel=0.5, evade_yaw_rate=1.0,
                                            evade_reverse_speed=0.3)), ("base", MPCConfig())):
        m = NPFieldMPC(cfg, mpc.pot, FOLDED)
        m.safety.prepare(grid, x0[:2])
        U = np.zeros((10, 2))
        X = m.exec.rollout(x0, U)
        fb = m._fallback(x0, U, X, m.safety.check(X, walker), "unsafe_plan", 0.0, 0.0, walker)
        safe[name] = fb.verdict.safe
        if name == "base":
            assert fb.status.startswith("unsafe_plan:evade_") and fb.limits is not None
            assert abs(fb.u0[0]) > cfg.limits.a_max  # harder than the comfort limits allow
    assert safe == {"comfort": False, "base": True}, safe


def _evasion_cycles(mpc, cycles=14):
    """Statuses of control cycles 0.1 s apart from a standing start, a walker coming at
    the robot from the left at 1 m/s, 2.5 m away; the base executes each command exactly."""
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    x = np.array([3.0, 3.0, 0.0, 0.0])
    path = np.array([[3.0, 3.0], [7.5, 3.0]])
    mpc.reset()
    statuses = []
    for k in range(cycles):
        t = 0.1 * k
        walker = ObstacleSet([MovingObstacle(3.0, 5.5 - t, -math.pi / 2, 0.0, -1.0)])
        u, _, info = mpc.step(x, path, grid, walker, t=t)
        statuses.append(info["status"])
        lim = info["limits"] or mpc.cfg.limits  # u is (acceleration, yaw rate)
        x = mpc.exec.segment(x, u[0], u[1], 0.1, lim.v_min, lim.v_max)
    return statuses


def test_an_evasion_goes_on_rather_than_turning_back_into_the_walkers_way(mpc):
    statuses = _evasion_cycles(mpc, cycles=20)
    chosen = [k for k, s in enumerate(statuses) if ":evade_" in s]
    # Within evade_commit of an evasion's choice, a plan that checks safe again does not
    # end it (while the plans are unsafe it goes on as the fallbacks' shifted_previous).
    assert any(any(s.startswith("evading:") for s in statuses[k + 1:k + 11]) for k in chosen), statuses
    saved = mpc.cfg.evade_commit
    mpc.cfg.evade_commit = 0.0  # re-deciding every cycle: never "evading"
    try:
        assert not any(s.startswith("evading:") for s in _evasion_cycles(mpc, cycles=20)), statuses
    finally:
        mpc.cfg.evade_commit = saved
        mpc.reset()


def _unsafe_escape_cycles(mpc, hold, cycles=12):
    """Names of the executed plans, cycle by cycle, when a 1.36 m/s walker comes at the
    robot's side from 2.3 m away, too fast for any escape to check safe."""
    saved = mpc.cfg.evade_hold
    mpc.cfg.evade_hold = hold
    grid = GridMap(np.zeros((80, 100), np.int8), 0.1)
    x = np.array([5.62, 5.65, -2.40, 0.35])
    path = np.array([[5.62, 5.65], [2.0, 2.4]])
    vx, vy = 1.36 * math.cos(0.25), 1.36 * math.sin(0.25)
    mpc.reset()
    names = []
    try:
        for k in range(cycles):
            t = 0.1 * k
            walker = ObstacleSet([MovingObstacle(3.40 + vx * t, 5.08 + vy * t, 0.25, vx, vy)])
            u, _, info = mpc.step(x, path, grid, walker, t=t)
            names.append(info["status"])
            lim = info["limits"] or mpc.cfg.limits
            x = mpc.exec.segment(x, u[0], u[1], 0.1, lim.v_min, lim.v_max)
    finally:
        mpc.cfg.evade_hold = saved
        mpc.reset()
    return names


def test_an_escape_that_cannot_check_safe_goes_on_rather_than_being_picked_anew(mpc):
    held = _unsafe_escape_cycles(mpc, mpc.cfg.evade_hold)
    first = next(k for k, s in enumerate(held) if ":evade_" in s)
    assert all(s.startswith("unsafe_plan:") for s in held[first:]), held  # nothing checks safe
    assert [s.split(":")[-1] for s in held[first + 1:]].count("shifted_previous") >= 8, held
    # Re-deciding every cycle (hold 0): a fresh escape most cycles, a restarted plan each time.
    fresh = _unsafe_escape_cycles(mpc, 0.0)
    assert sum(":evade_" in s for s in fresh[first + 1:]) >= 5, fresh


def test_an_escape_braking_past_its_stages_stops_at_zero_instead_of_reversing(mpc):
    # At the end of an escape (the base's 2 m/s^2), 0.1 m/s forward: a full control period
    # of braking would send -0.1 m/s, and the next cycle +0.1 m/s, and so on.
    from npfield_ros1.mpc.fallbacks import ExecutedPlan
    from npfield_ros1.planners.base import RobotState
    from npfield_ros1.planners.local_common import velocity_command

    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    x0 = np.array([3.0, 3.0, 0.0, 0.1])
    mpc.reset()
    mpc.safety.prepare(grid, x0[:2])
    escape = ExecutedPlan(np.zeros((10, 2)), 0, 0.0, mpc.escape)  # past its stages: braking
    fb = mpc.fallbacks.choose(x0, np.zeros((10, 2)), mpc.exec.rollout(x0, np.zeros((10, 2))), None, "solver_failed",
                              1.0, 1.0, ObstacleSet(), escape, None, None)
    assert fb.status == "solver_failed:shifted_previous" and fb.u0[0] < 0
    cmd = velocity_command(RobotState(*x0[:3], v=0.1), fb.u0[0], fb.u0[1], 0.1, fb.limits)
    assert cmd.v < 0  # the acceleration alone would reverse
    assert fb.v_bounds == (0.0, 0.1)  # the speed sent stays between the current one and a stop


def test_a_track_lost_from_view_is_kept_clear_of_as_far_as_it_can_have_walked():
    grid = GridMap(np.zeros((60, 80), np.int8), 0.1)
    trusting = SafetyCheck(FOLDED, 0.5, 5, 0.0, 0.1, 2.5)
    wary = SafetyCheck(FOLDED, 0.5, 5, 0.0, 0.1, 2.5, unseen_growth=0.5)
    for chk in (trusting, wary):
        chk.prepare(grid, (3.0, 3.0))
    # A walker whose track coasts behind the stopped robot, crossing at 0.3 m/s, 1.28 m from
    # its rear (body 0.5 m behind the centre, the box 0.25 m across its path): unseen for
    # 1 s, it may be 0.5 m off its prediction now and 0.5 m farther each second of the plan.
    lost = MovingObstacle(0.97, 3.0, math.pi / 2, 0.0, 0.3, unseen=1.0)
    stopped = np.tile([3.0, 3.0, 0.0, 0.0], (11, 1))
    assert trusting.check(stopped, ObstacleSet([lost])).safe
    v = wary.check(stopped, ObstacleSet([lost]))
    # reach 0.5 (1 + t) meets the 1.28 m less the 0.1 m margin at t = 1.36 s: the 1.4 s sample
    assert not v.safe and v.first_obstacle == pytest.approx(1.4)
    assert v.clearance == pytest.approx(1.28)  # the track as predicted: no reach
    # The same walker measured now is trusted, and so is a person standing there, seen or
    # not; driving away at 0.5 m/s keeps pace with the reach.
    assert wary.check(stopped, ObstacleSet([replace(lost, unseen=0.0)])).safe
    assert wary.check(stopped, ObstacleSet([replace(lost, vy=0.0)])).safe
    away = stopped.copy()
    away[:, 0] += 0.5 * 0.5 * np.arange(11)
    assert wary.check(away, ObstacleSet([lost])).safe


def test_stopping_a_turn_next_to_a_wall_is_judged_with_the_base_turning_on(mpc):
    """The turning-wall case: the body turns in place at 1 rad/s, its lowest corner
    3.5 cm above a wall. Braking now checks safe if the turn stopped at once (3.5 cm >
    the 3 cm margin), but the base's yaw rate ramps down at 6 rad/s^2 and the heading goes
    on by 0.083 rad, bringing that corner to the wall: the controller's check, rolled out
    from the base's yaw rate, rejects it."""
    th = 0.3
    low = 0.5 * math.sin(th) + 0.33 * math.cos(th)  # the footprint's reach below its centre
    grid = _wall_below()
    x0 = np.array([3.0, 2.6 + low + 0.035, th, 0.0])
    mpc.safety.prepare(grid, x0[:2])
    Ub = mpc.exec.braking(x0)
    assert mpc.safety.check(mpc.exec.rollout(x0, Ub), ObstacleSet()).wall_clear
    assert not mpc.safety.check(mpc.exec.rollout(x0, Ub, w0=1.0), ObstacleSet()).wall_clear
    # The same stop from a turn that lifts the corner off the wall stays clear.
    assert mpc.safety.check(mpc.exec.rollout(x0, Ub, w0=-1.0), ObstacleSet()).wall_clear
