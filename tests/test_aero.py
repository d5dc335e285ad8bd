"""Rotor aerodynamics (quad_drake.laws.aero, docs/equations.md §11).

Checked two ways:
- against RotorPy 3.0.0's own ``Multirotor.compute_body_wrench`` with aero=True (an
  independent implementation, numpy), on RotorPy's Hummingbird (its one airframe with
  non-zero rotor aerodynamics) and on sets with every coefficient non-zero (an X and a "+"
  frame): the wrench to 1e-9 of its scale, and the Jacobian (our AutoDiffXd against a
  complex-step differentiation of RotorPy's numpy code, exact to round-off) to 1e-9;
- from first principles: zero airspeed and rates give no wrench, each term in isolation has
  its closed form and scales as its law says, the mirror symmetry of a symmetric frame, the
  drag terms dissipate power, finite gradients at zero airspeed, and every target (float,
  AutoDiffXd, Expression, numba) gives the same numbers.
"""

import copy
import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Evaluate, Expression, Variable

from quad_drake.laws import bind
from quad_drake.laws.aero import aero_wrench
from quad_drake.laws.layout import V_AERO, V_KF, V_KM, V_ROTOR_X, V_ROTOR_Y, V_SPIN, vehicle_vector
from quad_drake.params import AeroCoefficients, QuadrotorParams

rotorpy_multirotor = pytest.importorskip("rotorpy.vehicles.multirotor")
from rotorpy.vehicles.hummingbird_params import quad_params as HUMMINGBIRD  # noqa: E402

Multirotor = rotorpy_multirotor.Multirotor
DRAKE = bind(aero_wrench, "drake")


def _all_nonzero(base):
    """``base`` with every aerodynamic coefficient non-zero and the three c_D distinct.

    Test inputs, not identified values: the Hummingbird's k_d, k_z, k_h, c_Dz and a
    k_flap [kg m/rad] (RotorPy ships none non-zero) whose moment at 10 m/s and 1000 rad/s
    (0.1 N m) is of the order of the rotor-drag moments.
    """
    params = copy.deepcopy(base)
    params.update(c_Dx=0.4e-2, c_Dy=0.7e-2, c_Dz=1e-2, k_flap=1e-5)
    return params


def _plus_frame(base):
    """An OS4-like "+" frame (rotors front, right, rear, left; equations.md §1.1) at the
    Hummingbird's arm, spins as OS4's, every coefficient non-zero (test inputs)."""
    params = _all_nonzero(base)
    d = 0.17  # m, hummingbird_params.py's arm length
    params["rotor_pos"] = {
        "r1": np.array([d, 0.0, 0.0]),
        "r2": np.array([0.0, -d, 0.0]),
        "r3": np.array([-d, 0.0, 0.0]),
        "r4": np.array([0.0, d, 0.0]),
    }
    params["rotor_directions"] = np.array([1, -1, 1, -1])
    return params


AIRFRAMES = {
    "hummingbird": HUMMINGBIRD,
    "hummingbird_all_coefficients": _all_nonzero(HUMMINGBIRD),
    "plus_all_coefficients": _plus_frame(HUMMINGBIRD),
}


def quadrotor_params_from_rotorpy(rp) -> QuadrotorParams:
    """Our QuadrotorParams from a RotorPy quad_params dict (a user's translation of it).

    rotor_pos -> arm_length and rotor_angles (azimuth from +x_B towards +y_B); RotorPy's
    rotor_directions are the sign of each rotor's yaw reaction torque
    (compute_body_wrench: M_yaw = rotor_dir * k_m w^2 e_z), exactly our rotor_spins
    (+1: reaction +z_B); test_rotorpy_rotor_directions_are_our_spins checks it.
    """
    hubs = [np.asarray(rp["rotor_pos"][k], dtype=float) for k in rp["rotor_pos"]]
    arms = [math.hypot(h[0], h[1]) for h in hubs]
    assert max(arms) - min(arms) < 1e-12 and all(h[2] == 0.0 for h in hubs)
    return QuadrotorParams(
        mass=rp["mass"],
        arm_length=arms[0],
        Ixx=rp["Ixx"],
        Iyy=rp["Iyy"],
        Izz=rp["Izz"],
        Jr=0.0,
        Kf=rp["k_eta"],
        Km=rp["k_m"],
        min_rotor_speed=float(rp["rotor_speed_min"]),
        max_rotor_speed=float(rp["rotor_speed_max"]),
        gravity=9.81,
        propeller_radius=rp["rotor_radius"],
        rotor_angles=[math.degrees(math.atan2(h[1], h[0])) for h in hubs],
        rotor_spins=[int(s) for s in rp["rotor_directions"]],
        motor_time_constant=rp["tau_m"],
        aero=AeroCoefficients(
            drag_x=rp.get("c_Dx", 0.0),
            drag_y=rp.get("c_Dy", 0.0),
            drag_z=rp.get("c_Dz", 0.0),
            rotor_drag_inplane=rp.get("k_d", 0.0),
            rotor_drag_axial=rp.get("k_z", 0.0),
            translational_lift=rp.get("k_h", 0.0),
            flapping=rp.get("k_flap", 0.0),
        ),
    ).validate()


