"""Minimum-snap trajectories (Mellinger and Kumar 2011) through the condensed waypoints.

Optimality is checked from first principles: the rest-to-rest single segment
has the closed form x = L (35 s⁴ − 84 s⁵ + 70 s⁶ − 20 s⁷) (8 boundary
conditions, Euler-Lagrange x⁽⁸⁾ = 0), a multi-segment case is solved again by
an independent numpy KKT system in local (not normalised) time, and the
optimum's derivatives 5 and 6 are continuous although only 1..4 are imposed.
"""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from quad_drake.config import ConfigError
from quad_drake.mission import compute_metrics, plan_mission
from quad_drake.planning import plan_path
from quad_drake.planning.world import Bounds, Tree, World
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import add_tracking_loop, simulate, with_hold
from quad_drake.trajectory import (
    MinSnapClearanceError,
    MinSnapConfig,
    plan_min_snap_trajectory,
    solve_min_snap,
)
from quad_drake.trajectory.min_snap import trajectory_clearance

DT_DENSE = 1e-3  # s, the tests' own sampling of the trajectories


def _jumps(pp, n):
    """max |left - right| of the n-th derivative at every interior break."""
    d = pp.derivative(n) if n else pp
    out = []
    for i in range(1, pp.get_number_of_segments()):
        left = [
            d.getPolynomial(i - 1, r, 0).EvaluateUnivariate(pp.duration(i - 1)) for r in range(3)
        ]
        right = [d.getPolynomial(i, r, 0).EvaluateUnivariate(0.0) for r in range(3)]
        out.append(np.max(np.abs(np.subtract(left, right))))
    return np.array(out)


def _dense(pp, n=0, dt=DT_DENSE):
    t = np.arange(pp.start_time(), pp.end_time(), dt)
    t = np.append(t, pp.end_time())
    return t, (pp.derivative(n) if n else pp).vector_values(t)


# ---- the QP from first principles -------------------------------------------------


def test_single_rest_to_rest_segment_is_the_closed_form_degree_7_polynomial():
    w0, w1, tf = np.array([1.0, -2.0, 0.5]), np.array([4.0, 2.0, -1.5]), 2.5
    # Degree 9 leaves the QP two free coefficients per axis; the optimum must not use them.
    sol = solve_min_snap([w0, w1], [tf], degree=9)
    dw = w1 - w0
    shape = np.array([0, 0, 0, 0, 35, -84, 70, -20, 0, 0], dtype=float)
    expected = w0[:, None] * np.eye(10)[0][None] + dw[:, None] * shape[None]
    np.testing.assert_allclose(
        sol.coefficients[0],
        expected,
        atol=1e-8,
        err_msg="rest-to-rest min snap is L(35s^4-84s^5+70s^6-20s^7)",
    )
    # ∫ (x'''')² dt = |Δw|² T^-7 ∫_0^1 (p'''')² ds, integrated here with numpy.
    p4 = np.polynomial.Polynomial(shape).deriv(4)
    integral = (p4 * p4).integ()(1.0) - (p4 * p4).integ()(0.0)
    assert sol.cost == pytest.approx(dw @ dw * integral / tf**7, rel=1e-8)
    assert sol.solver == "Clarabel"


def _independent_kkt(waypoints, durations, degree=7):
    """Min-snap through waypoints in local time τ (monomials τ^k), by numpy KKT."""
    m, nc = len(durations), degree + 1

    def deriv_row(n, tau):
        row = np.zeros(nc)
        for j in range(n, nc):
            row[j] = math.factorial(j) / math.factorial(j - n) * tau ** (j - n)
        return row

    nodes, weights = np.polynomial.legendre.leggauss(8)
    q = np.zeros((m * nc, m * nc))
    for i, tf in enumerate(durations):
        tau = 0.5 * tf * (nodes + 1.0)
        rows = np.array([deriv_row(4, t) for t in tau])  # (8, nc)
        block = rows.T @ (rows * (0.5 * tf * weights)[:, None])
        q[i * nc : (i + 1) * nc, i * nc : (i + 1) * nc] = block
    solutions = []
    for axis in range(3):
        a, b = [], []
        for i, tf in enumerate(durations):
            for tau, w in ((0.0, waypoints[i, axis]), (tf, waypoints[i + 1, axis])):
                r = np.zeros(m * nc)
                r[i * nc : (i + 1) * nc] = deriv_row(0, tau)
                a.append(r), b.append(w)
        for n in (1, 2, 3):
            for i, tau in ((0, 0.0), (m - 1, durations[-1])):
                r = np.zeros(m * nc)
                r[i * nc : (i + 1) * nc] = deriv_row(n, tau)
                a.append(r), b.append(0.0)
        for i in range(m - 1):
            for n in (1, 2, 3, 4):
                r = np.zeros(m * nc)
                r[i * nc : (i + 1) * nc] = deriv_row(n, durations[i])
                r[(i + 1) * nc : (i + 2) * nc] = -deriv_row(n, 0.0)
                a.append(r), b.append(0.0)
        a, b = np.array(a), np.array(b)
        kkt = np.block([[2 * q, a.T], [a, np.zeros((len(a), len(a)))]])
        x = np.linalg.solve(kkt, np.concatenate([np.zeros(m * nc), b]))[: m * nc]
        solutions.append(x.reshape(m, nc))
    return np.stack(solutions, axis=1)  # (m, 3, nc) local-time coefficients


