"""The plant with its aerodynamics (docs/equations.md §11 in §1.4 and §10): the wind through them.

RotorPy's whole state derivative with aero=True is the independent reference for the
quaternion plant (its state is a quaternion too); the Euler plant must describe the same
motion; and the scenario's ``aero:`` switch and the wind's path through the plant's
``wind_velocity`` input are checked on both backends.
"""

import dataclasses

import numpy as np
import pytest

from quad_drake.config import ConfigError
from quad_drake.disturbances import Disturbances
from quad_drake.disturbances.config import GustConfig, WindConfig
from quad_drake.laws import bind
from quad_drake.laws.rotation import euler_view
from quad_drake.mission import fly
from quad_drake.params import AeroCoefficients, AeroConfig, QuadrotorParams
from quad_drake.plant import QuadrotorPlant, plant_state_from_euler
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import constant_reference, simulate_tracking

rotorpy_multirotor = pytest.importorskip("rotorpy.vehicles.multirotor")
from rotorpy.vehicles.hummingbird_params import quad_params as HUMMINGBIRD  # noqa: E402
from test_aero import quadrotor_params_from_rotorpy  # noqa: E402

VIEW = bind(euler_view, "drake")


def _derivative(plant, x, w, wind, disturbance=None):
    context = plant.CreateDefaultContext()
    context.SetContinuousState(x)
    plant.rotor_speeds_input_port.FixValue(context, w)
    plant.wind_velocity_input_port.FixValue(context, wind)
    if disturbance is not None:
        plant.disturbance_input_port.FixValue(context, disturbance)
    return plant.EvalTimeDerivatives(context).CopyToVector()


def _random_quaternion_state(rng):
    x = np.zeros(13)
    x[:3] = rng.uniform(-3, 3, 3)
    q = rng.normal(size=4)
    x[3:7] = q / np.linalg.norm(q)
    x[7:10] = rng.uniform(-6, 6, 3)
    x[10:13] = rng.uniform(-4, 4, 3)
    return x


def test_quaternion_plant_equals_rotorpy_with_aero_and_wind():
    params = quadrotor_params_from_rotorpy(HUMMINGBIRD)
    assert params.has_aero
    vehicle = rotorpy_multirotor.Multirotor(HUMMINGBIRD, aero=True)
    params = dataclasses.replace(params, gravity=vehicle.g).validate()
    plant = QuadrotorPlant(params, model="quaternion")
    rng = np.random.default_rng(21)
    worst = 0.0
    for _ in range(20):
        x = _random_quaternion_state(rng)
        w = rng.uniform(0.3, 1.0, 4) * params.max_rotor_speed
        wind = rng.uniform(-5, 5, 3)
        s = np.zeros(20)
        s[0:3], s[3:6], s[10:13], s[13:16], s[16:] = x[:3], x[7:10], x[10:13], wind, w
        s[6:10] = np.r_[x[4:7], x[3]]  # RotorPy: scalar last
        s_dot = vehicle._s_dot_fn(0.0, s, w)
        expected = np.r_[s_dot[0:3], s_dot[9], s_dot[6:9], s_dot[3:6], s_dot[10:13]]
        got = _derivative(plant, x, w, wind)
        worst = max(worst, np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))))
    assert worst < 1e-9, worst


