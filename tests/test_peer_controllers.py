"""The LQR and geometric peer controllers: design, kinematics, stability, step responses, flights.

Expected numbers come from first principles (the characteristic polynomials
of the gains, the steady state of a force balance, Drake's LQR called here on
a linearization made here, scipy's rotations) rather than from the
controllers' own output.
"""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable
from pydrake.systems.controllers import LinearQuadraticRegulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Linearize
from scipy.linalg import expm
from scipy.spatial.transform import Rotation
from sim_helpers import PEER_CONTROLLERS, controller_view, plant_output_for

from quad_drake.config import ConfigError
from quad_drake.controller import GeometricConfig, GeometricController, LqrConfig, LqrController
from quad_drake.laws.rotation import kinematics_from_euler, rotation_from_euler
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant, quadrotor_derivatives
from quad_drake.simulation import add_tracking_loop, constant_reference, simulate, with_hold

P = QuadrotorParams()
G = P.gravity


def _hover_loop(ctrl, *, position=(0.0, 0.0, 1.0), yaw=0.0, disturbance=None):
    """Plant + ctrl holding a constant reference; returns (diagram, plant)."""
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(P))
    b.AddNamedSystem("controller", ctrl)
    ref = b.AddSystem(ConstantVectorSource(np.concatenate([position, np.zeros(6)])))
    yaw_src = b.AddSystem(ConstantVectorSource([yaw]))
    b.Connect(plant_output_for(plant, ctrl), ctrl.state_input_port)
    b.Connect(ref.get_output_port(), ctrl.reference_input_port)
    b.Connect(yaw_src.get_output_port(), ctrl.yaw_reference_input_port)
    if ctrl.needs_jerk_snap:
        js = b.AddSystem(ConstantVectorSource(np.zeros(6)))
        b.Connect(js.get_output_port(), ctrl.reference_jerk_snap_input_port)
    if disturbance is not None:
        d = b.AddSystem(ConstantVectorSource(np.asarray(disturbance, float)))
        b.Connect(d.get_output_port(), plant.disturbance_input_port)
    b.Connect(ctrl.rotor_speeds_output_port, plant.rotor_speeds_input_port)
    return b.Build(), plant


def _closed_loop_eigenvalues(ctrl, *, yaw=0.0):
    diagram, plant = _hover_loop(ctrl, yaw=yaw)
    context = diagram.CreateDefaultContext()
    x = np.zeros(12)
    x[:3] = (0.0, 0.0, 1.0)
    x[5] = yaw
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(x)
    lin = Linearize(diagram, context, equilibrium_check_tolerance=1e-8)
    return np.linalg.eigvals(lin.A())


def _plant_linearization():
    """(A, B) of the plant at hover, rotor speeds in, disturbance fixed to zero."""
    plant = QuadrotorPlant(P)
    context = plant.CreateDefaultContext()
    plant.rotor_speeds_input_port.FixValue(context, np.full(4, P.hover_rotor_speed()))
    plant.disturbance_input_port.FixValue(context, np.zeros(6))
    lin = Linearize(
        plant,
        context,
        input_port_index=plant.rotor_speeds_input_port.get_index(),
        output_port_index=plant.state_output_port.get_index(),
    )
    return lin.A(), lin.B()


def _sorted(ev):
    ev = np.asarray(ev, complex)
    return ev[np.lexsort((np.round(ev.imag, 6), np.round(ev.real, 6)))]


CONTROLLERS = PEER_CONTROLLERS