def test_multi_segment_optimum_matches_an_independent_kkt_solve_and_is_c6():
    rng = np.random.default_rng(11)
    waypoints = np.cumsum(rng.uniform(-2.0, 2.0, size=(5, 3)), axis=0)
    durations = rng.uniform(0.8, 2.5, size=4)
    sol = solve_min_snap(waypoints, durations)
    ref = _independent_kkt(waypoints, durations)
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    for i, tf in enumerate(durations):
        tau = np.linspace(0.0, tf, 50)
        mine = sol.position.vector_values(starts[i] + tau)
        theirs = np.stack(
            [np.polynomial.polynomial.polyval(tau, ref[i, axis]) for axis in range(3)]
        )
        np.testing.assert_allclose(
            mine, theirs, atol=1e-8, err_msg=f"segment {i} differs from the numpy KKT optimum"
        )
    # Euler-Lagrange: the optimum is C^6 although only C^4 is imposed.
    for n in (5, 6):
        assert np.max(_jumps(sol.position, n)) < 1e-6, f"derivative {n} jumps: not optimal"


def test_osqp_is_selectable_and_reaches_the_same_optimum_less_tightly():
    rng = np.random.default_rng(3)
    waypoints = np.cumsum(rng.uniform(-2.0, 2.0, size=(4, 3)), axis=0)
    durations = np.array([1.0, 2.0, 1.5])
    a = solve_min_snap(waypoints, durations, solver="clarabel")
    b = solve_min_snap(waypoints, durations, solver="osqp")
    assert b.solver == "OSQP"
    t = np.linspace(0, durations.sum(), 200)
    np.testing.assert_allclose(b.position.vector_values(t), a.position.vector_values(t), atol=1e-5)


# ---- the paper forest ------------------------------------------------------------


@pytest.fixture(scope="module")
def forest():
    scenario = load_scenario(bundled_scenario_path())
    plan = plan_path(scenario)
    traj = plan_min_snap_trajectory(
        plan,
        scenario.world,
        average_speed=scenario.trajectory.average_speed,
        max_acceleration=scenario.trajectory.max_acceleration,
    )
    return scenario, plan, traj


def test_continuity_through_snap_and_rest_at_both_ends(forest):
    _, plan, traj = forest
    pp = traj.position
    assert pp.get_number_of_segments() == len(traj.waypoints) - 1 >= 2
    for n in range(5):
        jumps = _jumps(pp, n)
        assert np.max(jumps) <= 1e-9, f"derivative {n} jumps by {np.max(jumps):.3g} at a waypoint"
    for n in (1, 2, 3):
        d = pp.derivative(n)
        for t in (pp.start_time(), pp.end_time()):
            value = np.max(np.abs(d.value(t)))
            assert value <= 1e-9, f"derivative {n} at t = {t} is {value:.3g}, not at rest"
    np.testing.assert_allclose(pp.vector_values(traj.breaks).T, traj.waypoints, atol=1e-9)
    np.testing.assert_allclose(
        traj.breaks,
        [pp.start_time()] + [pp.end_time(i) for i in range(pp.get_number_of_segments())],
        atol=1e-12,
    )
    # The planner's waypoints are all flown through, in order.
    rows = [int(np.argmin(np.linalg.norm(traj.waypoints - w, axis=1))) for w in plan.waypoints]
    assert rows == sorted(rows) and np.allclose(traj.waypoints[rows], plan.waypoints)


def test_limits_hold_on_a_dense_sampling(forest):
    scenario, _, traj = forest
    _, acc = _dense(traj.position, 2)
    _, vel = _dense(traj.position, 1)
    a_max = scenario.trajectory.max_acceleration
    peak_a = np.max(np.linalg.norm(acc, axis=0))
    peak_v = np.max(np.linalg.norm(vel, axis=0))
    assert peak_a <= a_max * (1 + 1e-9), f"peak |a| {peak_a} > {a_max} m/s^2"
    assert peak_v <= 15 / 8 * scenario.trajectory.average_speed * (1 + 1e-9)
    # The exact peaks the planner reports bound the samples and nearly equal them.
    assert peak_a <= traj.peak_acceleration * (1 + 1e-9) and peak_a > 0.999 * traj.peak_acceleration
    assert peak_v <= traj.peak_speed * (1 + 1e-9)
    # Uniform scaling stopped at the binding limit: one of the two is reached.
    assert max(traj.peak_acceleration / a_max, traj.peak_speed / traj.speed_limit) > 1 - 1e-6


