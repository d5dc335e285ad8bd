"""The quaternion plant (docs/equations.md §10): the Euler plant's body without its singularity.

Checked against the Euler plant (the same body in other coordinates), RotorPy's
rigid body (an independent implementation), the quaternion norm's closed-form
decay, and by flying the geometric controller through attitudes the Euler
plant cannot hold.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from scipy.spatial.transform import Rotation

from quad_drake.analysis import linearize_plant_at_hover
from quad_drake.controller.geometric import GeometricController
from quad_drake.laws.quaternion_body import NORM_GAIN
from quad_drake.mission import fly
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant, euler_states, plant_state_from_euler
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import SimulationDiverged, constant_reference, simulate_tracking

P = QuadrotorParams()
HOVER = P.hover_rotor_speed()
TIGHT = SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-13, max_step_size=2e-3)


def _random_euler_state(rng, max_tilt=0.8):
    x = np.zeros(12)
    x[:3] = rng.uniform(-2, 2, 3)
    x[3:5] = rng.uniform(-max_tilt, max_tilt, 2)
    x[5] = rng.uniform(-math.pi, math.pi)
    x[6:9] = rng.uniform(-2, 2, 3)
    x[9:12] = rng.uniform(-1.5, 1.5, 3)
    return x


def _open_loop(model, x0, speeds: PiecewisePolynomial, times):
    """The plant driven by the rotor-speed trajectory ``speeds``; its Euler view at times."""
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(P, model=model))
    source = b.AddSystem(TrajectorySource(speeds))
    b.Connect(source.get_output_port(), plant.rotor_speeds_input_port)
    diagram = b.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(TIGHT, simulator)
    context = simulator.get_mutable_context()
    plant.SetFromEuler(plant.GetMyMutableContextFromRoot(context), x0)
    out = []
    for t in times:
        simulator.AdvanceTo(t)
        out.append(plant.state_output_port.Eval(plant.GetMyContextFromRoot(context)).copy())
    return np.array(out)


def test_agrees_with_the_euler_plant_over_two_seconds():
    rng = np.random.default_rng(5)
    x0 = _random_euler_state(rng, max_tilt=0.5)
    breaks = np.linspace(0, 2, 9)
    # Smooth rotor speeds around hover: a differential that keeps |pitch| < 80 deg.
    knots = HOVER + rng.uniform(-4, 4, (4, breaks.size))
    speeds = PiecewisePolynomial.CubicShapePreserving(
        breaks, knots, zero_end_point_derivatives=True
    )
    times = np.linspace(0.25, 2.0, 8)
    euler = _open_loop("newton_euler", x0, speeds, times)
    quaternion = _open_loop("quaternion", x0, speeds, times)
    assert np.max(np.abs(euler[:, 4])) < math.radians(80)
    assert np.max(np.abs(euler[:, 3:6] - x0[3:6])) > 0.1  # the attitude really moved
    # The angles compared modulo 2 pi (yaw crosses +-pi here).
    difference = quaternion - euler
    difference[:, 3:6] = np.angle(np.exp(1j * difference[:, 3:6]))
    np.testing.assert_allclose(difference, 0.0, rtol=0, atol=1e-9)


def _rotorpy_vehicle():
    """RotorPy's Multirotor for OS4's "+" frame (rotor 1 at +x, then clockwise seen from
    above; rotors 1 and 3 clockwise), aero off. RotorPy has no rotor inertia term."""
    from rotorpy.vehicles.multirotor import Multirotor

    l = P.arm_length
    params = {
        "mass": P.mass,
        "Ixx": P.Ixx,
        "Iyy": P.Iyy,
        "Izz": P.Izz,
        "Ixy": 0.0,
        "Ixz": 0.0,
        "Iyz": 0.0,
        "num_rotors": 4,
        "rotor_pos": {
            "r1": np.array([l, 0, 0]),
            "r2": np.array([0, -l, 0]),
            "r3": np.array([-l, 0, 0]),
            "r4": np.array([0, l, 0]),
        },
        "rotor_directions": np.array([1, -1, 1, -1]),
        "rI": np.array([0.0, 0.0, 0.0]),
        "c_Dx": 0.0,
        "c_Dy": 0.0,
        "c_Dz": 0.0,
        "k_eta": P.Kf,
        "k_m": P.Km,
        "k_d": 0.0,
        "k_z": 0.0,
        "k_h": 0.0,
        "k_flap": 0.0,
        "tau_m": 0.05,
        "rotor_speed_min": 0.0,
        "rotor_speed_max": P.max_rotor_speed,
        "motor_noise_std": 0.0,
    }
    vehicle = Multirotor(params, aero=False)
    return vehicle, vehicle.g


def test_derivative_equals_rotorpys_rigid_body():
    pytest.importorskip("rotorpy")
    vehicle, g = _rotorpy_vehicle()
    ours = dataclasses.replace(P, Jr=0.0, gravity=g).validate()
    rng = np.random.default_rng(11)
    for _ in range(20):
        x = np.zeros(13)
        x[:3] = rng.uniform(-3, 3, 3)
        q = rng.normal(size=4)
        x[3:7] = q / np.linalg.norm(q)  # any attitude, upside down included
        x[7:10] = rng.uniform(-3, 3, 3)
        x[10:13] = rng.uniform(-6, 6, 3)
        w = rng.uniform(50, 250, 4)
        s = np.zeros(20)
        s[0:3], s[3:6], s[10:13], s[16:] = x[:3], x[7:10], x[10:13], w
        s[6:10] = np.r_[x[4:7], x[3]]  # RotorPy: scalar last
        s_dot = vehicle._s_dot_fn(0.0, s, w)
        xdot = QuadrotorPlant(ours, model="quaternion")
        context = xdot.CreateDefaultContext()
        context.SetContinuousState(x)
        xdot.rotor_speeds_input_port.FixValue(context, w)
        d = xdot.EvalTimeDerivatives(context).CopyToVector()
        expected = np.r_[s_dot[0:3], s_dot[9], s_dot[6:9], s_dot[3:6], s_dot[10:13]]
        scale = np.maximum(1.0, np.abs(expected))
        assert np.max(np.abs(d - expected) / scale) < 1e-9


def test_quaternion_norm_returns_to_one_in_closed_form():
    # d|q|^2/dt = -2 k |q|^2 (|q|^2 - 1) (the rotation part of q_dot is tangent to the
    # sphere), so n(t) = 1 / (1 - (1 - 1/n0) exp(-2 k t)); the attitude never changes.
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(P, model="quaternion"))
    source = b.AddSystem(TrajectorySource(PiecewisePolynomial(np.full((4, 1), HOVER))))
    b.Connect(source.get_output_port(), plant.rotor_speeds_input_port)
    simulator = Simulator(b.Build())
    ApplySimulatorConfig(TIGHT, simulator)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    q0 = np.array([0.9, 0.3, -0.2, 0.25]) * 1.2
    n0 = q0 @ q0
    x0 = np.zeros(13)
    x0[3:7] = q0
    context.SetContinuousState(x0)
    attitude = plant.state_output_port.Eval(context)[3:6].copy()
    for t in (0.5, 1.0, 3.0):
        simulator.AdvanceTo(t)
        q = context.get_continuous_state_vector().CopyToVector()[3:7]
        expected = 1.0 / (1.0 - (1.0 - 1.0 / n0) * math.exp(-2 * NORM_GAIN * t))
        assert q @ q == pytest.approx(expected, rel=1e-9)
        np.testing.assert_allclose(plant.state_output_port.Eval(context)[3:6], attitude, atol=1e-9)


def test_scalar_types_agree_and_linearization_is_the_euler_plants():
    plant = QuadrotorPlant(P, model="quaternion")
    rng = np.random.default_rng(2)
    x = plant_state_from_euler(_random_euler_state(rng), "quaternion")
    w = rng.uniform(150, 250, 4)

    def derivative(system, state, speeds):
        context = system.CreateDefaultContext()
        context.SetContinuousState(state)
        system.rotor_speeds_input_port.FixValue(context, speeds)
        return system.EvalTimeDerivatives(context).CopyToVector()

    expected = derivative(plant, x, w)
    ad = derivative(
        plant.ToAutoDiffXd(),
        np.array([AutoDiffXd(v) for v in x]),
        np.array([AutoDiffXd(v) for v in w]),
    )
    np.testing.assert_allclose([v.value() for v in ad], expected, rtol=1e-13, atol=1e-13)
    variables = [Variable(f"x{i}") for i in range(13)]
    sym = derivative(
        plant.ToSymbolic(),
        np.array([Expression(v) for v in variables]),
        np.array([Expression(v) for v in w]),
    )
    env = dict(zip(variables, x))
    np.testing.assert_allclose([e.Evaluate(env) for e in sym], expected, rtol=1e-12, atol=1e-12)
    # At hover the minimal-coordinate linearization is the Euler plant's (their rate maps
    # are the identity there), the quaternion norm's own mode dropped.
    for yaw in (0.0, 0.7):
        a = linearize_plant_at_hover(P, model="newton_euler", yaw=yaw)
        b = linearize_plant_at_hover(P, model="quaternion", yaw=yaw)
        assert b.A.shape == (12, 12)
        np.testing.assert_allclose(b.A, a.A, atol=1e-12)
        np.testing.assert_allclose(b.B, a.B, atol=1e-12)
        assert b.controllability_rank() == 12


def test_euler_view_round_trip_and_rotation():
    rng = np.random.default_rng(4)
    for _ in range(20):
        x = _random_euler_state(rng, max_tilt=1.5)
        xq = plant_state_from_euler(x, "quaternion")
        np.testing.assert_allclose(euler_states(xq[:, None], "quaternion")[:, 0], x, atol=1e-12)
        R = Rotation.from_quat(np.r_[xq[4:7], xq[3]]).as_matrix()
        np.testing.assert_allclose(R, Rotation.from_euler("ZYX", x[5:2:-1]).as_matrix(), atol=1e-14)


# ---- flying through the singularity -----------------------------------------------------
def _recover(backend, start, duration=5.0):
    x0 = np.zeros(12)
    x0[2] = 5.0
    for index, value in start.items():
        x0[index] = value
    return simulate_tracking(
        constant_reference([0.0, 0.0, 5.0], duration),
        duration=duration,
        model="quaternion",
        backend=backend,
        initial_state=x0,
        controller=GeometricController(P),
    )


STARTS = {
    "pitch 100 deg": {4: math.radians(100)},
    "upside down (roll 180 deg)": {3: math.pi},
    # Spun up to 1080 deg/s: it tumbles to 128 deg of tilt (through 90 deg pitch) first.
    "tumbling (pitch rate 1080 deg/s)": {10: 6 * math.pi},
}


@pytest.mark.parametrize("backend", ["modular", "fused"])
@pytest.mark.parametrize("start", sorted(STARTS))
def test_geometric_controller_recovers_to_hover_within_five_seconds(backend, start):
    logs = _recover(backend, STARTS[start])
    error = np.linalg.norm(logs.state[:3] - np.array([[0.0], [0.0], [5.0]]), axis=0)
    tilt = logs.tilt_deg
    assert tilt[0] > 89.0 or start.startswith("tumbling")
    if start.startswith("tumbling"):
        assert tilt.max() > 90.0  # it tumbled through the Euler singularity
    settled = logs.time >= 4.0
    assert np.all(tilt[settled] < 2.0), tilt[settled].max()
    assert error[-1] < 0.05, error[-1]
    assert np.all(np.isfinite(logs.state))


def test_the_euler_plant_cannot_start_at_100_deg_pitch():
    with pytest.raises(SimulationDiverged, match="Euler singularity"):
        x0 = np.zeros(12)
        x0[2], x0[4] = 5.0, math.radians(100)
        simulate_tracking(
            constant_reference([0.0, 0.0, 5.0], 1.0),
            duration=1.0,
            model="newton_euler",
            backend="fused",
            initial_state=x0,
            controller=GeometricController(P),
        )


@pytest.mark.parametrize("backend", ["modular", "fused"])
def test_backstepping_flies_the_paper_mission_as_on_the_euler_plant(backend):
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    euler = fly(dataclasses.replace(scenario, backend=backend))
    quaternion = fly(dataclasses.replace(scenario, backend=backend, plant_model="quaternion"))
    # The same flight in other coordinates: equal to the integrator's accuracy (1e-6).
    for key in ("max_position_error_m", "final_position_error_m", "min_clearance_m"):
        assert quaternion.metrics[key] == pytest.approx(euler.metrics[key], abs=2e-5), key
    assert np.max(np.abs(quaternion.logs.state[:3] - euler.logs.state[:3])) < 1e-4


@pytest.mark.parametrize("kind", ["backstepping", "geometric"])
def test_closed_loop_hover_linearization_is_the_euler_loops(kind):
    from quad_drake.analysis import linearize_closed_loop_at_hover
    from quad_drake.controller.select import ControllerChoice

    choice = None if kind == "backstepping" else ControllerChoice(kind=kind)
    euler = linearize_closed_loop_at_hover(P, model="newton_euler", yaw=0.3, controller=choice)
    quaternion = linearize_closed_loop_at_hover(P, model="quaternion", yaw=0.3, controller=choice)
    assert quaternion.state_names == euler.state_names
    np.testing.assert_allclose(quaternion.A, euler.A, atol=1e-9)
    np.testing.assert_allclose(quaternion.x0, euler.x0, atol=1e-15)
    assert np.max(euler.eigenvalues.real) < 0