# ---- ports and configs --------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_ports_match_the_backstepping_interface(name):
    ctrl = CONTROLLERS[name]()
    sizes = {
        "state_input_port": 18 if name.startswith("geometric") else 12,
        "reference_input_port": 9,
        "yaw_reference_input_port": 1,
        "rotor_speeds_output_port": 4,
        "thrust_and_torques_output_port": 4,
        "attitude_reference_output_port": 3,
    }
    for attr, size in sizes.items():
        assert getattr(ctrl, attr).size() == size, attr
    # Like the backstepping controller, the rotor speeds feed through from
    # the state (the plant's output has no feedthrough, so the loop closes).
    assert ctrl.HasDirectFeedthrough(
        ctrl.state_input_port.get_index(), ctrl.rotor_speeds_output_port.get_index()
    )
    js = ctrl.reference_jerk_snap_input_port
    assert ctrl.needs_jerk_snap == (js is not None)
    if js is not None:
        assert js.size() == 6
    # "flatness" modes need jerk and snap; the others have no such port.
    assert ctrl.needs_jerk_snap == (
        name in ("lqr", "lqr_no_integral", "geometric", "geometric_lee", "geometric_model")
    )


@pytest.mark.parametrize(
    "make, field, value",
    [
        (lambda **kw: LqrConfig(**kw), "position_weight", 0.0),
        (lambda **kw: LqrConfig(**kw), "integral_weight", -1.0),
        (lambda **kw: LqrConfig(**kw), "feedforward", "jerk"),
        (lambda **kw: GeometricConfig(**kw), "kR", -2.0),
        (lambda **kw: GeometricConfig(**kw), "ki", float("nan")),
        (lambda **kw: GeometricConfig(**kw), "attitude_derivatives", "filter"),
    ],
)
def test_config_validation_names_field_and_value(make, field, value):
    with pytest.raises(ConfigError, match=rf"{field} = {value!r}"):
        make(**{field: value}).validate(name="ctl")


# ---- LQR design --------------------------------------------------------------------------
def test_plant_linearization_matches_first_principles():
    A, B = _plant_linearization()
    # Near hover: x_ddot = g theta, y_ddot = -g phi (equations.md §1.1); each
    # rotor adds 2 b omega_h / m to z_ddot per rad/s.
    assert A[6, 4] == pytest.approx(G) and A[7, 3] == pytest.approx(-G)
    w_h = P.hover_rotor_speed()
    np.testing.assert_allclose(B[8], 2 * P.Kf * w_h / P.mass, rtol=1e-12)
    # Rotor 3 (rear) up, rotor 1 (front) down pitches nose down (+theta).
    assert B[10, 2] == pytest.approx(2 * P.Kf * w_h * P.arm_length / P.Iyy)
    assert B[10, 0] == pytest.approx(-2 * P.Kf * w_h * P.arm_length / P.Iyy)


