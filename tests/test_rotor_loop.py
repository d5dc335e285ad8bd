"""The rotor-speed loop (docs/equations.md §14): backstepping through the motors' lag.

Checked from first principles: the reference's Taylor shift against Drake's own
polynomial evaluation; the loop's derivative of the law against the law's change along
a simulated flight; the hover poles against the ideal-rotor poles plus -k_w; and the
targets of the motor-aware controller (OS4's 0.1196 s lag: the paper mission within 0.5 cm, the 1 m
envelope with a 30 deg yaw step).
"""

import dataclasses

import numpy as np
import pytest
from pydrake.polynomial import Polynomial
from pydrake.trajectories import PiecewisePolynomial

from quad_drake import mission
from quad_drake.analysis import build_hover_loop, linearize_closed_loop_at_hover
from quad_drake.batched import fly_batch
from quad_drake.config import ConfigError
from quad_drake.controller import BacksteppingGains
from quad_drake.disturbances import Disturbances, MotorConfig
from quad_drake.envelope import envelope_rows
from quad_drake.laws import bind
from quad_drake.laws.backstepping import backstepping
from quad_drake.laws.layout import backstepping_switches, gain_vector, vehicle_vector
from quad_drake.laws.rigid_body import rigid_body_derivatives
from quad_drake.laws.rotor_loop import motor_aware_speeds, shifted_reference
from quad_drake.params import QuadrotorParams
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import constant_reference, simulate_tracking

OS4_MOTOR_TAU = 0.1196  # s, 1 / 8.36 rad/s (equations.md §5.1)
MOTOR_AWARE = BacksteppingGains.yaml_preset("motor_aware")


def _polynomial(rng, scale=1.0):
    """A degree-5 polynomial in each of 3 rows on [0, 2] s (Drake's evaluation is the
    reference the Taylor shift is checked against)."""
    rows = [Polynomial(scale * rng.normal(size=6)) for _ in range(3)]
    return PiecewisePolynomial([np.array(rows).reshape(3, 1)], [0.0, 2.0])


def test_the_taylor_shift_is_exact_on_a_quintic():
    rng = np.random.default_rng(4)
    pp = _polynomial(rng)
    t, h = 0.7, 0.05
    derivs = [pp.derivative(k) if k else pp for k in range(6)]
    at = [d.value(t).ravel() for d in derivs]
    ref, js = np.concatenate(at[:3]), np.concatenate(at[3:])
    ref_out, js_out = np.empty(9), np.empty(9)
    for target in ("drake", "numba"):
        bind(shifted_reference, target)(ref, js, h, ref_out, js_out)
        later = [d.value(t + h).ravel() for d in derivs]
        np.testing.assert_allclose(ref_out, np.concatenate(later[:3]), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(js_out, np.concatenate(later[3:]), rtol=1e-12, atol=1e-12)


def _vectors(gains=MOTOR_AWARE, params=None):
    params = params or QuadrotorParams()
    return (
        np.array(vehicle_vector(params)),
        np.array(gain_vector(gains)),
        np.array(backstepping_switches(gains, params), dtype=np.int64),
    )


def test_the_commands_hold_a_lagged_motor_on_the_desired_speed():
    # One rotor model step: with w' = (w_cmd - w) / tau, the command makes
    # w' = w_d' + k_w (w_d - w) exactly where no limit acts. w_d' is checked against the
    # law's change along the flow that the loop differentiates: the same state moved
    # by a small dt with the plant's own derivative (laws.rigid_body), the integrals by
    # their rates, the reference by Drake's polynomial.
    cv, g, s = _vectors()
    rng = np.random.default_rng(2)
    pp = _polynomial(rng, 0.02)  # gentle: commands within the rotor limits
    t = 0.9
    derivs = [pp.derivative(k) if k else pp for k in range(6)]

    def values(when):
        return [d.value(when).ravel() for d in derivs]

    at = values(t)
    ref, js = np.concatenate(at[:3]), np.concatenate(at[3:])
    xe = np.concatenate(
        [
            ref[:3] + [0.001, -0.002, 0.001],
            [0.0005, -0.0004, 0.001],
            ref[3:6] + [0.002, 0.0, -0.001],
            [0.001, -0.002, 0.0005],
        ]
    )
    chi = np.array([0.001, -0.001, 0.002, 0.0001, 0.0, -0.0002])
    law = bind(motor_aware_speeds, "numba")
    desired = bind(backstepping, "numba")
    w_d = np.array(desired(chi, xe, ref, js, 0.0, cv, g, s, 0, np.zeros(6), np.zeros(11))[:4])
    measured = w_d + [-0.5, 0.3, 0.2, -0.4]  # rad/s
    xdot, out = np.zeros(6), np.zeros(11)
    commands = np.array(law(chi, xe, ref, js, 0.0, measured, cv, g, s, 0, xdot, out)[:4])
    flow = np.array(rigid_body_derivatives(xe, *measured, np.zeros(6), np.zeros(3), cv, False))
    dt = 1e-6
    later = values(t + dt)
    w_later = np.array(
        desired(
            chi + dt * xdot,
            xe + dt * flow,
            np.concatenate(later[:3]),
            np.concatenate(later[3:]),
            0.0,
            cv,
            g,
            s,
            0,
            np.zeros(6),
            np.zeros(11),
        )[:4]
    )
    rate = (w_later - w_d) / dt
    k = MOTOR_AWARE.rotor_speed_gain
    expected = measured + OS4_MOTOR_TAU * (rate + k * (w_d - measured))
    assert np.all((expected > 0) & (expected < 260.0))  # no limit acts here
    np.testing.assert_allclose(
        commands, expected, rtol=0, atol=1e-3 * np.abs(rate).max() * OS4_MOTOR_TAU + 1e-6
    )


def test_the_hover_poles_are_the_ideal_ones_minus_k_w_and_the_observer_s():
    # The rotor-speed errors obey e' = -k_w e, decoupled: the loop with the lag has the
    # poles of the same gains on instant rotors, and four at -k_w. The observer's raw
    # estimate is identically zero where the model is exact, so its three states only
    # add their own poles at -bandwidth.
    lagged = linearize_closed_loop_at_hover(gains=MOTOR_AWARE, motor_time_constant=OS4_MOTOR_TAU)
    ideal_gains = BacksteppingGains(
        **{f"c{i}": getattr(MOTOR_AWARE, f"c{i}") for i in range(1, 13)}
    )
    ideal = linearize_closed_loop_at_hover(gains=ideal_gains)
    expected = np.concatenate(
        [
            np.linalg.eigvals(ideal.A),
            np.full(4, -MOTOR_AWARE.rotor_speed_gain),
            np.full(3, -MOTOR_AWARE.disturbance_observer_bandwidth),
        ]
    )
    got = np.linalg.eigvals(lagged.A)
    assert len(got) == len(expected) == 25
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(expected), atol=1e-6)
    assert sum(name.startswith("a_ext") for name in lagged.state_names) == 3
    # The lag-limited gains' slowest hover poles (equations.md §5.1) sat at -0.54 1/s with
    # K_P = 1.55 1/s^2; these keep the ideal K_P = 23 1/s^2.
    assert MOTOR_AWARE.channel("x")[0] * MOTOR_AWARE.channel("x")[1] + 1 > 20