def test_euler_plant_moves_as_the_quaternion_plant_with_aero():
    # The same body in Euler coordinates: the derivative of the Euler view along the
    # quaternion plant's motion is the Euler plant's derivative.
    params = quadrotor_params_from_rotorpy(HUMMINGBIRD)
    euler, quaternion = QuadrotorPlant(params), QuadrotorPlant(params, model="quaternion")
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = np.zeros(12)
        x[3:5] = rng.uniform(-0.8, 0.8, 2)
        x[5] = rng.uniform(-3, 3)
        x[6:12] = rng.uniform(-3, 3, 6)
        xq = plant_state_from_euler(x, "quaternion")
        w = rng.uniform(0.4, 1.0, 4) * params.max_rotor_speed
        wind = rng.uniform(-4, 4, 3)
        dq = _derivative(quaternion, xq, w, wind)
        h = 1e-6
        along = (np.array(VIEW(xq + h * dq)) - np.array(VIEW(xq - h * dq))) / (2 * h)
        np.testing.assert_allclose(along, _derivative(euler, x, w, wind), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("model", ["newton_euler", "paper", "quaternion"])
def test_still_air_at_hover_adds_nothing(model):
    params = quadrotor_params_from_rotorpy(HUMMINGBIRD)
    plant = QuadrotorPlant(params, model=model)
    x = plant_state_from_euler(np.zeros(12), model)
    w = plant.hover_rotor_speeds()
    np.testing.assert_allclose(_derivative(plant, x, w, np.zeros(3)), 0.0, atol=1e-12)
    # Moving with the air is still air too.
    x = plant_state_from_euler(np.r_[np.zeros(6), 2.0, -1.0, 0.5, np.zeros(3)], model)
    drift = _derivative(plant, x, w, np.array([2.0, -1.0, 0.5]))
    velocity = slice(7, 10) if model == "quaternion" else slice(6, 9)
    np.testing.assert_allclose(drift[velocity], 0.0, atol=1e-12)


def test_a_wind_pushes_the_hovering_vehicle_downwind_through_its_drag():
    params = quadrotor_params_from_rotorpy(HUMMINGBIRD)
    plant = QuadrotorPlant(params, model="quaternion")
    x = plant_state_from_euler(np.zeros(12), "quaternion")
    w = plant.hover_rotor_speeds()
    d = _derivative(plant, x, w, np.array([4.0, 0.0, 0.0]))
    a = params.aero
    # Level, at rest, a 4 m/s headwind from -x: the air moves at -v_body = +4 m/s past the
    # hubs. Rotor drag 4 w k_d 4 m/s, parasitic c_Dx 4^2; lift k_h 4^2 per rotor.
    expected_ax = (4 * w[0] * a.rotor_drag_inplane * 4.0 + a.drag_x * 16.0) / params.mass
    expected_az = 4 * a.translational_lift * 16.0 / params.mass
    assert d[7] == pytest.approx(expected_ax, rel=1e-12)
    assert d[9] == pytest.approx(expected_az, rel=1e-12)
    assert d[8] == pytest.approx(0.0, abs=1e-12)


def _aero_os4():
    """OS4 with the Hummingbird's aerodynamic coefficients scaled by mass (test values)."""
    rp = quadrotor_params_from_rotorpy(HUMMINGBIRD).aero
    scale = QuadrotorParams().mass / HUMMINGBIRD["mass"]
    return QuadrotorParams(
        aero=AeroCoefficients(
            **{f.name: getattr(rp, f.name) * scale for f in dataclasses.fields(rp)}
        )
    ).validate()


@pytest.mark.parametrize("backend", ["modular", "fused"])
def test_the_wind_acts_through_the_aerodynamics_and_not_the_wind_blocks_drag(backend):
    params = _aero_os4()
    wind = WindConfig(mean_velocity=[3.0, 0.0, 0.0], drag_coefficient=0.5)
    reference = constant_reference([0.0, 0.0, 1.0], 3.0)
    x0 = np.zeros(12)
    x0[2] = 1.0
    common = dict(
        duration=3.0,
        params=params.without_aero(),
        plant_params=params,
        initial_state=x0,
        backend=backend,
        aero=True,
    )
    with_aero = simulate_tracking(reference, disturbances=Disturbances(wind=wind), **common)
    # Without aerodynamics the same block acts through its own (much larger) drag.
    block = simulate_tracking(
        reference, disturbances=Disturbances(wind=wind), **{**common, "aero": False}
    )
    # The switch is the one way in: off by default, whatever plant_params holds.
    default = simulate_tracking(
        reference,
        disturbances=Disturbances(wind=wind),
        **{k: v for k, v in common.items() if k != "aero"},
    )
    np.testing.assert_array_equal(default.state, block.state)
    still = simulate_tracking(reference, **common)
    drift = with_aero.state[0, -1] - still.state[0, -1]
    assert drift > 1e-3  # pushed downwind (+x), the integral still pulling it back
    assert block.state[0, -1] - still.state[0, -1] > 5 * drift


def test_fused_and_modular_fly_the_same_aero_flight_in_gusts():
    params = _aero_os4()
    wind = WindConfig(
        mean_velocity=[2.0, -1.0, 0.0], gusts=GustConfig(intensity=[1.0, 1.0, 0.5], seed=4)
    )
    reference = constant_reference([0.0, 0.0, 1.0], 2.0)
    x0 = np.zeros(12)
    x0[2] = 1.0
    logs = {
        backend: simulate_tracking(
            reference,
            duration=2.0,
            params=params.without_aero(),
            plant_params=params,
            initial_state=x0,
            backend=backend,
            model="quaternion",
            aero=True,
            disturbances=Disturbances(wind=wind),
        )
        for backend in ("modular", "fused")
    }
    np.testing.assert_allclose(logs["fused"].state, logs["modular"].state, atol=1e-6)


def test_scenario_aero_switch():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    assert not scenario.aero.enabled and not scenario.simulated_vehicle.has_aero
    with pytest.raises(ConfigError, match=r"aero.enabled = true.*coefficients are all zero"):
        dataclasses.replace(scenario, aero=AeroConfig(enabled=True)).validate()
    aero = dataclasses.replace(scenario, vehicle=_aero_os4())
    assert not aero.simulated_vehicle.has_aero  # off by default: the paper's missions
    on = dataclasses.replace(aero, aero=AeroConfig(enabled=True)).validate()
    assert on.simulated_vehicle.has_aero


@pytest.mark.parametrize("backend", ["fused", "batched"])
def test_paper_mission_with_aero_on_both_fast_backends(backend):
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario = dataclasses.replace(
        scenario, vehicle=_aero_os4(), aero=AeroConfig(enabled=True), backend=backend
    )
    result = fly(scenario)
    ideal = fly(dataclasses.replace(scenario, aero=AeroConfig(enabled=False)))
    # Drag the controller does not model: worse than ideal, still far from a collision.
    assert result.metrics["max_position_error_m"] > ideal.metrics["max_position_error_m"]
    assert not result.metrics["collision"]