@pytest.mark.parametrize("integral_weight", [100.0, 0.0])
def test_lqr_gain_equals_drake_lqr_on_the_plant_linearization(integral_weight):
    cfg = LqrConfig(
        position_weight=50.0,
        roll_pitch_weight=3.0,
        yaw_weight=20.0,
        velocity_weight=7.0,
        euler_rate_weight=0.5,
        integral_weight=integral_weight,
        rotor_speed_weight=0.02,
    )
    ctrl = LqrController(P, cfg)
    A, B = _plant_linearization()
    q = [50.0] * 3 + [3.0, 3.0, 20.0] + [7.0] * 3 + [0.5] * 3
    if integral_weight:
        # xi_dot = p - p_ref: three integrators of the position.
        A = np.block([[A, np.zeros((12, 3))], [np.eye(3, 12), np.zeros((3, 3))]])
        B = np.vstack([B, np.zeros((3, 4))])
        q += [integral_weight] * 3
    K, _ = LinearQuadraticRegulator(A, B, np.diag(q), 0.02 * np.eye(4))
    assert ctrl.K.shape == K.shape
    np.testing.assert_allclose(ctrl.K, K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(ctrl.design.Q, np.diag(q))
    np.testing.assert_allclose(ctrl.design.R, 0.02 * np.eye(4))


@pytest.mark.parametrize("yaw", [0.0, 0.8])
def test_lqr_closed_loop_is_the_designed_linear_loop(yaw):
    """The diagram's hover linearization has the spectrum of A - B K (at any yaw)."""
    ctrl = LqrController(P)
    d = ctrl.design
    expected = np.linalg.eigvals(d.A_aug - d.B_aug @ d.K)
    np.testing.assert_allclose(
        _sorted(_closed_loop_eigenvalues(ctrl, yaw=yaw)), _sorted(expected), atol=1e-6
    )


# ---- stability --------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@pytest.mark.parametrize("yaw", [0.0, 1.2])
def test_closed_loop_hover_is_stable(name, yaw):
    ev = _closed_loop_eigenvalues(CONTROLLERS[name](), yaw=yaw)
    # Lee's law without the integral has no integrator states to leave marginal.
    assert ev.real.max() < -0.1, f"{name}: max Re = {ev.real.max():.4g} 1/s"


def test_geometric_hover_spectrum_is_the_gains_polynomials():
    """With Lee's attitude derivatives the loop splits into his error systems."""
    cfg = GeometricConfig(attitude_derivatives="model")
    ev = _closed_loop_eigenvalues(GeometricController(P, cfg), yaw=0.4)
    expected = np.concatenate(
        [
            np.tile(np.roots([P.mass, cfg.kv, cfg.kx, cfg.ki]), 3),
            np.tile(np.roots([P.Ixx, cfg.kOmega, cfg.kR]), 2),  # Ixx = Iyy
            np.roots([P.Izz, cfg.kOmega, cfg.kR]),
        ]
    )
    # A double pole (kOmega = 2 sqrt(kR Ixx)) is found to ~sqrt(eps) only.
    np.testing.assert_allclose(_sorted(ev), _sorted(expected), atol=2e-5 * 20)


# ---- kinematics ----------------------------------------------------------------------
def test_geometric_rotation_and_body_rates_match_the_plant():
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = np.zeros(12)
        x[:3] = rng.uniform(-5, 5, 3)
        x[3:6] = rng.uniform([-0.7, -0.7, -math.pi], [0.7, 0.7, math.pi])
        x[6:9] = rng.uniform(-2, 2, 3)
        x[9:12] = rng.uniform(-2, 2, 3)
        phi, theta, psi = x[3:6]
        R = np.array(rotation_from_euler(phi, theta, psi)).T  # columns -> matrix
        np.testing.assert_allclose(
            R, Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix(), atol=1e-14
        )
        # R_dot = R hat(Omega): differentiate R along the Euler rates.
        h = 1e-6
        eta, eta_dot = x[3:6], x[9:12]
        Rp = np.array(rotation_from_euler(*(eta + h * eta_dot))).T
        Rm = np.array(rotation_from_euler(*(eta - h * eta_dot))).T
        Wh = R.T @ (Rp - Rm) / (2 * h)
        W = np.array(kinematics_from_euler(x)[15:])
        np.testing.assert_allclose([Wh[2, 1], Wh[0, 2], Wh[1, 0]], W, atol=1e-7)
        # The plant's accelerations: thrust along R e3, and J Omega_dot =
        # tau - Omega x J Omega + Jr Omega_r (q, -p, 0), which the law inverts.
        w = rng.uniform(150, 250, 4)
        xdot = quadrotor_derivatives(x, w, np.zeros(6), P)
        U1, U2, U3, U4 = P.mixing_matrix() @ (w**2)
        np.testing.assert_allclose(xdot[6:9], R[:, 2] * U1 / P.mass - [0, 0, G], atol=1e-12)
        W_next = np.array(kinematics_from_euler(x + h * xdot)[15:])
        W_prev = np.array(kinematics_from_euler(x - h * xdot)[15:])
        W_dot = (W_next - W_prev) / (2 * h)
        J = np.diag([P.Ixx, P.Iyy, P.Izz])
        omega_r = w[0] - w[1] + w[2] - w[3]
        tau = np.array([P.arm_length * U2, P.arm_length * U3, U4])
        gyro = P.Jr * omega_r * np.array([W[1], -W[0], 0.0])
        np.testing.assert_allclose(J @ W_dot, tau - np.cross(W, J @ W) + gyro, atol=1e-8)


# ---- step responses ------------------------------------------------------------------
def _fly(ctrl, trajectory, duration, *, initial_state=None, disturbance=None):
    b = DiagramBuilder()
    loop = add_tracking_loop(
        b, trajectory=trajectory, params=P, controller=ctrl, disturbance=disturbance
    )
    diagram = b.Build()
    logs, stats = simulate(diagram, loop, duration=duration, initial_state=initial_state)
    return logs, stats


def test_lqr_one_metre_step_follows_its_linear_design_and_settles():
    """A 1 m x step from hover: the nonlinear loop follows expm((A - B K) t) z0."""
    ctrl = LqrController(P)
    d = ctrl.design
    logs, _ = _fly(
        ctrl,
        constant_reference([1.0, 0.0, 1.0], 25.0),
        25.0,
        initial_state=np.r_[0.0, 0, 1, np.zeros(9)],
    )
    # Linear prediction: z(t) = expm((A - B K) t) z0 with z0 = x0 - x_ref, xi(0) = 0.
    z0 = np.zeros(d.A_aug.shape[0])
    z0[0] = -1.0
    Acl = d.A_aug - d.B_aug @ d.K
    step = expm(Acl * (logs.time[1] - logs.time[0]))
    z, x_lin = z0, []
    for _ in logs.time:
        x_lin.append(z[0] + 1.0)
        z = step @ z
    err = np.abs(logs.state[0] - np.array(x_lin))
    # The step tilts the vehicle by up to 24 deg: the linear model is a few mm off.
    assert err.max() < 0.01, f"nonlinear vs linear x differ by {err.max():.4f} m"
    assert logs.state[0].max() < 1.12  # the design overshoots by about 10 %
    late = logs.time >= 20.0
    # The slowest pole is -0.18 1/s (the integral): 4 mm left after 20 s.
    assert np.abs(logs.state[0, late] - 1.0).max() < 0.005
    assert np.abs(logs.state[1:3, late] - [[0.0], [1.0]]).max() < 1e-3
    assert logs.rotor_speeds.max() < P.max_rotor_speed  # no limit reached


def test_geometric_attitude_error_decays_as_its_gains_predict():
    """A 0.1 rad roll at hover: Lee's error system Ixx e'' + kOmega e' + kR e = 0.

    With the "model" derivatives the attitude error obeys e_R' = C e_Omega,
    J e_Omega' = -kR e_R - kOmega e_Omega (C = I to second order). At t = 0
    the reference is level (R_d = I), so e_R = (sin 0.1, 0, 0); the vehicle
    starts sliding sideways at -g sin(phi) cos(phi) and the velocity term
    turns b3d at -p_d = kv sin(phi) cos(phi) / m, hence e_Omega(0) =
    (kv sin(phi) cos(phi) / m, 0, 0).
    """
    cfg = GeometricConfig(attitude_derivatives="model")
    phi0 = 0.1
    x0 = np.zeros(12)
    x0[2], x0[3] = 1.0, phi0
    logs, _ = _fly(
        GeometricController(P, cfg), constant_reference([0.0, 0.0, 1.0], 1.0), 0.6, initial_state=x0
    )
    t = logs.time
    e_R = np.empty((3, len(t)))
    for k in range(len(t)):
        R = Rotation.from_euler("ZYX", logs.state[[5, 4, 3], k]).as_matrix()
        Rd = Rotation.from_euler("ZYX", logs.attitude_reference[[2, 1, 0], k]).as_matrix()
        X = 0.5 * (Rd.T @ R - R.T @ Rd)
        e_R[:, k] = (X[2, 1], X[0, 2], X[1, 0])
    wn = math.sqrt(cfg.kR / P.Ixx)
    assert cfg.kOmega == pytest.approx(2 * math.sqrt(cfg.kR * P.Ixx), rel=1e-4)  # critical
    e0 = math.sin(phi0)
    de0 = math.cos(phi0) * cfg.kv * math.sin(phi0) * math.cos(phi0) / P.mass
    predicted = (e0 + (de0 + wn * e0) * t) * np.exp(-wn * t)
    assert np.abs(e_R[0] - predicted).max() < 2e-3, (
        f"max |e_R,x - prediction| = {np.abs(e_R[0] - predicted).max():.2e}"
    )
    assert np.abs(e_R[1:]).max() < 1e-3
    assert np.abs(e_R[:, t >= 0.5]).max() < 2e-3


@pytest.mark.parametrize(
    "make", [lambda: LqrController(P), lambda: GeometricController(P)], ids=["lqr", "geometric"]
)
def test_yaw_step_turns_in_place(make):
    """A 1 rad yaw reference at hover: the heading converges, the position stays."""
    b = DiagramBuilder()
    loop = add_tracking_loop(
        b, trajectory=constant_reference([0.0, 0.0, 1.0], 8.0), yaw=1.0, params=P, controller=make()
    )
    logs, _ = simulate(b.Build(), loop, duration=8.0, initial_state=np.r_[0.0, 0, 1, np.zeros(9)])
    assert logs.state[5, -1] == pytest.approx(1.0, abs=2e-3)
    assert np.abs(logs.state[:3] - [[0.0], [0.0], [1.0]]).max() < 0.01
    assert np.all(logs.rotor_speeds <= P.max_rotor_speed)


# ---- constant disturbance ------------------------------------------------------------
def test_geometric_without_integral_settles_where_the_force_balances():
    """Lee's law (ki = 0) with 1 N along x: -kx e_x = -1 N, so e_x = 1/kx."""
    cfg = GeometricConfig(ki=0.0)
    logs, _ = _fly(
        GeometricController(P, cfg),
        constant_reference([0.0, 0.0, 1.0], 8.0),
        8.0,
        initial_state=np.r_[0.0, 0, 1, np.zeros(9)],
        disturbance=[1, 0, 0, 0, 0, 0],
    )
    assert logs.state[0, -1] == pytest.approx(1.0 / cfg.kx, rel=2e-3)


@pytest.mark.parametrize("make", [lambda: LqrController(P), lambda: GeometricController(P)])
def test_integral_action_removes_a_constant_force(make):
    logs, _ = _fly(
        make(),
        constant_reference([0.0, 0.0, 1.0], 25.0),
        25.0,
        initial_state=np.r_[0.0, 0, 1, np.zeros(9)],
        disturbance=[1, 0, 0, 0, 0, 0],
    )
    assert np.linalg.norm(logs.state[:3, -1] - [0, 0, 1]) < 5e-3


# ---- scalar conversion ---------------------------------------------------------------
@pytest.mark.parametrize("name", ["lqr", "geometric"])
def test_scalar_conversion_gives_the_same_outputs(name):
    ctrl = CONTROLLERS[name]()
    rng = np.random.default_rng(3)
    state = np.r_[rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.2, 0.2, 3), rng.uniform(-0.5, 0.5, 6)]
    reference = rng.uniform(-0.5, 0.5, 9)
    js = rng.uniform(-0.2, 0.2, 6)

    def outputs(system, state_value, scalar=float):
        ctx = system.CreateDefaultContext()
        system.state_input_port.FixValue(ctx, controller_view(system, state_value))
        system.reference_input_port.FixValue(ctx, np.array([scalar(v) for v in reference]))
        system.yaw_reference_input_port.FixValue(ctx, np.array([scalar(0.3)]))
        if system.needs_jerk_snap:
            system.reference_jerk_snap_input_port.FixValue(ctx, np.array([scalar(v) for v in js]))
        ctx.SetContinuousState(np.array([scalar(v) for v in (0.01, -0.02, 0.03)]))
        return [
            p.Eval(ctx)
            for p in (
                system.rotor_speeds_output_port,
                system.thrust_and_torques_output_port,
                system.attitude_reference_output_port,
            )
        ]

    expected = outputs(ctrl, state)
    ad = outputs(ctrl.ToAutoDiffXd(), np.array([AutoDiffXd(v) for v in state]), AutoDiffXd)
    # Two state entries stay symbolic, so the law really runs on Expressions.
    vx, vr = Variable("x"), Variable("roll")
    sym_state = np.array([Expression(v) for v in state], dtype=object)
    sym_state[0], sym_state[3] = Expression(vx), Expression(vr)
    sym = outputs(ctrl.ToSymbolic(), sym_state, Expression)
    env = {vx: state[0], vr: state[3]}
    for e, a, s in zip(expected, ad, sym):
        np.testing.assert_allclose([v.value() for v in a], e, rtol=1e-12)
        np.testing.assert_allclose([v.Evaluate(env) for v in s], e, rtol=1e-10)
    if name == "geometric":
        # Some rotors are at a limit at this state, so the mixer's min/max branches ran
        # in every scalar type too.
        w = expected[0]
        assert np.any(np.isclose(w, P.min_rotor_speed) | np.isclose(w, P.max_rotor_speed)), w


