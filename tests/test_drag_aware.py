"""Drag-aware control (docs/equations.md §16): the external-acceleration observer.

What the observer must estimate is known from first principles: a constant world force F
on a vehicle of mass m is F / m; a vehicle heavier than its model by a factor r, hovering,
shows g (1 - r) e_z. The mission figures are measured against the same controller without
the observer.
"""

import dataclasses
import math

import numpy as np
import pytest

from quad_drake import mission
from quad_drake.batched import fly_batch
from quad_drake.config import ConfigError
from quad_drake.controller import BacksteppingGains
from quad_drake.controller.observer import ExternalAccelerationObserver
from quad_drake.disturbances import Disturbances, GustConfig, ModelErrorConfig, WindConfig
from quad_drake.laws import bind
from quad_drake.laws.layout import vehicle_vector
from quad_drake.laws.observer import external_acceleration
from quad_drake.params import QuadrotorParams
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import constant_reference, simulate_tracking

OBSERVER = BacksteppingGains(disturbance_observer_bandwidth=20.0)


@pytest.mark.parametrize("target", ["drake", "numba"])
def test_the_raw_estimate_is_the_force_that_is_not_thrust(target):
    params = QuadrotorParams()
    v = np.array(vehicle_vector(params))
    rng = np.random.default_rng(1)
    roll, pitch, yaw = rng.uniform(-0.5, 0.5, 3)
    w = params.hover_rotor_speed() + rng.uniform(-20, 20, 4)
    thrust = params.Kf * np.sum(w**2)
    # An independent rotation: Drake's RollPitchYaw is the plant's ZYX convention.
    from pydrake.math import RollPitchYaw

    R = RollPitchYaw(roll, pitch, yaw).ToRotationMatrix().matrix()
    force = np.array([0.7, -0.3, 0.2])  # N, world
    a = R[:, 2] * thrust / params.mass - np.array([0, 0, params.gravity]) + force / params.mass
    f = R.T @ (a + np.array([0, 0, params.gravity]))  # what an accelerometer measures
    x = np.zeros(12)
    x[3:6] = roll, pitch, yaw
    got = np.array(bind(external_acceleration, target)(f, x, *w, v), float)
    np.testing.assert_allclose(got, force / params.mass, atol=1e-12)


def _hover(gains, **options):
    x0 = np.zeros(12)
    x0[2] = 2.0
    return simulate_tracking(
        constant_reference([0.0, 0.0, 2.0], 6.0),
        duration=6.0,
        gains=gains,
        initial_state=x0,
        **options,
    )


def test_a_constant_push_is_estimated_as_force_over_mass_and_rejected_faster():
    force = np.array([0.5, -0.3, 0.0])  # N
    disturbance = np.concatenate([force, np.zeros(3)])
    params = QuadrotorParams()
    logs = {}
    for name, gains in (("plain", BacksteppingGains()), ("observer", OBSERVER)):
        logs[name] = _hover(gains, disturbance=disturbance, backend="fused")
    # The observer's state is not logged: its effect is. Without it only the integral
    # action (time constant 2.4 s, BacksteppingGains' comment) removes the offset.
    # The onset is the attitude's to answer (the vehicle must tilt 6.4 deg first). Measured:
    # peak 1.53 against 4.16 cm, after 3 s 0.11 against 1.91 cm.
    plain, observed = logs["plain"].position_error, logs["observer"].position_error
    t = logs["observer"].time
    assert observed.max() < 0.5 * plain.max()
    assert observed[t > 3.0].max() < 0.1 * plain[t > 3.0].max()
    # The estimate itself, at the end: the observer of a diagram run to 6 s.
    from pydrake.systems.framework import DiagramBuilder

    from quad_drake.simulation import add_tracking_loop

    builder = DiagramBuilder()
    loop = add_tracking_loop(
        builder,
        trajectory=constant_reference([0, 0, 2.0], 6.0),
        gains=OBSERVER,
        disturbance=disturbance,
    )
    diagram = builder.Build()
    x0 = np.zeros(12)
    x0[2] = 2.0
    from pydrake.systems.analysis import Simulator

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    loop.plant.GetMyMutableContextFromRoot(context).SetContinuousState(x0)
    simulator.AdvanceTo(6.0)
    estimate = loop.observer.external_acceleration_output_port.Eval(
        loop.observer.GetMyContextFromRoot(context)
    )
    np.testing.assert_allclose(estimate, force / params.mass, atol=1e-6)


