"""Quintic rest-to-rest segments and the paper's 80 % speed-reduction loop.

Checked against equations.md §4 and the closed forms
r = r_i + Δr (10 s³ − 15 s⁴ + 6 s⁵), a_pk = (10/√3) L / t_f².
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink

from quad_drake.config import ConfigError
from quad_drake.trajectory import (
    PEAK_ACCELERATION_FACTOR,
    TrajectoryConfig,
    plan_quintic_trajectory,
    quintic_segment_timing,
)

WAYPOINTS = np.array(
    [[0.0, 0.0, 0.0], [15.2, 6.2, 6.8], [26.4, 8.6, 7.6], [26.4, 10.2, 7.6], [25.0, 18.0, 10.0]]
)


def test_equations_md_section_4_numbers():
    t = quintic_segment_timing(32.39, average_speed=3.0, max_acceleration=1.0)
    assert t.reductions == 2, "L = 32.39 m, V0 = 3, a_max = 1: 2 reductions"
    assert t.average_speed == pytest.approx(1.92, abs=1e-12)
    assert t.duration == pytest.approx(16.87, abs=0.005)
    assert t.peak_acceleration == pytest.approx(0.657, abs=0.0005)
    t = quintic_segment_timing(32.39, average_speed=5.0, max_acceleration=0.5)
    assert t.reductions == 5 and t.average_speed == pytest.approx(1.638, abs=0.0005)
    assert t.duration == pytest.approx(19.77, abs=0.005)
    # (0,0,0) -> (25,18,10) in 20 s: a_pk = 0.4675 m/s^2, v_pk = 3.036 m/s.
    L = math.sqrt(25**2 + 18**2 + 10**2)
    assert PEAK_ACCELERATION_FACTOR * L / 20.0**2 == pytest.approx(0.4675, abs=5e-5)


def test_reduction_count_matches_the_closed_form():
    rng = np.random.default_rng(0)
    for _ in range(200):
        L = rng.uniform(0.5, 60.0)
        v0 = rng.uniform(0.2, 8.0)
        a_max = rng.uniform(0.1, 5.0)
        t = quintic_segment_timing(L, average_speed=v0, max_acceleration=a_max)
        a0 = PEAK_ACCELERATION_FACTOR * v0**2 / L
        k = max(0, math.ceil(math.log(a0 / a_max) / (2 * math.log(1.25))))
        # Exactly-on-the-boundary cases may differ by rounding; the random draw avoids them.
        assert t.reductions == k, f"L={L}, V0={v0}, a_max={a_max}: {t.reductions} != {k}"
        assert t.average_speed == pytest.approx(v0 * 0.8**k, rel=1e-12)
        assert t.peak_acceleration <= a_max
        if k:
            faster = v0 * 0.8 ** (k - 1)
            assert PEAK_ACCELERATION_FACTOR * faster**2 / L > a_max, (
                "the loop stopped later than needed"
            )


@pytest.fixture(scope="module")
def traj():
    return plan_quintic_trajectory(WAYPOINTS, average_speed=3.0, max_acceleration=1.0)


def test_positions_velocities_accelerations_at_waypoints(traj):
    pos, vel, acc = traj.position, traj.position.derivative(1), traj.position.derivative(2)
    assert pos.rows() == 3 and pos.cols() == 1
    assert pos.get_number_of_segments() == len(WAYPOINTS) - 1
    np.testing.assert_allclose(traj.breaks, pos.get_segment_times(), atol=0)
    for k, t in enumerate(traj.breaks):
        np.testing.assert_allclose(
            pos.value(t).ravel(), WAYPOINTS[k], atol=1e-12, err_msg=f"position at waypoint {k}"
        )
        for side in (t - 1e-12, t, t + 1e-12):
            side = min(max(side, traj.breaks[0]), traj.breaks[-1])
            np.testing.assert_allclose(
                vel.value(side).ravel(), 0.0, atol=1e-9, err_msg=f"velocity at waypoint {k}"
            )
            np.testing.assert_allclose(
                acc.value(side).ravel(), 0.0, atol=1e-9, err_msg=f"acceleration at waypoint {k}"
            )
    assert traj.total_duration == pytest.approx(sum(traj.segment_durations))


def test_samples_lie_on_the_straight_segments_and_follow_the_quintic(traj):
    pos = traj.position
    for k in range(len(WAYPOINTS) - 1):
        a, b = WAYPOINTS[k], WAYPOINTS[k + 1]
        t0, tf = traj.breaks[k], traj.segment_durations[k]
        for s in np.linspace(0, 1, 101):
            p = pos.value(t0 + s * tf).ravel()
            u = (b - a) / np.linalg.norm(b - a)
            off_line = np.linalg.norm((p - a) - np.dot(p - a, u) * u)
            assert off_line < 1e-9, f"segment {k}, s={s}: {off_line} m off the line"
            expected = a + (b - a) * (10 * s**3 - 15 * s**4 + 6 * s**5)
            np.testing.assert_allclose(p, expected, atol=1e-10)


def test_peak_acceleration_and_the_reduction_loop(traj):
    acc = traj.position.derivative(2)
    for k, seg in enumerate(traj.segments):
        t = np.linspace(traj.breaks[k], traj.breaks[k + 1], 4001)
        sampled = max(np.linalg.norm(acc.value(x).ravel()) for x in t)
        assert sampled <= 1.0 + 1e-12, f"segment {k}: peak |a| {sampled} > a_max"
        assert sampled == pytest.approx(seg.peak_acceleration, rel=1e-5)
        first_guess = PEAK_ACCELERATION_FACTOR * 3.0**2 / seg.length
        assert first_guess > 1.0, "every segment here is too fast at 3 m/s"
        assert seg.reductions >= 1, f"segment {k}: the 80 % loop did not run"
        assert seg.average_speed == pytest.approx(3.0 * 0.8**seg.reductions)
        assert seg.duration == pytest.approx(seg.length / seg.average_speed)
    np.testing.assert_array_equal(traj.segment_reductions, [s.reductions for s in traj.segments])


def test_jerk_and_snap_are_exact_polynomial_derivatives(traj):
    jerk, snap = traj.position.derivative(3), traj.position.derivative(4)
    for k, seg in enumerate(traj.segments):
        dr = WAYPOINTS[k + 1] - WAYPOINTS[k]
        tf = seg.duration
        start = traj.breaks[k]
        # r''' = Δr/tf³ (60 − 360 s + 360 s²), r'''' = Δr/tf⁴ (−360 + 720 s).
        for s in (0.0, 0.25, 0.5, 0.9):
            t = start + s * tf if s > 0 else start
            np.testing.assert_allclose(
                jerk.value(t).ravel(), dr / tf**3 * (60 - 360 * s + 360 * s**2), atol=1e-9
            )
            np.testing.assert_allclose(
                snap.value(t).ravel(), dr / tf**4 * (-360 + 720 * s), atol=1e-9
            )


def test_trajectory_source_outputs_position_velocity_acceleration(traj):
    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(traj.position, output_derivative_order=2))
    log = builder.AddSystem(VectorLogSink(9, publish_period=0.5))
    builder.Connect(source.get_output_port(), log.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(traj.total_duration)
    data = log.FindLog(sim.get_context()).data()
    times = log.FindLog(sim.get_context()).sample_times()
    assert data.shape[0] == 9
    for i in range(0, len(times), 7):
        t = times[i]
        expected = np.concatenate(
            [
                traj.position.value(t).ravel(),
                traj.position.derivative(1).value(t).ravel(),
                traj.position.derivative(2).value(t).ravel(),
            ]
        )
        np.testing.assert_allclose(data[:, i], expected, atol=1e-12)


def test_start_time_shifts_the_breaks():
    tr = plan_quintic_trajectory(
        WAYPOINTS[:2], average_speed=1.0, max_acceleration=2.0, start_time=5.0
    )
    assert tr.breaks[0] == 5.0 and tr.position.start_time() == 5.0
    assert tr.segments[0].reductions == 0, "1 m/s over 17.8 m is slow enough"
    np.testing.assert_allclose(tr.position.value(5.0).ravel(), WAYPOINTS[0])


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(average_speed=0.0), r"average_speed = 0.0: must be > 0"),
        (dict(average_speed=-1.0), r"average_speed = -1.0: must be > 0"),
        (dict(max_acceleration=0.0), r"max_acceleration = 0.0: must be > 0"),
        (dict(speed_reduction=1.0), r"speed_reduction = 1.0: must be in \(0, 1\)"),
        (dict(speed_reduction=0.0), r"speed_reduction = 0.0: must be > 0"),
        (
            dict(waypoints=[[0, 0, 0], [1, 1, 1], [1, 1, 1]]),
            r"waypoints\[1\] and waypoints\[2\] coincide",
        ),
        (dict(waypoints=[[0, 0, 0]]), r"K >= 2"),
        (dict(waypoints=[[0, 0], [1, 1]]), r"\(K, 3\)"),
        (dict(waypoints=[[0, 0, 0], [1, float("nan"), 1]]), r"finite"),
    ],
)
def test_bad_input_is_named(kw, message):
    args = dict(waypoints=WAYPOINTS, average_speed=2.0, max_acceleration=1.0)
    args.update(kw)
    waypoints = args.pop("waypoints")
    with pytest.raises(ValueError, match=message):
        plan_quintic_trajectory(waypoints, **args)


def test_trajectory_config_validates():
    assert TrajectoryConfig().validate().speed_reduction == 0.8
    with pytest.raises(ConfigError, match=r"trajectory.max_acceleration"):
        TrajectoryConfig(max_acceleration=-2.0).validate()