def test_rotor_speeds_stay_within_the_limits_far_from_hover():
    for ctrl in (LqrController(P), GeometricController(P)):
        ctx = ctrl.CreateDefaultContext()
        ctrl.state_input_port.FixValue(
            ctx, controller_view(ctrl, np.r_[5.0, -4, 0, 0.4, -0.3, 1.0, np.zeros(6)])
        )
        ctrl.reference_input_port.FixValue(ctx, np.zeros(9))
        ctrl.yaw_reference_input_port.FixValue(ctx, [0.0])
        if ctrl.needs_jerk_snap:
            ctrl.reference_jerk_snap_input_port.FixValue(ctx, np.zeros(6))
        w = ctrl.rotor_speeds_output_port.Eval(ctx)
        assert np.all(w >= P.min_rotor_speed) and np.all(w <= P.max_rotor_speed + 1e-9)
        # The request exceeds the limits there, so the mixer acted.
        U = ctrl.thrust_and_torques_output_port.Eval(ctx)
        delivered = P.mixing_matrix() @ (w**2)
        assert np.abs(U - delivered).max() > 1e-3


# ---- the paper mission ---------------------------------------------------------------
@pytest.fixture(scope="module")
def paper_mission():
    from quad_drake.mission import plan_mission
    from quad_drake.scenario import bundled_scenario_path, load_scenario

    scenario = load_scenario(bundled_scenario_path())
    _, trajectory = plan_mission(scenario)
    return scenario, trajectory