def _draws(seed, count, rotor_speed_max):
    """(v_body [m/s], W [rad/s], rotor speeds [rad/s]): up to 12 m/s per axis, 8 rad/s."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield (
            rng.uniform(-12, 12, 3),
            rng.uniform(-8, 8, 3),
            rng.uniform(0.3, 1.0, 4) * rotor_speed_max,
        )


def _ideal_wrench(speeds, v):
    """The ideal rotors from first principles: sum Kf w^2 e_z, sum r_i x (Kf w^2 e_z) and
    spin_i Km w^2 e_z."""
    F, M = np.zeros(3), np.zeros(3)
    for i, w in enumerate(speeds):
        thrust = np.array([0.0, 0.0, v[V_KF] * w * w])
        F += thrust
        M += np.cross([v[V_ROTOR_X + i], v[V_ROTOR_Y + i], 0.0], thrust)
        M[2] += v[V_SPIN + i] * v[V_KM] * w * w
    return np.r_[F, M]


def _rotorpy_wrench(quad, W, speeds, v_body):
    F, M = quad.compute_body_wrench(W, speeds, v_body)
    return np.r_[F, M]


def _ours(v_body, W, speeds, v, law=DRAKE):
    return np.array(law(tuple(v_body), tuple(W), *speeds, v))


def _scaled_error(got, expected, arm):
    """max deviation of forces over |F| and of moments over arm |F| + |M| (the wrench's scale)."""
    F_scale = np.linalg.norm(expected[:3])
    M_scale = arm * F_scale + np.linalg.norm(expected[3:])
    return max(
        np.max(np.abs(got[:3] - expected[:3])) / F_scale,
        np.max(np.abs(got[3:] - expected[3:])) / M_scale,
    )


# --- against RotorPy -----------------------------------------------------------------------


def test_rotorpy_reads_every_coefficient_and_the_hummingbird_has_rotor_aerodynamics():
    quad = Multirotor(AIRFRAMES["hummingbird_all_coefficients"], aero=True)
    assert (quad.k_d, quad.k_z, quad.k_h, quad.k_flap) == (1.19e-4, 2.32e-4, 3.39e-3, 1e-5)
    assert (quad.c_Dx, quad.c_Dy, quad.c_Dz) == (0.4e-2, 0.7e-2, 1e-2)
    assert min(HUMMINGBIRD[k] for k in ("c_Dx", "c_Dy", "c_Dz", "k_d", "k_z", "k_h")) > 0


def test_the_vehicle_vector_has_rotorpys_hubs_and_coefficients():
    for rp in AIRFRAMES.values():
        v = vehicle_vector(quadrotor_params_from_rotorpy(rp))
        quad = Multirotor(rp, aero=True)
        hubs = np.array([[v[V_ROTOR_X + i], v[V_ROTOR_Y + i], 0.0] for i in range(4)])
        np.testing.assert_allclose(hubs, quad.rotor_geometry, rtol=0, atol=1e-15)
        assert v[V_AERO : V_AERO + 7] == (
            quad.c_Dx,
            quad.c_Dy,
            quad.c_Dz,
            quad.k_d,
            quad.k_z,
            quad.k_h,
            quad.k_flap,
        )


def test_rotorpy_rotor_directions_are_our_spins():
    """One rotor turning, no air: RotorPy's yaw moment is rotor_dir k_m w^2, and the law's
    convention (QuadrotorParams.rotor_spins, rigid_body.thrust_and_torques) is spin Km w^2."""
    quad = Multirotor(HUMMINGBIRD, aero=False)
    params = quadrotor_params_from_rotorpy(HUMMINGBIRD)
    for i in range(4):
        speeds = np.zeros(4)
        speeds[i] = 1000.0
        Mz = _rotorpy_wrench(quad, np.zeros(3), speeds, np.zeros(3))[5]
        assert Mz == pytest.approx(params.rotor_spins[i] * params.Km * 1e6, rel=1e-12)
    # The "+" frame's Eq. 10 yaw row has the same signs: d (w1^2 - w2^2 + w3^2 - w4^2).
    assert QuadrotorParams().mixing_matrix()[3].tolist() == [
        s * QuadrotorParams().Km for s in QuadrotorParams().rotor_spins
    ]


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_ideal_rotors_plus_aero_wrench_equal_rotorpys_body_wrench(name):
    rp = AIRFRAMES[name]
    quad = Multirotor(rp, aero=True)
    params = quadrotor_params_from_rotorpy(rp)
    v = vehicle_vector(params)
    worst = 0.0
    for v_body, W, speeds in _draws(18, 20, rp["rotor_speed_max"]):
        expected = _rotorpy_wrench(quad, W, speeds, v_body)
        got = _ideal_wrench(speeds, v) + _ours(v_body, W, speeds, v)
        worst = max(worst, _scaled_error(got, expected, params.arm_length))
    assert worst < 1e-9


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_aero_wrench_equals_rotorpys_aero_terms(name):
    """RotorPy's aero=True wrench minus its aero=False one is the aerodynamic part alone:
    the law equals it to 1e-9 of the aerodynamic wrench's own (smaller) scale."""
    rp = AIRFRAMES[name]
    with_aero, without = Multirotor(rp, aero=True), Multirotor(rp, aero=False)
    params = quadrotor_params_from_rotorpy(rp)
    v = vehicle_vector(params)
    worst = 0.0
    for v_body, W, speeds in _draws(19, 20, rp["rotor_speed_max"]):
        expected = _rotorpy_wrench(with_aero, W, speeds, v_body) - _rotorpy_wrench(
            without, W, speeds, v_body
        )
        worst = max(worst, _scaled_error(_ours(v_body, W, speeds, v), expected, params.arm_length))
    assert worst < 1e-9


def _rotorpy_jacobian(quad, v_body, W, speeds):
    """d(wrench)/d(v_body, W, w0..w3) of RotorPy's aero=True wrench by complex step
    (exact to round-off: no subtraction), a 6x10 matrix."""
    h = 1e-30
    x0 = np.r_[v_body, W, speeds].astype(complex)
    J = np.zeros((6, 10))
    for j in range(10):
        x = x0.copy()
        x[j] += 1j * h
        J[:, j] = np.imag(_rotorpy_wrench(quad, x[3:6], x[6:10], x[0:3])) / h
    return J


def _autodiff_jacobian(v_body, W, speeds, v):
    x = np.r_[v_body, W, speeds]
    ad = [AutoDiffXd(x[j], np.eye(10)[j]) for j in range(10)]
    out = DRAKE(tuple(ad[0:3]), tuple(ad[3:6]), *ad[6:10], v)
    return np.array([o.value() for o in out]), np.array([o.derivatives() for o in out])


def _ideal_jacobian(speeds, v):
    """d(ideal wrench)/d(v_body, W, w0..w3): only the rotor speeds, 2 Kf w_i (0,0,1, y_i,
    -x_i, 0) + 2 spin_i Km w_i e_z."""
    J = np.zeros((6, 10))
    for i, w in enumerate(speeds):
        J[:, 6 + i] = (
            2
            * w
            * np.array(
                [
                    0.0,
                    0.0,
                    v[V_KF],
                    v[V_KF] * v[V_ROTOR_Y + i],
                    -v[V_KF] * v[V_ROTOR_X + i],
                    v[V_SPIN + i] * v[V_KM],
                ]
            )
        )
    return J


@pytest.mark.parametrize("name", sorted(AIRFRAMES))
def test_autodiff_jacobian_equals_rotorpys_complex_step_jacobian(name):
    rp = AIRFRAMES[name]
    quad = Multirotor(rp, aero=True)
    params = quadrotor_params_from_rotorpy(rp)
    v = vehicle_vector(params)
    draws = list(_draws(20, 10, rp["rotor_speed_max"]))
    # and at zero airspeed (hover, no wind: where Linearize evaluates it), with and without rates
    draws += [
        (np.zeros(3), np.zeros(3), np.full(4, 0.6 * rp["rotor_speed_max"])),
        (np.zeros(3), np.array([1.0, -2.0, 0.5]), np.full(4, 0.6 * rp["rotor_speed_max"])),
    ]
    for v_body, W, speeds in draws:
        expected = _rotorpy_jacobian(quad, v_body, W, speeds)
        value, J = _autodiff_jacobian(v_body, W, speeds, v)
        J = J + _ideal_jacobian(speeds, v)
        assert np.all(np.isfinite(J))
        np.testing.assert_allclose(value, _ours(v_body, W, speeds, v), rtol=0, atol=0)
        scale = np.max(np.abs(expected), axis=1, keepdims=True)
        assert np.max(np.abs(J - expected) / scale) < 1e-9


# --- first principles ----------------------------------------------------------------------


def _vector(**aero):
    """The vehicle vector of the Hummingbird's X frame with only the given coefficients."""
    params = quadrotor_params_from_rotorpy(HUMMINGBIRD)
    params.aero = AeroCoefficients(**aero)
    return vehicle_vector(params)


ALL = dict(
    drag_x=0.4e-2,
    drag_y=0.7e-2,
    drag_z=1e-2,
    rotor_drag_inplane=1.19e-4,
    rotor_drag_axial=2.32e-4,
    translational_lift=3.39e-3,
    flapping=1e-5,
)


def test_zero_airspeed_and_rates_give_no_aerodynamic_wrench():
    v = _vector(**ALL)
    for speeds in ([0.0] * 4, [700.0, 800.0, 900.0, 1000.0]):
        assert _ours(np.zeros(3), np.zeros(3), speeds, v).tolist() == [0.0] * 6
    # and no coefficients, no wrench, whatever the motion
    for v_body, W, speeds in _draws(3, 5, 1500.0):
        assert _ours(v_body, W, speeds, _vector()).tolist() == [0.0] * 6


def test_each_term_alone_has_its_closed_form_and_scaling():
    """W = 0, so every hub moves at v_body: closed forms per term (4 rotors, hubs r_i)."""
    rng = np.random.default_rng(4)
    for _ in range(5):
        vb, speeds = rng.uniform(-10, 10, 3), rng.uniform(300, 1500, 4)
        vx, vy, vz = vb
        W = np.zeros(3)
        v = _vector()
        hubs = [np.array([v[V_ROTOR_X + i], v[V_ROTOR_Y + i], 0.0]) for i in range(4)]
        # rotor drag H_i = -w_i diag(k_d, k_d, k_z) v at each hub: linear in w
        kd, kz = 1.19e-4, 2.32e-4
        rotor = _vector(rotor_drag_inplane=kd, rotor_drag_axial=kz)
        H = [-w * np.array([kd * vx, kd * vy, kz * vz]) for w in speeds]
        expected = np.r_[sum(H), sum(np.cross(r, h) for r, h in zip(hubs, H))]
        got = _ours(vb, W, speeds, rotor)
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(_ours(vb, W, 2 * speeds, rotor), 2 * got, rtol=1e-14)
        # parasitic drag -|v| diag(c_D) v at the centre of mass: quadratic in v, no moment
        drag = _vector(drag_x=0.4e-2, drag_y=0.7e-2, drag_z=1e-2)
        got = _ours(vb, W, speeds, drag)
        np.testing.assert_allclose(
            got,
            np.r_[-np.linalg.norm(vb) * np.array([0.4e-2, 0.7e-2, 1e-2]) * vb, 0, 0, 0],
            rtol=1e-14,
            atol=0,
        )
        np.testing.assert_allclose(_ours(2 * vb, W, speeds, drag), 4 * got, rtol=1e-14)
        assert _ours(vb, W, 2 * speeds, drag).tolist() == got.tolist()
        # translational lift k_h (vx^2 + vy^2) e_z per rotor: quadratic in v, no moment on a
        # frame whose hubs sum to zero, independent of w and of v_z
        lift = _vector(translational_lift=3.39e-3)
        got = _ours(vb, W, speeds, lift)
        np.testing.assert_allclose(
            got, [0, 0, 4 * 3.39e-3 * (vx * vx + vy * vy), 0, 0, 0], rtol=1e-14, atol=1e-15
        )
        np.testing.assert_allclose(_ours(2 * vb, W, speeds, lift), 4 * got, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(_ours([vx, vy, 3 * vz], W, speeds, lift), got, atol=1e-15)
        # flapping -k_flap w_i (v x e_z): a moment only, linear in w and in v
        flap = _vector(flapping=1e-5)
        got = _ours(vb, W, speeds, flap)
        np.testing.assert_allclose(
            got,
            np.r_[0, 0, 0, -1e-5 * speeds.sum() * np.array([vy, -vx, 0.0])],
            rtol=1e-14,
            atol=1e-18,
        )
        np.testing.assert_allclose(_ours(vb, W, 2 * speeds, flap), 2 * got, rtol=1e-14)
        np.testing.assert_allclose(_ours(2 * vb, W, speeds, flap), 2 * got, rtol=1e-14)


def test_rates_move_each_hub_through_the_air():
    """Still air, the body yawing at r: each hub moves at W x r_i = r (-y_i, x_i, 0), so the
    rotor drag of a symmetric frame at equal speeds is a pure yaw moment -4 w k_d r l^2."""
    kd = 1.19e-4
    v = _vector(rotor_drag_inplane=kd)
    arm = quadrotor_params_from_rotorpy(HUMMINGBIRD).arm_length
    got = _ours(np.zeros(3), [0.0, 0.0, 3.0], [1000.0] * 4, v)
    np.testing.assert_allclose(
        got, [0, 0, 0, 0, 0, -4 * 1000.0 * kd * 3.0 * arm * arm], rtol=1e-13, atol=1e-17
    )


MIRRORS = {
    "x_frame": ([1, 0, 3, 2], HUMMINGBIRD),
    "plus_frame": ([0, 3, 2, 1], AIRFRAMES["plus_all_coefficients"]),
}


@pytest.mark.parametrize("frame", sorted(MIRRORS))
def test_mirror_symmetry_of_a_symmetric_frame(frame):
    """Reflection y -> -y (S = diag(1, -1, 1)) maps the frame onto itself, rotor i onto rotor
    mirror[i]: velocities map as S v, rates (axial) as -S W = (-p, q, -r), forces as S F,
    moments as -S M. (The yaw reaction, which flips with the spin, is not in the law.)"""
    mirror, rp = MIRRORS[frame]
    params = quadrotor_params_from_rotorpy(rp)
    params.aero = AeroCoefficients(**ALL)
    v = vehicle_vector(params)
    for i in range(4):
        j = mirror[i]
        assert (v[V_ROTOR_X + j], v[V_ROTOR_Y + j]) == (v[V_ROTOR_X + i], -v[V_ROTOR_Y + i])
    S = np.array([1.0, -1.0, 1.0])
    for v_body, W, speeds in _draws(6, 10, 1500.0):
        got = _ours(S * v_body, -S * W, speeds[mirror], v)
        expected = np.r_[S, -S] * _ours(v_body, W, speeds, v)
        scale = np.max(np.abs(expected))
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14 * scale)
    # flight in the symmetry plane at mirror-symmetric speeds: no side force, roll or yaw
    base = np.array([900.0, 1100.0, 1000.0, 1200.0])
    speeds = (base + base[mirror]) / 2  # mirror is an involution: speeds[mirror] == speeds
    assert speeds[mirror].tolist() == speeds.tolist()
    got = _ours([6.0, 0.0, -1.0], [0.0, 2.0, 0.0], speeds, v)
    assert np.max(np.abs(got[[1, 3, 5]])) < 1e-15 * np.max(np.abs(got))
    assert abs(got[0]) > 0 and abs(got[4]) > 0


def test_drag_terms_dissipate_power():
    """Rotor and parasitic drag only (k_h = k_flap = 0): the power F . v_body + M . W of the
    wrench is sum_i H_i . v_i + D . v_body = -sum_i w_i (k_d |v_i,xy|^2 + k_z v_iz^2)
    - |v| sum_j c_Dj v_j^2 <= 0, whatever the rates."""
    c, kd, kz = np.array([0.4e-2, 0.7e-2, 1e-2]), 1.19e-4, 2.32e-4
    v = _vector(drag_x=c[0], drag_y=c[1], drag_z=c[2], rotor_drag_inplane=kd, rotor_drag_axial=kz)
    hubs = [np.array([v[V_ROTOR_X + i], v[V_ROTOR_Y + i], 0.0]) for i in range(4)]
    for k, (v_body, W, speeds) in enumerate(_draws(7, 20, 1500.0)):
        if k < 5:
            W = np.zeros(3)
        got = _ours(v_body, W, speeds, v)
        power = got[:3] @ v_body + got[3:] @ W
        local = [v_body + np.cross(W, r) for r in hubs]
        expected = -sum(
            w * (kd * (u[0] ** 2 + u[1] ** 2) + kz * u[2] ** 2) for w, u in zip(speeds, local)
        ) - np.linalg.norm(v_body) * np.sum(c * v_body**2)
        assert power < 0
        assert power == pytest.approx(expected, rel=1e-12)


def test_autodiff_gradient_at_zero_airspeed_is_finite_and_exact():
    """|v| v is C^1 with zero derivative at v = 0; the rotor drag's derivative there is
    -sum w_i diag(k_d, k_d, k_z), and r_i x that, plus the flapping's -k_flap sum w_i
    (dv x e_z)."""
    v = _vector(**ALL)
    speeds = np.array([700.0, 800.0, 900.0, 1000.0])
    value, J = _autodiff_jacobian(np.zeros(3), np.zeros(3), speeds, v)
    assert value.tolist() == [0.0] * 6 and np.all(np.isfinite(J))
    K = np.diag([ALL["rotor_drag_inplane"]] * 2 + [ALL["rotor_drag_axial"]])
    expected = np.zeros((6, 3))
    for i, w in enumerate(speeds):
        r = np.array([v[V_ROTOR_X + i], v[V_ROTOR_Y + i], 0.0])
        for j in range(3):
            e = np.eye(3)[j]
            H = -w * K @ e
            expected[:3, j] += H
            expected[3:, j] += np.cross(r, H) - ALL["flapping"] * w * np.cross(e, [0, 0, 1.0])
    np.testing.assert_allclose(J[:, 0:3], expected, rtol=1e-14, atol=1e-18)
    # the parasitic drag alone: zero gradient (its floor contributes sqrt(DBL_MIN) c = 1e-156)
    _, J = _autodiff_jacobian(
        np.zeros(3), np.zeros(3), speeds, _vector(drag_x=1.0, drag_y=1.0, drag_z=1.0)
    )
    assert np.all(np.isfinite(J)) and np.max(np.abs(J)) < 1e-150


def test_symbolic_expression_matches_the_float_law():
    """Expression inputs (no branch on a symbolic value): the same numbers once evaluated,
    a finite symbolic Jacobian at zero airspeed, and identically zero with no coefficients."""
    v = _vector(**ALL)
    xs = [Variable(n) for n in ("vx", "vy", "vz", "p", "q", "r", "w0", "w1", "w2", "w3")]
    e = [Expression(x) for x in xs]
    out = DRAKE(tuple(e[0:3]), tuple(e[3:6]), *e[6:10], v)
    for v_body, W, speeds in list(_draws(8, 5, 1500.0)) + [
        (np.zeros(3), np.zeros(3), np.full(4, 900.0))
    ]:
        env = dict(zip(xs, np.r_[v_body, W, speeds]))
        got = np.array([Evaluate([o], env)[0, 0] for o in out])
        np.testing.assert_allclose(got, _ours(v_body, W, speeds, v), rtol=1e-14, atol=1e-16)
    env = dict(zip(xs, np.r_[np.zeros(6), np.full(4, 900.0)]))
    jac = np.array([[Evaluate([o.Differentiate(x)], env)[0, 0] for x in xs] for o in out])
    _, J = _autodiff_jacobian(np.zeros(3), np.zeros(3), np.full(4, 900.0), v)
    np.testing.assert_allclose(jac, J, rtol=1e-14, atol=1e-14 * np.max(np.abs(J)))
    off = DRAKE(tuple(e[0:3]), tuple(e[3:6]), *e[6:10], _vector())
    assert all(o.EqualTo(Expression(0.0)) for o in off)


def test_compiled_law_equals_the_pydrake_math_law_on_floats():
    compiled = bind(aero_wrench, "numba")
    assert hasattr(compiled, "py_func") and not hasattr(DRAKE, "py_func")
    for _name, rp in sorted(AIRFRAMES.items()):
        v = vehicle_vector(quadrotor_params_from_rotorpy(rp))
        draws = list(_draws(9, 20, 1500.0)) + [(np.zeros(3), np.zeros(3), np.full(4, 900.0))]
        for v_body, W, speeds in draws:
            expected = _ours(v_body, W, speeds, v)
            for vb, rates, vec in (
                (tuple(v_body), tuple(W), v),
                (np.asarray(v_body), np.asarray(W), np.asarray(v)),
            ):
                got = np.array(compiled(vb, rates, *speeds, vec))
                np.testing.assert_allclose(
                    got, expected, rtol=1e-12, atol=1e-12 * np.max(np.abs(expected))
                )
