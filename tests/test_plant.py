"""Physics of QuadrotorPlant checked against equations.md §1 written out independently."""

import numpy as np
import pytest
from pydrake.symbolic import Evaluate, Variable
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from quad_drake import QuadrotorParams, QuadrotorPlant
from quad_drake.plant import PLANT_MODELS

P = QuadrotorParams()
# The Euler 12-state models; the quaternion plant has its own tests (test_quaternion_plant.py).
MODELS = tuple(m for m in PLANT_MODELS if m != "quaternion")


def xdot(state, omega, disturbance=None, params=P, model="newton_euler"):
    plant = QuadrotorPlant(params, model=model)
    ctx = plant.CreateDefaultContext()
    ctx.SetContinuousState(np.asarray(state, float))
    plant.rotor_speeds_input_port.FixValue(ctx, np.asarray(omega, float))
    if disturbance is not None:
        plant.disturbance_input_port.FixValue(ctx, np.asarray(disturbance, float))
    return plant.EvalTimeDerivatives(ctx).CopyToVector()


def speeds_for(U, params=P):
    """Rotor speeds that produce U1..U4, from the mixing matrix written out here."""
    b, d = params.Kf, params.Km
    M = np.array([[b, b, b, b], [0, -b, 0, b], [-b, 0, b, 0], [d, -d, d, -d]])
    w2 = np.linalg.solve(M, np.asarray(U, float))
    assert np.all(w2 > 0)
    return np.sqrt(w2)


def test_ports_and_state_order():
    plant = QuadrotorPlant()
    assert plant.num_continuous_states() == 12
    assert plant.rotor_speeds_input_port.size() == 4
    assert plant.disturbance_input_port.size() == 6
    assert plant.state_output_port.size() == 12
    assert (
        plant.GetInputPort("rotor_speeds").get_index() == plant.rotor_speeds_input_port.get_index()
    )
    # The state and kinematics outputs have no feedthrough, so the controller loop closes;
    # the specific force (what an accelerometer measures) depends on the rotor speeds.
    for output in (plant.state_output_port, plant.kinematics_output_port):
        for port in (
            plant.rotor_speeds_input_port,
            plant.disturbance_input_port,
            plant.wind_velocity_input_port,
        ):
            assert not plant.HasDirectFeedthrough(port.get_index(), output.get_index())
    assert plant.HasDirectFeedthrough(
        plant.rotor_speeds_input_port.get_index(), plant.specific_force_output_port.get_index()
    )


