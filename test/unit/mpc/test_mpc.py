"""The neural-potential MPC: dynamics, closed-loop behaviour, fallbacks, safety check."""

import math

import numpy as np
import pytest

from npfield_ros1.geometry import MovingObstacle
from npfield_ros1.geometry.kinematics import exact_step, rk4_step
from npfield_ros1.maps import GridMap
from npfield_ros1.maps import crop_window
from npfield_ros1.mpc import ExecutedPlan, MPCConfig, NPFieldMPC, casadi_rk4
from npfield_ros1.mpc.walkers import as_planned
from npfield_ros1.planners import create_planner
from npfield_ros1.sim import run_episode

from helpers import FOLDED, REPO

MODEL = REPO / "models" / "dynamic_mlp.pt"


@pytest.fixture(scope="module")
def potential():
    from npfield_ros1.models.inference import NeuralPotential

    return NeuralPotential.load(MODEL, threads=2)


def test_casadi_dynamics_match_analytic_solution():
    f = casadi_rk4(0.5, 4)
    for s, u in [((0, 0, 0.2, 0.4), (0.0, 0.8)), ((1, -1, -2.0, 0.5), (0.0, -1.0)), ((0, 0, 0, 0.1), (0.3, 0.5))]:
        got = np.array(f(s, u)).ravel()
        np.testing.assert_allclose(got, rk4_step(s, u, 0.5, 4), atol=1e-12)
        np.testing.assert_allclose(got, exact_step(s, u, 0.5), atol=2e-6)


def test_crop_window_placement_and_outside_is_occupied():
    data = np.zeros((30, 40), np.int8)
    data[10, 10] = 100
    g = GridMap(data, 0.1, (1.0, 2.0))
    w = crop_window(g, (2.05, 3.05), 50, 0.1)
    np.testing.assert_allclose(w.origin, [1.0 + 10 * 0.1 - 2.5 + 0.0, 2.0 + 10 * 0.1 - 2.5])
    assert w.grid.shape == (50, 50)
    # map cell (10, 10) lands at window cell (10 - r0, 10 - c0) with r0 = c0 = 10 - 25
    assert w.grid[25, 25] == 100 and w.grid[0, 0] == 100 and w.grid[26, 26] == 0
    np.testing.assert_allclose(w.to_local([[2.05, 3.05, 0.3]]), [[2.55, 2.55, 0.3]], atol=1e-12)


def _episode(name, grid, start, goal, obstacles, **mpc):
    p = create_planner(name, {"mpc": mpc})
    return run_episode(p, grid, start, goal, obstacles, FOLDED, max_time=60)


def test_reaches_goal_in_free_space():
    grid = GridMap(np.zeros((60, 100), np.int8), 0.1)
    r = _episode("npfield_ros1/NPFieldDynamicMLP", grid, (1.0, 3.0, 0.0), (8.5, 3.5), [])
    assert r.success, r.message
    assert r.time < 30


def test_bends_around_static_wall():
    data = np.zeros((60, 70), np.int8)
    data[0:30, 33:37] = 100  # a wall up to y = 3.0 m between start and goal
    r = _episode("npfield_ros1/NPFieldDynamicMLP", GridMap(data, 0.1), (1.0, 1.0, 0.0), (6.0, 1.0), [])
    assert r.success, r.message
    assert r.min_clearance_static > 0
    assert r.trajectory[:, 2].max() > 3.0  # went over the wall's end


def test_keeps_clearance_with_crossing_obstacle():
    data = np.zeros((60, 80), np.int8)
    data[0, :] = data[-1, :] = 100
    # A walker crosses the corridor where the robot will be after ~8 s.
    walker = MovingObstacle(4.0, 3.0 - 0.3 * 8.0, math.pi / 2, 0.0, 0.3)
    r = _episode("npfield_ros1/NPFieldDynamicMLP", GridMap(data, 0.1), (1.0, 3.0, 0.0), (7.0, 3.0), [walker])
    assert r.success, r.message
    assert 0.0 < r.min_clearance_obstacles < 1.0  # kept clear of a walker that did come close