@pytest.mark.slow
@pytest.mark.parametrize(
    "make", [lambda p: LqrController(p), lambda p: GeometricController(p)], ids=["lqr", "geometric"]
)
def test_peer_controller_flies_the_paper_mission_without_collision(paper_mission, make):
    scenario, trajectory = paper_mission
    reference = with_hold(trajectory.position, scenario.hold_time)
    b = DiagramBuilder()
    loop = add_tracking_loop(
        b,
        trajectory=reference,
        yaw=scenario.yaw,
        params=scenario.vehicle,
        model=scenario.plant_model,
        controller=make(scenario.vehicle),
    )
    diagram = b.Build()
    x0 = np.zeros(12)
    x0[:3], x0[5] = scenario.start, scenario.yaw
    logs, _ = simulate(
        diagram, loop, duration=reference.end_time(), config=scenario.simulator, initial_state=x0
    )
    logs = logs.resampled(0.01)
    # As mission.compute_metrics: exact distance to the flown polyline, less
    # the vehicle radius and the chord bound |a|max dt^2 / 8.
    v = scenario.vehicle
    chord = (v.max_thrust() / v.mass + v.gravity) * 0.01**2 / 8
    clearance = scenario.world.path_clearance(logs.state[:3].T).clearance - v.vehicle_radius - chord
    max_error = logs.position_error.max()
    assert clearance > 0, f"collision: clearance {clearance:.4f} m"
    # The plan keeps safety_margin (0.2 m) beyond the vehicle radius; a
    # centimetre-level tracker keeps nearly all of it. Measured: LQR 1.05 cm
    # (at a segment end, where the quintic's jerk steps), geometric 0.06 cm.
    assert clearance > scenario.planner.safety_margin - 0.02, f"clearance {clearance:.4f} m"
    assert max_error < 0.02, f"max tracking error {max_error:.4f} m"
    assert np.linalg.norm(logs.state[:3, -1] - scenario.goal) < 0.005