@pytest.mark.parametrize("model", MODELS)
def test_hover_is_equilibrium(model):
    wh = np.sqrt(P.mass * P.gravity / (4 * P.Kf))
    assert P.hover_rotor_speed() == pytest.approx(203.743, abs=1e-3)
    assert wh == pytest.approx(P.hover_rotor_speed(), rel=1e-14)
    state = np.zeros(12)
    state[:3] = [1.0, -2.0, 3.0]
    state[5] = 0.7  # yaw does not matter at hover
    np.testing.assert_allclose(xdot(state, [wh] * 4, model=model), 0, atol=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_free_fall(model):
    d = xdot(np.zeros(12), np.zeros(4), model=model)
    expected = np.zeros(12)
    expected[8] = -P.gravity
    np.testing.assert_allclose(d, expected, atol=1e-15)


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("axis", [0, 1, 2])
def test_single_axis_torque(model, axis):
    """A roll/pitch/yaw command alone gives l*U/I (yaw U4/Izz) and no translation."""
    mg = P.mass * P.gravity
    U = np.array([mg, 0.0, 0.0, 0.0])
    U[axis + 1] = [0.05, -0.04, 0.002][axis]
    d = xdot(np.zeros(12), speeds_for(U), model=model)
    expected = np.zeros(3)
    expected[axis] = [P.arm_length * U[1] / P.Ixx, P.arm_length * U[2] / P.Iyy, U[3] / P.Izz][axis]
    np.testing.assert_allclose(d[9:12], expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(d[6:9], 0, atol=1e-12)
    # Sign conventions of equations.md §1.1: +U2 (rotor 4 faster) rolls right-handed
    # about +x; +U3 (rotor 3 faster) pitches about +y; +U4 (rotors 1, 3 faster) yaws +z.
    assert np.sign(d[9 + axis]) == np.sign(U[axis + 1])


@pytest.mark.parametrize("model", MODELS)
def test_roll_and_pitch_tilt_thrust_the_documented_way(model):
    mg = P.mass * P.gravity
    roll = np.zeros(12)
    roll[3] = 0.1
    pitch = np.zeros(12)
    pitch[4] = 0.1
    d_roll = xdot(roll, speeds_for([mg, 0, 0, 0]), model=model)
    d_pitch = xdot(pitch, speeds_for([mg, 0, 0, 0]), model=model)
    assert d_roll[7] == pytest.approx(-np.sin(0.1) * P.gravity, rel=1e-12)  # ydd ~ -g roll
    assert d_pitch[6] == pytest.approx(np.sin(0.1) * P.gravity, rel=1e-12)  # xdd ~ +g pitch


@pytest.mark.parametrize("model", MODELS)
def test_gyroscopic_term(model):
    omega = np.array([212.0, 198.0, 209.0, 196.0])
    omega_r = omega[0] - omega[1] + omega[2] - omega[3]
    b = P.Kf
    U2 = b * (omega[3] ** 2 - omega[1] ** 2)
    U3 = b * (omega[2] ** 2 - omega[0] ** 2)
    q = 0.8
    s = np.zeros(12)
    s[10] = q  # pitch rate only, level attitude: Omega = eta_dot
    dd = xdot(s, omega, model=model)
    expected_roll = (P.Jr * omega_r * q + P.arm_length * U2) / P.Ixx
    assert dd[9] == pytest.approx(expected_roll, rel=1e-12)
    assert P.Jr * omega_r * q / P.Ixx > 0.05 * abs(expected_roll)  # the term is visible
    p = -0.6
    s = np.zeros(12)
    s[9] = p
    dd = xdot(s, omega, model=model)
    expected_pitch = (-P.Jr * omega_r * p + P.arm_length * U3) / P.Iyy
    assert dd[10] == pytest.approx(expected_pitch, rel=1e-12)
    # Jr = 0: the gyroscopic terms vanish and only the mixer torques remain.
    no_rotor = P.replace(Jr=0.0)
    s = np.zeros(12)
    s[9] = p
    s[10] = q
    dd = xdot(s, omega, params=no_rotor, model=model)
    # Level attitude and zero yaw rate: the Omega x J Omega terms are zero too.
    assert dd[9] == pytest.approx(P.arm_length * U2 / P.Ixx, rel=1e-12)
    assert dd[10] == pytest.approx(P.arm_length * U3 / P.Iyy, rel=1e-12)


def test_newton_euler_against_body_rate_equations():
    """At a random attitude, compare with R, W and J Omega_dot built here with numpy."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        s = rng.uniform(-1, 1, 12)
        s[3:5] = rng.uniform(-0.8, 0.8, 2)
        w = rng.uniform(150, 250, 4)
        dist = rng.normal(size=6) * 0.1
        phi, th, psi = s[3:6]
        Rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
        Ry = np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]])
        Rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
        R = Rz @ Ry @ Rx

        def W(e):
            f, t = e[0], e[1]
            return np.array(
                [
                    [1, np.sin(f) * np.tan(t), np.cos(f) * np.tan(t)],
                    [0, np.cos(f), -np.sin(f)],
                    [0, np.sin(f) / np.cos(t), np.cos(f) / np.cos(t)],
                ]
            )

        eta, deta = s[3:6], s[9:12]
        Om = np.linalg.solve(W(eta), deta)
        U = P.mixing_matrix() @ w**2
        wr = w[0] - w[1] + w[2] - w[3]
        J = P.inertia
        tau = np.array([P.arm_length * U[1], P.arm_length * U[2], U[3]]) + dist[3:]
        h_r = np.array([0, 0, -P.Jr * wr])
        dOm = np.linalg.solve(J, tau - np.cross(Om, J @ Om) - np.cross(Om, h_r))
        # eta_ddot = d/dt (W Omega) with W differentiated numerically along eta_dot.
        eps = 1e-6
        dW = (W(eta + eps * deta) - W(eta - eps * deta)) / (2 * eps)
        eta_dd = W(eta) @ dOm + dW @ Om
        acc = np.array([0, 0, -P.gravity]) + R @ np.array([0, 0, U[0]]) / P.mass + dist[:3] / P.mass
        expected = np.concatenate([s[6:9], deta, acc, eta_dd])
        np.testing.assert_allclose(xdot(s, w, dist), expected, rtol=1e-6, atol=1e-7)


def test_models_agree_near_hover_and_differ_at_30_degrees():
    from quad_drake.analysis import linearize_plant_at_hover

    ne = linearize_plant_at_hover(model="newton_euler")
    pa = linearize_plant_at_hover(model="paper")
    np.testing.assert_allclose(ne.A, pa.A, atol=1e-12)
    np.testing.assert_allclose(ne.B, pa.B, atol=1e-12)
    s = np.zeros(12)
    s[3] = np.radians(30)
    s[9:12] = [0.3, 0.5, 0.4]
    w = P.hover_rotor_speed() * np.array([1.0, 0.98, 1.02, 1.0])
    diff = xdot(s, w, model="newton_euler") - xdot(s, w, model="paper")
    assert np.max(np.abs(diff[9:12])) > 0.05, diff


def test_disturbance_force_and_torque():
    wh = P.hover_rotor_speed()
    F = np.array([0.3, -0.2, 0.5])
    tau = np.array([0.01, -0.02, 0.003])
    d = xdot(np.zeros(12), [wh] * 4, np.concatenate([F, tau]))
    np.testing.assert_allclose(d[6:9], F / P.mass, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(d[9:12], tau / np.array([P.Ixx, P.Iyy, P.Izz]), rtol=1e-12)


def test_disturbance_port_connected_in_a_diagram():
    builder = DiagramBuilder()
    plant = builder.AddSystem(QuadrotorPlant())
    w = builder.AddSystem(ConstantVectorSource(np.full(4, P.hover_rotor_speed())))
    f = builder.AddSystem(ConstantVectorSource([0.0, 0.53, 0.0, 0, 0, 0]))
    builder.Connect(w.get_output_port(), plant.rotor_speeds_input_port)
    builder.Connect(f.get_output_port(), plant.disturbance_input_port)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    d = diagram.EvalTimeDerivatives(ctx).CopyToVector()
    assert d[7] == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("model", MODELS)
def test_symbolic_matches_float(model):
    plant = QuadrotorPlant(model=model)
    sym = plant.ToSymbolic()
    ctx = sym.CreateDefaultContext()
    xs = [
        Variable(n)
        for n in ("x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "dphi", "dtheta", "dpsi")
    ]
    ws = [Variable(f"w{i}") for i in range(4)]
    ctx.SetContinuousState(xs)
    sym.rotor_speeds_input_port.FixValue(ctx, ws)
    exprs = sym.EvalTimeDerivatives(ctx).CopyToVector()
    rng = np.random.default_rng(7)
    for _ in range(10):
        s = rng.uniform(-1, 1, 12)
        w = rng.uniform(100, 260, 4)
        env = dict(zip(xs, s)) | dict(zip(ws, w))
        values = Evaluate(np.array(exprs).reshape(-1, 1), env).ravel()
        np.testing.assert_allclose(values, xdot(s, w, model=model), rtol=1e-12, atol=1e-12)
    # AutoDiff conversion exists too (Linearize needs it).
    assert plant.ToAutoDiffXd().num_continuous_states() == 12


def test_bad_model_lists_the_valid_ones():
    with pytest.raises(ValueError, match="newton_euler.*paper"):
        QuadrotorPlant(model="small_angle")