def test_head_on_walker_passed_on_one_kept_side():
    data = np.zeros((60, 80), np.int8)
    data[0, :] = data[-1, :] = 100
    walker = MovingObstacle(7.5, 3.0, math.pi, -0.3, 0.0)
    p = create_planner("npfield_ros1/NPFieldDynamicMLP", {})
    statuses = []
    inner = p.compute_velocity_commands

    def record(state, world):
        cmd, info = inner(state, world)
        statuses.append(info["status"])
        return cmd, info

    p.compute_velocity_commands = record
    r = run_episode(p, GridMap(data, 0.1), (1.0, 3.0, 0.0), (7.0, 3.0), [walker], FOLDED, max_time=60)
    assert r.success and r.min_clearance_obstacles > 0.0, r.message
    sides = {s.split("_")[-1] for s in statuses if "detour" in s}
    assert len(sides) == 1, sides  # the side chosen first is kept: no flip-flopping
    mpc_statuses = [s for s in statuses if not s.startswith("goal_")]  # the goal law drives the last half-metre
    assert mpc_statuses[-1] == "ok"  # released once the walker is behind


def test_detour_solves_are_left_out_when_the_cycle_budget_is_spent():
    # The head-on walker of the test above: with no budget the detour sides are solved;
    # with a budget already spent by the main solve they are left out, and the robot still
    # keeps clear of the walker (braking and the escapes remain).
    data = np.zeros((60, 80), np.int8)
    data[0, :] = data[-1, :] = 100
    walker = MovingObstacle(7.5, 3.0, math.pi, -0.3, 0.0)
    runs = {}
    for budget in (0.0, 1e-6):
        p = create_planner("npfield_ros1/NPFieldDynamicMLP", {"mpc": {"cycle_budget": budget}})
        infos = []
        inner = p.compute_velocity_commands

        def record(state, world, inner=inner, infos=infos):
            cmd, info = inner(state, world)
            infos.append(info)
            return cmd, info

        p.compute_velocity_commands = record
        r = run_episode(p, GridMap(data, 0.1), (1.0, 3.0, 0.0), (7.0, 3.0), [walker], FOLDED, max_time=60)
        runs[budget] = (r, infos)
    r, infos = runs[0.0]
    assert any("detour" in i.get("status", "") for i in infos)
    assert all(i.get("detours_skipped", 0) == 0 for i in infos)
    r, infos = runs[1e-6]
    assert not any("detour" in i.get("status", "") for i in infos)
    assert any(i.get("detours_skipped", 0) == 2 for i in infos)
    assert r.min_clearance_obstacles > 0.0, r.message


def test_forced_solver_failure_falls_back(potential):
    mpc = NPFieldMPC(MPCConfig(), potential, FOLDED)
    grid = GridMap(np.zeros((60, 100), np.int8), 0.1)
    path = [[1.0, 3.0], [9.0, 3.0]]
    u, X, info = mpc.step([1.0, 3.0, 0.0, 0.3], path, grid)
    assert info["ok"]
    mpc.sqp.qp_step = lambda *args: None  # a QP that fails from now on
    u, X, info = mpc.step([1.1, 3.0, 0.0, 0.3], path, grid)
    assert info["status"] in ("solver_failed:shifted_previous", "solver_failed:braking") and not info["ok"]
    assert np.all(np.isfinite(X)) and abs(u[0]) <= 0.5 + 1e-9
    mpc.reset()
    u, X, info = mpc.step([1.1, 3.0, 0.0, 0.3], path, grid)
    assert info["status"] == "solver_failed:braking" and u[0] < 0  # no previous plan: brake


def test_braking_rollout_stops_where_the_base_stops(potential):
    """Braking is rolled out at a_max with the stop inside a stage, and re-planning it one
    control cycle later predicts the same stopping point (a stop that never arrives, each
    cycle braking over a fresh stage while the base keeps creeping, hit a wall end)."""
    mpc = NPFieldMPC(MPCConfig(), potential, FOLDED)
    lim = mpc.cfg.limits
    x0 = np.array([1.0, 2.0, 0.3, 0.3])
    X = mpc.exec.rollout(x0, mpc.exec.braking(x0), n_plan=0)
    stop = 0.3 ** 2 / (2 * lim.a_max)
    np.testing.assert_allclose(np.hypot(*(X[-1, :2] - x0[:2])), stop, atol=1e-9)
    assert X[-1, 3] == 0.0 and (X[:, 3] >= 0).all()
    # Execute 0.1 s of it as the planner commands it (v + a dt), then brake again.
    s = rk4_step(x0, (-lim.a_max, 0.0), 0.1)
    X2 = mpc.exec.rollout(s, mpc.exec.braking(s), n_plan=0)
    np.testing.assert_allclose(X2[-1, :2], X[-1, :2], atol=1e-9)