def test_clearance_is_checked_and_confirmed_by_an_independent_dense_check(forest):
    scenario, plan, traj = forest
    assert traj.inflation == plan.inflation
    assert traj.clearance >= traj.inflation
    t, p = _dense(traj.position)
    _, v = _dense(traj.position, 1)
    # Between samples dt apart a point is within (|v|max + a_max dt/2) dt/2 of one.
    v_bound = np.max(np.linalg.norm(v, axis=0)) + scenario.trajectory.max_acceleration * DT_DENSE
    sdf = scenario.world.point_clearance(p.T)
    dense = float(np.min(sdf)) - v_bound * DT_DENSE / 2
    assert dense >= plan.inflation, f"dense clearance bound {dense:.4f} m < inflation"
    # The planner's bound is a lower bound: it cannot exceed the sampled clearance.
    assert traj.clearance <= float(np.min(sdf)) + 1e-12


def test_faster_than_the_quintics_and_summary_is_json(forest):
    scenario, _, traj = forest
    _, quintic = plan_mission(scenario)
    assert traj.total_duration < quintic.total_duration, (
        f"min snap {traj.total_duration:.2f} s is not faster than the quintics "
        f"{quintic.total_duration:.2f} s"
    )
    summary = json.loads(json.dumps(traj.to_dict()))
    assert summary["total_duration_s"] == pytest.approx(traj.total_duration)
    assert summary["solver"] == "Clarabel"
    assert summary["inserted_waypoints"] == traj.inserted_waypoints
    assert summary["clearance_m"] >= summary["inflation_m"]


def _fly(scenario, position):
    reference = with_hold(position, 2.0)
    builder = DiagramBuilder()
    loop = add_tracking_loop(
        builder,
        trajectory=reference,
        yaw=scenario.yaw,
        params=scenario.vehicle,
        gains=scenario.controller,
        backend="fused",
    )
    diagram = builder.Build()
    x0 = np.zeros(12)
    x0[:3] = scenario.start
    x0[5] = scenario.yaw
    return simulate(
        diagram, loop, duration=reference.end_time(), initial_state=x0, config=scenario.simulator
    )


@pytest.mark.slow
def test_flight_on_the_paper_forest_has_no_collision(forest):
    scenario, plan, traj = forest
    logs, stats = _fly(scenario, traj.position)
    metrics = compute_metrics(scenario, plan, traj, logs, stats)
    assert not metrics["collision"] and metrics["min_clearance_m"] > 0, metrics["min_clearance_m"]
    centre = scenario.world.path_clearance(logs.state[:3].T).clearance
    print(
        f"\nmin snap {traj.total_duration:.3f} s, flown centre clearance {centre:.4f} m "
        f"(inflation {plan.inflation:.3f} m), "
        f"vehicle clearance {metrics['min_clearance_m']:.4f} m, "
        f"max error {metrics['max_position_error_m']:.3e} m, "
        f"rms {metrics['rms_position_error_m']:.3e} m, "
        f"final {metrics['final_position_error_m']:.3e} m, steps {stats['steps']}"
    )
    assert metrics["final_position_error_m"] < 0.01
    # The flatness feed-forward needs jerk and snap: continuous here, while the
    # quintics' jerk jumps at every waypoint, so min snap is tracked more closely.
    _, quintic = plan_mission(scenario)
    q_logs, _ = _fly(scenario, quintic.position)
    q_error = float(q_logs.position_error.max())
    print(f"quintic {quintic.total_duration:.3f} s, max error {q_error:.3e} m")
    assert metrics["max_position_error_m"] < 1e-3
    assert metrics["max_position_error_m"] < 0.1 * q_error