@pytest.mark.parametrize("plant_tau", [0.06, 0.24])
def test_hover_is_stable_when_the_motors_are_twice_as_fast_or_slow_as_modelled(plant_tau):
    lin = linearize_closed_loop_at_hover(gains=MOTOR_AWARE, motor_time_constant=plant_tau)
    assert np.linalg.eigvals(lin.A).real.max() < -0.05


def test_the_paper_mission_behind_the_lag_tracks_within_half_a_centimetre():
    scenario = load_scenario(bundled_scenario_path("paper_forest_motor_aware"))
    assert scenario.motor.time_constant == OS4_MOTOR_TAU
    assert scenario.controller == MOTOR_AWARE
    m = mission.fly(scenario).metrics
    assert not m["collision"] and m["min_clearance_m"] > 0.15
    assert m["max_position_error_m"] <= 0.005  # the target (measured 0.315 cm)
    assert m["final_position_error_m"] < 1e-3
    assert m["saturated_fraction"] == 0.0


def test_the_motor_aware_scenario_is_the_paper_forest():
    aware = load_scenario(bundled_scenario_path("paper_forest_motor_aware"))
    paper = load_scenario(bundled_scenario_path("paper_forest"))
    for key in ("world", "start", "goal", "yaw", "planner", "trajectory", "vehicle"):
        assert getattr(aware, key) == getattr(paper, key), key


def test_the_one_metre_envelope_with_a_30_deg_yaw_step_holds_behind_the_lag():
    [row] = envelope_rows(
        MOTOR_AWARE,
        sizes=[1.0],
        yaw_steps_deg=[30],
        motor_time_constant=OS4_MOTOR_TAU,
        backend="fused",
    )
    assert row["failures"] == 0
    assert row["holds"], row  # tilt within 35 + 3 deg, 1 cm and 1 deg at the end


def test_the_default_attitude_gains_tumble_on_a_step_behind_the_lag():
    # Why the shipped set lowers c1..c4 to 14: at 25 the 1 m step drives the commands
    # to the rotor limits and the loop no longer inverts the lag.
    gains = BacksteppingGains(rotor_speed_loop=True, rotor_speed_gain=40.0)
    x0 = np.zeros(12)
    x0[2] = 5.0
    logs = simulate_tracking(
        constant_reference([1.0, 0.0, 5.0], 1.5),
        duration=1.5,
        gains=gains,
        initial_state=x0,
        backend="fused",
        disturbances=Disturbances(motor=MotorConfig(OS4_MOTOR_TAU)),
    )
    assert logs.tilt_deg.max() > 60.0


@pytest.mark.parametrize("backend", ["modular", "fused", "batched"])
def test_a_rotor_speed_loop_without_a_motor_lag_is_refused(backend):
    scenario = load_scenario(bundled_scenario_path("paper_forest_motor_aware"))
    scenario.motor = MotorConfig(time_constant=0.0)
    scenario.backend = backend
    if backend == "batched":
        # The batch does not carry the observer (tests/test_drag_aware.py): without it.
        scenario.controller = dataclasses.replace(
            scenario.controller, disturbance_observer_bandwidth=0.0
        )
        [outcome] = fly_batch([scenario])
        assert isinstance(outcome.error, ConfigError), outcome.error
        assert "motor.time_constant" in str(outcome.error)
        return
    with pytest.raises(ConfigError, match="motor.time_constant"):
        mission.fly(scenario)


def test_a_rotor_speed_loop_on_a_vehicle_without_a_motor_model_is_refused():
    params = QuadrotorParams(motor_time_constant=0.0)
    with pytest.raises(ConfigError, match="motor_time_constant"):
        build_hover_loop(params, MOTOR_AWARE, motor_time_constant=OS4_MOTOR_TAU)


def test_the_rotor_speed_loop_refuses_the_command_filter():
    with pytest.raises(ConfigError, match="rotor_speed_loop"):
        BacksteppingGains(rotor_speed_loop=True, attitude_derivatives="filter").validate()
    with pytest.raises(ConfigError, match="rotor_speed_gain"):
        BacksteppingGains(rotor_speed_gain=0.0).validate()