def test_previous_plan_continued_from_the_clock(potential):
    """The continued plan 0.1 s on is the same motion as the plan made 0.1 s earlier."""
    mpc = NPFieldMPC(MPCConfig(), potential, FOLDED)
    U = np.column_stack([np.linspace(0.4, -0.4, 10), np.linspace(0.5, -0.5, 10)])
    x0 = np.array([1.0, 2.0, 0.3, 0.2])
    fine, w = [x0], [U[0, 1]]
    for _ in range(60):  # 0.1 s steps along the plan, as the base drives it (its yaw rate ramping)
        t = 0.1 * (len(fine) - 1)
        j = min(int(t / 0.5 + 1e-9), 9)
        s, w_next = mpc.exec.ramped(fine[-1], U[j, 0], w[-1], U[j, 1], 0.1, mpc.cfg.limits.v_min,
                                    mpc.cfg.limits.v_max)
        fine.append(s)
        w.append(w_next)
    fine = np.array(fine)
    X = mpc.exec.rollout(fine[1], U, shift=0.1, w0=w[1])  # re-checked one cycle later
    np.testing.assert_allclose(X[:10, :2], fine[1::5][:10, :2], atol=1e-6)  # X[10] brakes: past the plan
    assert (fine[:, 3] >= mpc.cfg.limits.v_min - 1e-12).all()  # the speed saturates at v_min
    mpc.plan = ExecutedPlan(U, 10, 3.0)
    assert mpc._plan_shift(3.1) == pytest.approx(0.1)
    np.testing.assert_allclose(mpc._warm_start(0.1)[0], 0.8 * U[0] + 0.2 * U[1])


def test_safety_check_rejects_plan_through_wall(potential):
    data = np.zeros((60, 100), np.int8)
    data[:, 40:44] = 100  # a wall across the whole map
    grid = GridMap(data, 0.1)
    # Ignore the potential so that the optimiser happily tracks a path through the wall.
    mpc = NPFieldMPC(MPCConfig(w_obstacle=0.0, speed=0.5), potential, FOLDED)
    solves = []
    solve = mpc.sqp.solve
    mpc.sqp.solve = lambda *a, **k: solves.append(solve(*a, **k)) or solves[-1]
    u, X, info = mpc.step([2.8, 3.0, 0.0, 0.5], [[2.8, 3.0], [9.0, 3.0]], grid)
    assert info["status"].startswith("unsafe_plan:") and not info["ok"]
    # info describes the executed plan, not the optimised one through the wall.
    ctx, window, _ = mpc.last_view
    local = window.to_local(X[1:, :3])
    np.testing.assert_allclose(info["potential"], ctx.stage_potential(local)[0], atol=1e-6)
    X_opt, vals_opt = solves[0].X, solves[0].potential
    assert np.abs(X_opt - X).max() > 0.1 and np.abs(np.asarray(info["potential"]) - vals_opt).max() > 1e-3
    # What is executed instead keeps clear of the cells' squares (the simulator's rule).
    from npfield_ros1.geometry import transform_points
    from npfield_ros1.potential import StaticContact

    d = StaticContact(grid, reach=0.2).distances(np.stack([transform_points(FOLDED, p) for p in X[:, :3]]))
    assert (d >= mpc.cfg.wall_margin - 1e-9).all()


def test_bad_mpc_input(potential):
    from npfield_ros1.config import ConfigError
    from npfield_ros1.mpc import MPCError

    mpc = NPFieldMPC(MPCConfig(), potential, FOLDED)
    grid = GridMap(np.zeros((20, 20), np.int8), 0.1)
    with pytest.raises(MPCError, match="finite"):
        mpc.step([0.0, float("nan"), 0.0, 0.0], [[0, 0], [1, 1]], grid)
    with pytest.raises(MPCError, match="horizon"):
        NPFieldMPC(MPCConfig(horizon=8), potential, FOLDED)
    with pytest.raises(ConfigError, match="mode"):
        MPCConfig(mode="fast")
    with pytest.raises(ConfigError, match="qp_solver"):
        MPCConfig(qp_solver="no_such_solver")