def test_a_mass_error_shows_as_a_vertical_acceleration():
    # The plant 5 % heavier than the controller's model: hovering, the rotors carry
    # m_true g, which the model reads as (m_true / m_model) g of thrust acceleration
    # against the measured g: a_ext = g (1 - m_true / m_model) e_z.
    params = QuadrotorParams()
    heavy = dataclasses.replace(params, mass=1.05 * params.mass)
    observer = ExternalAccelerationObserver(params, 20.0)
    context = observer.CreateDefaultContext()
    w = heavy.hover_rotor_speed()
    observer.specific_force_input_port.FixValue(context, [0.0, 0.0, params.gravity])
    observer.state_input_port.FixValue(context, np.zeros(12))
    observer.rotor_speeds_input_port.FixValue(context, np.full(4, w))
    observer.reference_input_port.FixValue(context, np.zeros(9))
    rate = observer.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_allclose(rate / 20.0, [0, 0, params.gravity * (1 - 1.05)], atol=1e-12)
    # And the compensated reference carries it: a_d - a_ext.
    context.SetContinuousState([0.1, -0.2, 0.3])
    np.testing.assert_allclose(
        observer.compensated_reference_output_port.Eval(context)[6:], [-0.1, 0.2, -0.3]
    )


def test_the_modular_and_fused_observers_fly_alike(tmp_path):
    scenario = load_scenario(bundled_scenario_path("paper_forest_motor_aware"))
    k = scenario.wind.drag_coefficient
    scenario.wind = WindConfig(
        mean_velocity=[math.sqrt(0.5 / k), 0.0, 0.0],
        gusts=GustConfig(intensity=[0.3, 0.3, 0.15], seed=1),
    )
    scenario.model_error = ModelErrorConfig(mass=1.03)
    logs = {}
    for backend in ("modular", "fused"):
        logs[backend] = simulate_tracking(
            constant_reference([0.0, 0.0, 2.0], 1.0),
            duration=1.0,
            gains=scenario.controller,
            initial_state=np.r_[0, 0, 2.0, np.zeros(9)],
            disturbances=Disturbances(wind=scenario.wind, motor=scenario.motor),
            backend=backend,
            plant_params=scenario.simulated_vehicle,
        )
    np.testing.assert_allclose(logs["fused"].state, logs["modular"].state, atol=1e-7)


@pytest.mark.slow
def test_the_paper_mission_in_a_1_N_wind_with_gusts_is_drag_aware():
    # The drag case: the paper mission at 3 m/s, a mean wind of 1 N of drag and
    # gusts. Measured: RMS 2.61 -> 0.52 cm, max after the wind's onset 4.26 -> 0.80 cm.
    scenario = load_scenario(bundled_scenario_path("paper_forest_motor_aware"))
    assert scenario.trajectory.average_speed == 3.0
    k = scenario.wind.drag_coefficient
    scenario.wind = WindConfig(
        mean_velocity=[math.sqrt(1.0 / k), 0.0, 0.0],
        gusts=GustConfig(intensity=[0.3, 0.3, 0.15], seed=1),
    )
    figures = {}
    for bandwidth in (0.0, scenario.controller.disturbance_observer_bandwidth):
        scenario.controller = dataclasses.replace(
            scenario.controller, disturbance_observer_bandwidth=bandwidth
        )
        result = mission.fly(scenario)
        error, t = result.logs.position_error, result.logs.time
        assert not result.metrics["collision"]
        figures[bandwidth] = (np.sqrt(np.mean(error**2)), error[t > 2.0].max())
    (rms_off, max_off), (rms_on, max_on) = figures[0.0], figures[20.0]
    assert rms_on < 0.25 * rms_off and max_on < 0.25 * max_off
    assert max_on < 0.01  # m


def test_the_observer_is_refused_where_it_cannot_act():
    with pytest.raises(ConfigError, match="disturbance_observer_bandwidth"):
        BacksteppingGains(disturbance_observer_bandwidth=10.0, paper_faithful=True).validate()
    with pytest.raises(ConfigError, match="disturbance_observer_bandwidth = -1"):
        BacksteppingGains(disturbance_observer_bandwidth=-1.0).validate()
    scenario = load_scenario(bundled_scenario_path("paper_forest_motor_aware"))
    scenario.backend = "batched"
    [outcome] = fly_batch([scenario])
    assert isinstance(outcome.error, ConfigError)
    assert "disturbance_observer_bandwidth" in str(outcome.error)