def test_corner_cutting_adds_chord_midpoints_or_fails_loudly(forest):
    scenario, plan, _ = forest
    # Durations proportional to length cut a corner on the paper forest.
    traj = plan_min_snap_trajectory(
        plan,
        scenario.world,
        average_speed=3.0,
        max_acceleration=1.0,
        time_allocation="proportional",
    )
    assert traj.inserted_waypoints > 0
    assert len(traj.waypoints) == len(plan.waypoints) + traj.inserted_waypoints
    assert traj.clearance >= plan.inflation
    for w in traj.waypoints:  # every inserted point lies on the condensed path
        d = min(
            np.linalg.norm(np.cross(b - a, w - a)) / np.linalg.norm(b - a)
            for a, b in zip(plan.waypoints[:-1], plan.waypoints[1:])
        )
        assert d < 1e-9
    with pytest.raises(MinSnapClearanceError, match="inflation"):
        plan_min_snap_trajectory(
            plan,
            scenario.world,
            average_speed=3.0,
            max_acceleration=1.0,
            time_allocation="proportional",
            max_inserted_waypoints=0,
        )
    # The cut is real: uniform time scaling keeps the geometric path, so the
    # unscaled QP through the planner's waypoints shows it on a dense sampling.
    lengths = np.linalg.norm(np.diff(plan.waypoints, axis=0), axis=1)
    _, p = _dense(solve_min_snap(plan.waypoints, lengths / 3.0).position)
    assert np.min(scenario.world.point_clearance(p.T)) < plan.inflation


def test_a_trajectory_leaving_the_map_box_is_split_until_inside():
    # A U-turn in an empty world: min snap overshoots the corners, and the map
    # box is 1 m beyond them in x and y.
    waypoints = np.array([[0.0, 0.0, 1.0], [5.0, 0.0, 1.0], [5.0, 5.0, 1.0], [0.0, 5.0, 1.0]])
    world = World(bounds=Bounds(min=[-1.0, -1.0, 0.0], max=[6.0, 6.0, 3.0]))
    plan = SimpleNamespace(waypoints=waypoints, inflation=0.5)
    lengths = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    _, p = _dense(solve_min_snap(waypoints, lengths).position)
    lo, hi = np.array(world.bounds.min), np.array(world.bounds.max)
    assert np.any(p.T < lo) or np.any(p.T > hi), "the test needs a first solve that leaves"
    traj = plan_min_snap_trajectory(
        plan, world, average_speed=2.0, max_acceleration=1.0, time_allocation="proportional"
    )
    assert traj.inserted_waypoints > 0 and traj.bounds_excess <= 1e-9
    _, p = _dense(traj.position)
    assert np.all(p.T >= lo - 1e-9) and np.all(p.T <= hi + 1e-9)
    assert (
        math.isinf(traj.clearance)
        and json.loads(json.dumps(traj.to_dict(), allow_nan=False))["clearance_m"] is None
    )
    with pytest.raises(MinSnapClearanceError, match="leaves the map bounds"):
        plan_min_snap_trajectory(
            plan,
            world,
            average_speed=2.0,
            max_acceleration=1.0,
            time_allocation="proportional",
            max_inserted_waypoints=0,
        )


@pytest.mark.parametrize(
    "field, value",
    [
        ("average_speed", 0.0),
        ("max_acceleration", -1.0),
        ("degree", 6),
        ("solver", "gurobi"),
        ("time_allocation", "fast"),
        ("clearance_period", 0.0),
        ("max_inserted_waypoints", -1),
        ("allocation_evaluations", 1.5),
    ],
)
def test_config_errors_name_the_field(field, value):
    with pytest.raises(ConfigError, match=f"min_snap.{field} = "):
        MinSnapConfig(**{field: value}).validate()


def test_clearance_bound_is_below_the_true_clearance_even_at_coarse_sampling():
    # An arch (0,0) -> (2,2) -> (4,0): its first segment bulges 0.39 m to the
    # upper left of its chord at t = 1.47 s, near (0.92, 1.47). A trunk 0.5 m
    # beyond the bulge is nearer the curve than any chord between coarse
    # samples, so only the a_pk dt^2 / 8 allowance keeps the bound below the truth.
    waypoints = np.array([[0.0, 0.0, 1.0], [2.0, 2.0, 1.0], [4.0, 0.0, 1.0]])
    sol = solve_min_snap(waypoints, [2.0, 2.0])
    bulge = sol.position.value(1.468).ravel()
    centre = bulge[:2] + 0.8 * np.array([-1.0, 1.0]) / math.sqrt(2.0)
    world = World(
        bounds=Bounds(min=[-1.0, -1.0, 0.0], max=[5.0, 5.0, 3.0]),
        trees=[Tree(x=float(centre[0]), y=float(centre[1]), radius=0.3, height=5.0)],
    )
    _, p = _dense(sol.position, dt=1e-4)
    truth = float(np.min(world.point_clearance(p.T)))
    _, v = _dense(sol.position, 1, dt=1e-4)
    v_max = np.max(np.linalg.norm(v, axis=0))
    for period in (0.01, 0.3, 1.0, 2.0):
        bound, nearest = trajectory_clearance(sol.coefficients, sol.durations, world, period=period)
        assert np.min(bound) <= truth + 1e-9, f"period {period}: bound above the truth"
        assert np.min(bound) >= truth - v_max * period / 2, f"period {period}: bound too loose"
        assert nearest == ["trees[0]", "trees[0]"]