def test_walker_term_keeps_the_plan_out_of_a_predicted_walker_whatever_the_model_says(potential):
    """With the network's potential off, the SQP's walker term alone keeps the optimised
    plan out of the disc of a walker standing beside the path (the model may under-predict
    a fast walker; the constant-velocity prediction does not)."""
    from npfield_ros1.geometry import ObstacleSet

    grid = GridMap(np.zeros((60, 120), np.int8), 0.1)
    walker = ObstacleSet([MovingObstacle(3.2, 3.4, 0.0, 0.0, 0.0)])  # 0.4 m beside the path
    inside = {}
    for w in (0.0, 10.0):
        mpc = NPFieldMPC(MPCConfig(w_obstacle=0.0, w_walker=w, mode="converged", people_speed=0.4), potential, FOLDED)
        solved = []
        solve = mpc.sqp.solve
        mpc.sqp.solve = lambda *a, **k: solved.append(solve(*a, **k)) or solved[-1]
        mpc.step([1.0, 3.0, 0.0, 0.4], [[1.0, 3.0], [11.0, 3.0]], grid, walker)
        X = solved[0].X
        discs = (walker.predicted_poses(0.5 * np.arange(1, 11))[..., :2], np.array([0.9]))  # the default disc
        inside[w] = float(mpc.sqp.walker_penetration(X, discs)[0].sum())
    assert inside[0.0] > 0.5 and inside[10.0] < 0.5 * inside[0.0], inside  # the term at least halves it


def test_slow_tracks_are_planned_standing_and_walkers_keep_their_velocity(potential):
    """A standing person's tracked velocity is noise: extrapolated over the horizon it
    would sweep their box across a passage beside them. Below still_speed a track stands;
    a walker keeps its velocity."""
    from npfield_ros1.geometry import ObstacleSet

    mpc = NPFieldMPC(MPCConfig(), potential, FOLDED)
    noisy = MovingObstacle(3.0, 4.0, 0.0, 0.06, -0.1, id=1)  # 0.12 m/s towards the path
    walking = MovingObstacle(6.0, 4.0, 0.0, 0.0, -0.3, id=2)
    planned = as_planned(mpc.cfg, ObstacleSet([noisy, walking])).obstacles
    assert (planned[0].vx, planned[0].vy) == (0.0, 0.0) and (planned[0].x, planned[0].y) == (3.0, 4.0)
    assert (planned[1].vx, planned[1].vy) == (0.0, -0.3)
    assert as_planned(mpc.cfg, ObstacleSet([walking])).obstacles[0] is walking


def _corridor():
    """A 1.4 m corridor along x (walls y < 0.1 and y > 1.5), 12 m long: room for the 1.2 m
    diagonal of the body to turn in place, not to drive round a sharp turn."""
    data = np.zeros((16, 120), np.int8)
    data[0, :] = data[15, :] = 100
    return GridMap(data, 0.1)


def test_stopped_across_a_corridor_turns_onto_the_path_and_drives_on():
    """Stopped at 0.45 rad to the corridor with the front-right corner 0.1 m from the wall
    (where a turn at a gap leaves the body): every plan that drives forward while turning
    grazes the wall. The fallback turns in place onto the path, then the plan drives on;
    without it (and without the path-following fallback and the back-off, which get it
    out too) the robot stays stopped."""
    grid = _corridor()
    start, goal = (7.0, 0.75, math.pi + 0.45), (4.0, 0.8)
    moved = {}
    for name, mpc, seconds in (("align", {"follow_lookahead": 0.0}, 14.0),
                               ("neither", {"align_angle": 0.0, "follow_lookahead": 0.0, "back_off_distance": 0.0}, 8.0),
                               ("default", {}, 14.0)):
        p = create_planner("npfield_ros1/NPFieldDynamicMLP", {"mpc": mpc})
        r = run_episode(p, grid, start, goal, [], FOLDED, max_time=seconds)
        assert not r.collided, r.message
        moved[name] = start[0] - r.trajectory[-1, 1]
    assert moved["align"] > 2.7 and moved["neither"] < 1.0 and moved["default"] > 2.7, moved
