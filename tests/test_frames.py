"""Rotor frames: the laws on any symmetric quad ("+" and X, in any rotor order).

The expected values come from first principles: each rotor i at hub r_i =
l (cos a_i, sin a_i, 0) pushes Kf w_i^2 e_z and, spinning clockwise seen from
above (spin_i = +1, spin vector -z_B), reacts on the body with +Km w_i^2 e_z,
so the body wrench is (sum Kf w_i^2, sum r_i x Kf w_i^2 e_z + spin_i Km w_i^2
e_z), computed here with numpy's cross product.
"""

import dataclasses
import itertools
import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Variable
from scenario_texts import HOP

from quad_drake.config import ConfigError
from quad_drake.laws import bind
from quad_drake.laws.layout import vehicle_vector
from quad_drake.laws.mixer import mix, squared_speeds
from quad_drake.laws.rigid_body import rigid_body_derivatives, rotor_speed_sum, thrust_and_torques
from quad_drake.params import QuadrotorParams

TARGETS = ("drake", "numba")
OS4 = QuadrotorParams()
#: Frames on OS4's body: its own "+", the same "+" numbered from another rotor, PX4's quad-X
#: order (1 front-right, 2 rear-left, 3 front-left, 4 rear-right; 1, 2 counterclockwise),
#: Crazyflie's (1 front-right, then clockwise seen from above; 1 counterclockwise), and a
#: "+" turned by 30 deg (symmetric, if unusual).
FRAMES = {
    "os4_plus": OS4,
    "plus_renumbered": OS4.replace(
        rotor_angles=[90.0, 0.0, -90.0, 180.0], rotor_spins=[-1, 1, -1, 1]
    ),
    "px4_quad_x": OS4.replace(
        rotor_angles=[-45.0, 135.0, 45.0, -135.0], rotor_spins=[-1, -1, 1, 1]
    ),
    "crazyflie_x": OS4.replace(
        rotor_angles=[-45.0, -135.0, 135.0, 45.0], rotor_spins=[-1, 1, -1, 1]
    ),
    "turned_30": OS4.replace(rotor_angles=[30.0, 120.0, 210.0, 300.0], rotor_spins=[1, -1, 1, -1]),
}


def hubs(p):
    """Rotor hub positions [m], (4, 3), from the parameters (not the vehicle vector)."""
    a = np.radians(p.rotor_angles)
    return p.arm_length * np.column_stack([np.cos(a), np.sin(a), np.zeros(4)])


def body_wrench(p, w):
    """(thrust [N], torque [N m] (3,)) of rotor speeds w [rad/s] from first principles."""
    thrust = p.Kf * np.asarray(w, float) ** 2
    torque = sum(np.cross(r, [0.0, 0.0, f]) for r, f in zip(hubs(p), thrust))
    torque = torque + np.array([0.0, 0.0, p.Km * np.dot(p.rotor_spins, np.asarray(w) ** 2)])
    return thrust.sum(), torque


def as_U(p, thrust, torque):
    """(U1, U2, U3, U4) of a body wrench: U2 = tau_x / l, U3 = tau_y / l (equations.md §1.3)."""
    return np.array([thrust, torque[0] / p.arm_length, torque[1] / p.arm_length, torque[2]])


# ---- validation --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "angles, spins, field",
    [
        ([0.0, 90.0, 180.0, 260.0], [1, -1, 1, -1], "rotor_angles"),
        ([0.0, 0.0, 180.0, 90.0], [1, -1, 1, -1], "rotor_angles"),
        ([0.0, 120.0, 240.0, 300.0], [1, -1, 1, -1], "rotor_angles"),
        ([45.0, 135.0, 225.0, 315.0], [1, 1, -1, -1], "rotor_spins"),
        ([0.0, 180.0, 90.0, 270.0], [1, -1, 1, -1], "rotor_spins"),  # opposite rotors differ
    ],
)
def test_only_symmetric_quads_validate(angles, spins, field):
    with pytest.raises(ConfigError, match=rf"QuadrotorParams\.{field} = "):
        OS4.replace(rotor_angles=angles, rotor_spins=spins)


def test_every_numbering_of_a_symmetric_quad_validates():
    """Any order of a "+" or X frame's rotors is valid; so is any whole turn of the angles."""
    for order in itertools.permutations(range(4)):
        for base in ([0.0, 90.0, 180.0, 270.0], [45.0, 135.0, -135.0, -45.0]):
            angles = [base[i] + 360.0 * (i == 2) for i in order]
            spins = [(1, -1, 1, -1)[i] for i in order]
            OS4.replace(rotor_angles=angles, rotor_spins=spins)


# ---- thrust and torques, their inverse ----------------------------------------------------


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("frame", FRAMES)
def test_thrust_and_torques_is_the_first_principles_wrench(frame, target):
    p = FRAMES[frame]
    v = np.array(vehicle_vector(p))
    law = bind(thrust_and_torques, target)
    for w in np.random.default_rng(2).uniform(0.0, p.max_rotor_speed, (50, 4)):
        expected = as_U(p, *body_wrench(p, w))
        got = np.array(law(*(w**2), v))
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_allclose(
        p.mixing_matrix(),
        np.column_stack([as_U(p, *body_wrench(p, e)) for e in np.eye(4)]),
        rtol=1e-12,
        atol=1e-18,
    )


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("frame", FRAMES)
def test_squared_speeds_inverts_the_mixing(frame, target):
    """squared_speeds(thrust_and_torques(s)) = s and the other way round."""
    p = FRAMES[frame]
    v = np.array(vehicle_vector(p))
    forward, inverse = bind(thrust_and_torques, target), bind(squared_speeds, target)
    rng = np.random.default_rng(3)
    for s in rng.uniform(0.0, p.max_rotor_speed**2, (50, 4)):
        np.testing.assert_allclose(
            inverse(*forward(*s, v), v), s, rtol=1e-12, atol=1e-12 * p.max_rotor_speed**2
        )
    M = p.mixing_matrix()
    np.testing.assert_allclose(p.inverse_mixing_matrix(), np.linalg.inv(M), rtol=1e-12)
    # The rows of M are orthogonal: M M^T is diagonal, (4 Kf^2, 2 Kf^2, 2 Kf^2, 4 Km^2).
    np.testing.assert_allclose(
        M @ M.T,
        np.diag([4 * p.Kf**2, 2 * p.Kf**2, 2 * p.Kf**2, 4 * p.Km**2]),
        rtol=1e-12,
        atol=1e-24,
    )


@pytest.mark.parametrize("frame", FRAMES)
def test_rotor_speed_sum_is_the_rotors_angular_momentum(frame):
    """h_r = -Jr Omega_r e_z: each rotor's angular momentum is Jr w_i times its spin vector,
    -z_B for spin +1 (clockwise seen from above)."""
    p = FRAMES[frame]
    v = np.array(vehicle_vector(p))
    w = np.array([300.0, 250.0, 200.0, 150.0])
    h_r = sum(p.Jr * wi * np.array([0.0, 0.0, -spin]) for wi, spin in zip(w, p.rotor_spins))
    for target in TARGETS:
        assert -p.Jr * bind(rotor_speed_sum, target)(*w, v) == pytest.approx(h_r[2], rel=1e-15)


@pytest.mark.parametrize("frame", ["px4_quad_x", "crazyflie_x"])
def test_the_plant_rotates_by_the_first_principles_torque(frame):
    """Level, spinning (p, q, r), rotors at random speeds: J Omega_dot = tau - Omega x J Omega
    - Omega x h_r, with tau and h_r from the hubs and spins. Level, eta_dot = Omega and
    Omega_dot = eta_ddot + (d/dt W^-1) eta_dot = eta_ddot + (-q r, p r, -p q) (W^-1 of
    equations.md §1.4 differentiated at zero roll and pitch)."""
    p = FRAMES[frame]
    v = np.array(vehicle_vector(p))
    rng = np.random.default_rng(4)
    J = np.diag([p.Ixx, p.Iyy, p.Izz])
    for w in rng.uniform(100.0, p.max_rotor_speed, (10, 4)):
        rates = rng.uniform(-2.0, 2.0, 3)
        x = np.zeros(12)
        x[9:] = rates  # level: the Euler rates are the body rates
        h_r = np.array([0.0, 0.0, -p.Jr * np.dot(p.rotor_spins, w)])
        _, tau = body_wrench(p, w)
        omega_dot = np.linalg.solve(J, tau - np.cross(rates, J @ rates) - np.cross(rates, h_r))
        P, Q, R = rates
        expected = omega_dot - np.array([-Q * R, P * R, -P * Q])
        for target in TARGETS:
            got = bind(rigid_body_derivatives, target)(x, *w, np.zeros(6), np.zeros(3), v, False)
            np.testing.assert_allclose(got[9:], expected, rtol=1e-10, atol=1e-10)


# ---- the mixer ---------------------------------------------------------------------------


def _limits(p):
    return p.min_rotor_speed**2, p.max_rotor_speed**2


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("frame", FRAMES)
def test_mix_passes_a_reachable_request(frame, target):
    p = FRAMES[frame]
    v = np.array(vehicle_vector(p))
    mixer = bind(mix, target)
    for w in np.random.default_rng(5).uniform(20.0, p.max_rotor_speed - 20.0, (50, 4)):
        U = as_U(p, *body_wrench(p, w))
        for clip in (True, False):
            *got, clipping = mixer(*U, v, clip)
            np.testing.assert_allclose(got, w, rtol=1e-11)
            assert clipping < 1e-7 * p.max_rotor_speed**2


def _saturating_requests(p, n=200, seed=6):
    """(U1, U2, U3, U4) far outside the rotors' reach in every channel."""
    rng = np.random.default_rng(seed)
    hover = p.mass * p.gravity
    t_max = p.Kf * p.max_rotor_speed**2
    return np.column_stack(
        [
            rng.uniform(0.3, 1.8, n) * hover,
            rng.uniform(-4, 4, (n, 2)) * t_max,
            rng.uniform(-4, 4, n) * p.Km * p.max_rotor_speed**2,
        ]
    )


def _check_desaturated(p, v, mixer, requests):
    """The desaturating mixer on out-of-reach ``requests``: speeds within the limits, the
    delivered (tau_x, tau_y) the requested one scaled by (0, 1], and a request within
    reach delivered whole."""
    lo, hi = _limits(p)
    for U in requests:
        *w, clipping = mixer(*U, v, False)
        w = np.array(w)
        assert np.all(w**2 >= lo - 1e-9 * hi) and np.all(w**2 <= hi * (1 + 1e-12))
        D = as_U(p, *body_wrench(p, w))
        scale = np.dot(D[1:3], U[1:3]) / np.dot(U[1:3], U[1:3])
        assert 0.0 < scale <= 1.0 + 1e-12
        np.testing.assert_allclose(D[1:3], scale * U[1:3], atol=1e-9 * np.abs(U[1:3]).max())
        if clipping == 0.0:  # a request that happened to be within reach: delivered whole
            np.testing.assert_allclose(D, U, rtol=1e-9)


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("frame", FRAMES)
def test_desaturation_keeps_the_roll_pitch_direction(frame, target):
    """Out of reach, the delivered (tau_x, tau_y) is the requested one scaled by (0, 1]; the
    speeds stay within the limits; a request within reach in roll and pitch keeps them."""
    p = FRAMES[frame]
    _check_desaturated(p, np.array(vehicle_vector(p)), bind(mix, target), _saturating_requests(p))


@pytest.mark.parametrize("target", TARGETS)
def test_desaturation_turns_with_the_frame(target):
    """A "+" frame turned by an angle, asked for the torque turned by that angle, gives the
    "+" frame's speeds: the mixer desaturates in the frame of the rotors, whatever their
    azimuth (to rounding: 1e-12 of the squared-speed range)."""
    plus, v_plus = OS4, np.array(vehicle_vector(OS4))
    mixer = bind(mix, target)
    for turn, rtol in ((90.0, 1e-14), (30.0, 1e-12), (-45.0, 1e-12)):
        turned = OS4.replace(rotor_angles=[a + turn for a in OS4.rotor_angles])
        v_turned = np.array(vehicle_vector(turned))
        c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
        for U in _saturating_requests(plus, 50, seed=7):
            expected = mixer(*U, v_plus, False)
            U_turned = (U[0], c * U[1] - s * U[2], s * U[1] + c * U[2], U[3])
            got = mixer(*U_turned, v_turned, False)
            # In squared speeds: near a zero speed the square root magnifies rounding.
            np.testing.assert_allclose(
                np.square(got[:4]),
                np.square(expected[:4]),
                rtol=0,
                atol=rtol * plus.max_rotor_speed**2,
            )
            assert got[4] == pytest.approx(expected[4], rel=rtol, abs=rtol * 1e5)


@pytest.mark.parametrize("target", TARGETS)
def test_mix_follows_the_rotor_numbering(target):
    """Renumbering the rotors renumbers the speeds, and changes nothing else."""
    mixer, inverse = bind(mix, target), bind(squared_speeds, target)
    base = FRAMES["px4_quad_x"]
    v_base = np.array(vehicle_vector(base))
    for order in itertools.permutations(range(4)):
        p = base.replace(
            rotor_angles=[base.rotor_angles[i] for i in order],
            rotor_spins=[base.rotor_spins[i] for i in order],
        )
        v = np.array(vehicle_vector(p))
        for U in _saturating_requests(base, 20, seed=8):
            np.testing.assert_allclose(
                inverse(*U, v), np.array(inverse(*U, v_base))[list(order)], rtol=1e-12
            )
            for clip in (True, False):
                got, expected = mixer(*U, v, clip), mixer(*U, v_base, clip)
                np.testing.assert_allclose(
                    np.square(got[:4]),
                    np.square(expected[:4])[list(order)],
                    rtol=0,
                    atol=1e-12 * base.max_rotor_speed**2,
                )
                assert got[4] == pytest.approx(expected[4], rel=1e-9, abs=1e-6)


def test_desaturating_mix_is_the_plus_mixer_on_an_x_frame_turned():
    """The X frame's desaturating mix, checked against the "+" algorithm of equations.md §3.1
    written out here in the X frame's own turned coordinates."""
    p = FRAMES["px4_quad_x"]  # rotor 1 at -45 deg: the mixer's frame is turned by -45 deg
    v = np.array(vehicle_vector(p))
    lo, hi = _limits(p)
    b, d = p.Kf, p.Km
    for U in _saturating_requests(p, 100, seed=9):
        a = math.radians(-45.0)
        V2 = math.cos(a) * U[1] + math.sin(a) * U[2]
        V3 = -math.sin(a) * U[1] + math.cos(a) * U[2]
        c0, R0, P0 = U[0] / (4 * b), V2 / (2 * b), V3 / (2 * b)
        Y0 = -U[3] / (4 * d)  # rotor 1 (the pair on x') spins counterclockwise
        H = (hi - lo) / 2
        k = H / max(H, abs(P0), abs(R0))
        P, R = k * P0, k * R0
        c = min(max(c0, lo + (abs(P) + abs(R)) / 2), hi - (abs(P) + abs(R)) / 2)
        Y = min(
            max(Y0, max(lo + abs(P) - c, c - hi + abs(R))), min(hi - abs(P) - c, c - lo - abs(R))
        )
        # In the turned frame rotor 1 is at +x', 3 (front-left) at +y', 2 at -x', 4 at -y'.
        expected = np.clip([c + Y - P, c + Y + P, c - Y + R, c - Y - R], lo, hi)
        np.testing.assert_allclose(
            np.square(bind(mix, "numba")(*U, v, False)[:4]), expected, rtol=0, atol=1e-12 * hi
        )


# ---- scalar types -------------------------------------------------------------------------


def test_laws_run_on_autodiff_and_expression_for_an_x_frame():
    """AutoDiffXd: the value is the float one, the derivative the finite difference;
    Expression: evaluated, it is the float one."""
    p = FRAMES["crazyflie_x"]
    v = np.array(vehicle_vector(p))
    laws = {"thrust_and_torques": thrust_and_torques, "squared_speeds": squared_speeds}
    U = _saturating_requests(p, 1, seed=10)[0] * [1.0, 0.1, 0.1, 0.1]
    s = np.array([180.0, 190.0, 200.0, 210.0]) ** 2
    args = {"thrust_and_torques": s, "squared_speeds": U}
    for name, law in laws.items():
        f, drake = bind(law, "numba"), bind(law, "drake")
        x = args[name]
        ad = [AutoDiffXd(xi, np.eye(4)[i]) for i, xi in enumerate(x)]
        out = drake(*ad, v)
        np.testing.assert_allclose([o.value() for o in out], f(*x, v), rtol=1e-14)
        h = 1e-6 * np.abs(x).max()
        J = np.column_stack(
            [
                (np.array(f(*(x + h * e), v)) - np.array(f(*(x - h * e), v))) / (2 * h)
                for e in np.eye(4)
            ]
        )
        np.testing.assert_allclose(
            np.array([o.derivatives() for o in out]), J, rtol=1e-6, atol=1e-9 * np.abs(J).max()
        )
        xs = [Variable(f"x{i}") for i in range(4)]
        env = dict(zip(xs, x))
        np.testing.assert_allclose([e.Evaluate(env) for e in drake(*xs, v)], f(*x, v), rtol=1e-13)
    for clip in (True, False):
        ad = [AutoDiffXd(ui, np.eye(4)[i]) for i, ui in enumerate(U)]
        out = bind(mix, "drake")(*ad, v, clip)
        np.testing.assert_allclose(
            [o.value() for o in out], bind(mix, "numba")(*U, v, clip), rtol=1e-13
        )
        xs = [Variable(f"u{i}") for i in range(4)]
        env = dict(zip(xs, U))
        np.testing.assert_allclose(
            [e.Evaluate(env) for e in bind(mix, "drake")(*xs, v, clip)],
            bind(mix, "numba")(*U, v, clip),
            rtol=1e-13,
        )


# ---- flights ------------------------------------------------------------------------------

# The hop with fixed steps.
FIXED_HOP = (
    HOP
    + """simulator: {integration_scheme: runge_kutta3, use_error_control: false, max_step_size: 0.005}
"""
)


@pytest.mark.parametrize("kind", ["backstepping", "lqr", "geometric"])
def test_an_x_frame_flies_the_same_on_every_backend(tmp_path, kind):
    """OS4's body as a PX4 quad-X flies a hop on the modular and the fused backends alike
    (1e-9), and tracks it as the "+" does (within 1 cm: the controllers ask for torques,
    whichever rotors make them)."""
    from quad_drake import mission
    from quad_drake.scenario import load_scenario

    path = tmp_path / "hop.yaml"
    path.write_text(FIXED_HOP)
    runs = {}
    for frame, backend in (
        ("px4_quad_x", "modular"),
        ("px4_quad_x", "fused"),
        ("os4_plus", "fused"),
    ):
        s = load_scenario(path)
        s.vehicle = dataclasses.replace(FRAMES[frame])
        s.controller_kind, s.backend = kind, backend
        runs[frame, backend] = mission.fly(s.validate())
    modular, fused = runs["px4_quad_x", "modular"].logs, runs["px4_quad_x", "fused"].logs
    np.testing.assert_allclose(fused.state, modular.state, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fused.rotor_speeds, modular.rotor_speeds, rtol=1e-9, atol=1e-9)
    plus = runs["os4_plus", "fused"].logs
    assert np.ptp(modular.state[0]) > 2.0
    np.testing.assert_allclose(fused.state[:3], plus.state[:3], atol=1e-2)
    # ... with other rotor speeds: rotor 1 is front-right, not front.
    assert np.abs(fused.rotor_speeds - plus.rotor_speeds).max() > 1.0


# ---- the airframes against their sources' documented conventions -------------------------
#
# Body frame x forward, y left, z up (equations.md §1.1). A rotor's thrust f = Kf w^2 along
# +z_B at hub r gives the torque r x f e_z = (y f, -x f, 0): raising a rotor on the left
# (y > 0) rolls positive (the left side rises), one in front (x > 0) pitches negative (nose
# up). Its drag torque opposes its spin and reaches the body through the motor as
# -Km w^2 times its spin direction: a rotor turning clockwise seen from above spins about
# -z_B, so the body gets +Km w^2 e_z, a positive yaw torque (rotor_spins +1).

from quad_drake.airframes import AIRFRAMES  # noqa: E402

AIRFRAME = {name: QuadrotorParams.airframe(name) for name in AIRFRAMES}

#: Each source's documented layout, in its own words and motor order.
DOCUMENTED = {
    # equations.md §1.1 (Bouabdallah 2007, Fig. 1): "+", rotors 1 and 3 clockwise.
    "os4": [("front", "CW"), ("right", "CCW"), ("rear", "CW"), ("left", "CCW")],
    # Bitcraze: M1 front-right, then clockwise seen from above; M1, M3 counterclockwise
    # (crazyflie-firmware power_distribution_quadrotor.c, CrazyS crazyflie2.xacro).
    "crazyflie": [
        ("front-right", "CCW"),
        ("rear-right", "CW"),
        ("rear-left", "CCW"),
        ("front-left", "CW"),
    ],
    # RotorPy's hummingbird_params.py: r1 (+d, +d), r2 (+d, -d), r3 (-d, -d), r4 (-d, +d),
    # rotor_directions [1, -1, 1, -1] (+1: clockwise, test_rotorpys_direction_is_...).
    "hummingbird": [
        ("front-left", "CW"),
        ("front-right", "CCW"),
        ("rear-right", "CW"),
        ("rear-left", "CCW"),
    ],
    # PX4 airframe reference "Quadrotor x" / geometries/quad_x.toml.
    "px4_sih_quadx": [
        ("front-right", "CCW"),
        ("rear-left", "CCW"),
        ("front-left", "CW"),
        ("rear-right", "CW"),
    ],
}
_PLACES = {
    "front": 0.0,
    "front-left": 45.0,
    "left": 90.0,
    "rear-left": 135.0,
    "rear": 180.0,
    "rear-right": -135.0,
    "right": -90.0,
    "front-right": -45.0,
}


def test_the_library_is_documented_here():
    assert set(DOCUMENTED) == set(AIRFRAMES)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_rotor_order_and_spins_are_the_sources(name):
    p = AIRFRAME[name]
    for i, (place, spin) in enumerate(DOCUMENTED[name]):
        expected = np.array(
            [math.cos(math.radians(_PLACES[place])), math.sin(math.radians(_PLACES[place]))]
        )
        np.testing.assert_allclose(
            hubs(p)[i, :2] / p.arm_length,
            expected,
            atol=1e-12,
            err_msg=f"{name} rotor {i + 1} should be {place}",
        )
        assert p.rotor_spins[i] == {"CW": 1, "CCW": -1}[spin], f"{name} rotor {i + 1}"


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("name", AIRFRAMES)
def test_raising_one_rotor_gives_the_documented_torque_signs(name, target):
    """From hover, one rotor 1 % faster: roll +/- for a left/right rotor, pitch -/+ for a
    front/rear one, yaw + for a clockwise one; none where the rotor sits on the axis."""
    p = AIRFRAME[name]
    v = np.array(vehicle_vector(p))
    law = bind(thrust_and_torques, target)
    hover = np.full(4, p.hover_rotor_speed())
    base = np.array(law(*(hover**2), v))
    for i, (place, spin) in enumerate(DOCUMENTED[name]):
        w = hover.copy()
        w[i] *= 1.01
        dU = np.array(law(*(w**2), v)) - base
        roll = 1 if "left" in place else -1 if "right" in place else 0
        pitch = -1 if "front" in place else 1 if "rear" in place else 0
        yaw = 1 if spin == "CW" else -1
        scale = np.abs(dU).max()
        assert dU[0] > 0
        signs = [0 if abs(d) < 1e-12 * scale else int(np.sign(d)) for d in dU[1:]]
        assert signs == [roll, pitch, yaw], f"{name} rotor {i + 1} ({place}, {spin})"


def test_rotorpys_direction_is_the_yaw_reaction_so_plus_one_is_clockwise():
    """RotorPy's moment is sum_i dir_i k_m w_i^2 e_z (z_B up): a rotor alone gives a yaw
    moment of sign dir. The reaction of a rotor spinning about s e_z is -k_m w^2 s e_z,
    so dir = -s: +1 spins about -z_B, clockwise seen from above, as rotor_spins +1."""
    from rotorpy.vehicles.crazyflie_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor

    vehicle = Multirotor(quad_params, aero=False)
    for i, direction in enumerate(quad_params["rotor_directions"]):
        w = np.zeros(4)
        w[i] = 1000.0
        _, M = vehicle.compute_body_wrench(np.zeros(3), w, np.zeros(3))
        assert M[2] == pytest.approx(direction * quad_params["k_m"] * 1e6, rel=1e-12)
        spin_axis_z = -direction  # the rotor's spin vector along z_B
        clockwise_from_above = spin_axis_z < 0
        assert clockwise_from_above == (direction == 1)


#: RotorPy's files, and our rotor i = their rotor ORDER[i] (found from the hub positions).
ROTORPY = {
    "crazyflie": ("crazyflie_params", [1, 2, 3, 0]),
    "hummingbird": ("hummingbird_params", [0, 1, 2, 3]),
    "px4_sih_quadx": ("px4_sihsim_quadx_params", [0, 1, 2, 3]),
}


def _rotorpy(name):
    import importlib

    module, order = ROTORPY[name]
    return importlib.import_module(f"rotorpy.vehicles.{module}").quad_params, order


@pytest.mark.parametrize("name", ROTORPY)
def test_hubs_and_spins_are_rotorpys(name):
    """Our rotor i sits where RotorPy's rotor ORDER[i] sits and spins as its direction says."""
    p = AIRFRAME[name]
    peer, order = _rotorpy(name)
    theirs = np.array(list(peer["rotor_pos"].values()))
    for i, j in enumerate(order):
        np.testing.assert_allclose(
            hubs(p)[i], theirs[j], rtol=0, atol=1e-11, err_msg=f"{name} rotor {i + 1}"
        )
        assert p.rotor_spins[i] == peer["rotor_directions"][j], f"{name} rotor {i + 1}"


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("name", ROTORPY)
def test_thrust_and_torques_is_rotorpys_body_wrench(name, target):
    """RotorPy's Multirotor.compute_body_wrench (aero off, its own file's numbers) equals
    (0, 0, U1) and (l U2, l U3, U4) to 1e-9 at random rotor speeds and body rates."""
    from rotorpy.vehicles.multirotor import Multirotor

    p = AIRFRAME[name]
    peer, order = _rotorpy(name)
    assert (peer["k_eta"], peer["k_m"]) == (p.Kf, p.Km)
    vehicle = Multirotor(peer, aero=False)
    v = np.array(vehicle_vector(p))
    law = bind(thrust_and_torques, target)
    rng = np.random.default_rng(11)
    for _ in range(50):
        w = rng.uniform(0.0, p.max_rotor_speed, 4)
        theirs = np.empty(4)
        theirs[order] = w
        F, M = vehicle.compute_body_wrench(rng.normal(size=3), theirs, rng.normal(size=3))
        U1, U2, U3, U4 = law(*(w**2), v)
        wrench = np.array([0.0, 0.0, U1, p.arm_length * U2, p.arm_length * U3, U4])
        scale = max(np.abs(F).max(), 1e-300)
        np.testing.assert_allclose(wrench[:3], F, rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(wrench[3:], M, rtol=0, atol=1e-9 * np.abs(M).max())


def test_the_crazyflie_mix_is_the_firmwares_allocation():
    """Bitcraze's powerDistributionForceTorque (crazyflie-firmware
    src/modules/src/power_distribution_quadrotor.c) allocates per motor, with arm = 0.7071
    ARM_LENGTH: f = T/4 + (-+++, ...) tau/(4 arm) + yaw tau_z/(4 THRUST2TORQUE); our
    squared_speeds, times Kf, is that allocation with ARM_LENGTH = arm_length and
    THRUST2TORQUE = Km/Kf."""
    p = AIRFRAME["crazyflie"]
    v = np.array(vehicle_vector(p))
    arm, k = math.sqrt(0.5) * p.arm_length, p.Km / p.Kf
    # motorForces[0..3] signs of (rollPart, pitchPart, yawPart), M1..M4:
    signs = np.array([[-1, -1, -1], [-1, 1, 1], [1, 1, -1], [1, -1, 1]])
    rng = np.random.default_rng(12)
    for target in TARGETS:
        for _ in range(50):
            T = rng.uniform(0.1, 0.5)
            tau = rng.uniform(-1e-3, 1e-3, 3)
            firmware = T / 4 + signs @ (np.array([tau[0] / arm, tau[1] / arm, tau[2] / k]) / 4)
            U = (T, tau[0] / p.arm_length, tau[1] / p.arm_length, tau[2])
            ours = p.Kf * np.array(bind(squared_speeds, target)(*U, v))
            np.testing.assert_allclose(ours, firmware, rtol=1e-12, atol=1e-15)


def test_the_crazyflie_signs_are_crazyflows_mixing_matrix():
    """Crazyflow 0.4's dynamics/first_principles/params.toml [cf2x_L250] mixing_matrix (rows
    roll, pitch, yaw per motor M1..M4): the signs of y_i, -x_i and the spins."""
    crazyflow = np.array([[-1.0, -1.0, 1.0, 1.0], [-1.0, 1.0, 1.0, -1.0], [-1.0, 1.0, -1.0, 1.0]])
    p = AIRFRAME["crazyflie"]
    r = hubs(p)
    np.testing.assert_array_equal(np.sign(np.round(r[:, 1], 12)), crazyflow[0])
    np.testing.assert_array_equal(np.sign(np.round(-r[:, 0], 12)), crazyflow[1])
    np.testing.assert_array_equal(p.rotor_spins, crazyflow[2])


def test_the_px4_torques_are_sihs():
    """PX4's SIH quadcopter (simulator_sih/sih.cpp, generate_force_and_torques; FRD body
    frame) from per-motor thrusts f_i = SIH_T_MAX u_i: M = (L (-f0 + f1 + f2 - f3),
    L (f0 - f1 + f2 - f3), (Q_MAX / T_MAX) (f0 + f1 - f2 - f3)), with L = RotorPy's d and
    Q_MAX / T_MAX = Km / Kf; in our FLU frame (x, -y, -z)."""
    p = AIRFRAME["px4_sih_quadx"]
    v = np.array(vehicle_vector(p))
    L, q = p.arm_length * math.sqrt(0.5), p.Km / p.Kf
    assert L == pytest.approx(0.17, rel=1e-15) and q == pytest.approx(0.1 / 5.0, rel=1e-15)
    rng = np.random.default_rng(13)
    for target in TARGETS:
        for _ in range(50):
            f = rng.uniform(0.0, 5.0, 4)  # N, u_i in [0, 1] times SIH_T_MAX = 5 N
            frd = np.array(
                [
                    L * (-f[0] + f[1] + f[2] - f[3]),
                    L * (f[0] - f[1] + f[2] - f[3]),
                    q * (f[0] + f[1] - f[2] - f[3]),
                ]
            )
            U1, U2, U3, U4 = bind(thrust_and_torques, target)(*(f / p.Kf), v)
            assert U1 == pytest.approx(f.sum(), rel=1e-12)
            np.testing.assert_allclose(
                [p.arm_length * U2, p.arm_length * U3, U4],
                frd * [1, -1, -1],
                rtol=1e-12,
                atol=1e-12,
            )


def test_os4_is_eq_10():
    """OS4's mixing is the paper's Eq. 10 (equations.md §1.3, OS4's U2bin.m) entry for
    entry: U2 = b (w4^2 - w2^2), U3 = b (w3^2 - w1^2), U4 = d (w1^2 - w2^2 + w3^2 - w4^2)."""
    p = AIRFRAME["os4"]
    b, d = p.Kf, p.Km
    eq10 = np.array([[b, b, b, b], [0, -b, 0, b], [-b, 0, b, 0], [d, -d, d, -d]])
    np.testing.assert_array_equal(p.mixing_matrix(), eq10)


def test_the_hummingbird_flies_its_real_plus_layout_too():
    """rotors_simulator's hummingbird.xacro: front (cw), left (ccw), back (cw), right (ccw)."""
    p = AIRFRAME["hummingbird"].replace(
        rotor_angles=[0.0, 90.0, 180.0, -90.0], rotor_spins=[1, -1, 1, -1]
    )
    np.testing.assert_allclose(
        hubs(p)[:, :2] / p.arm_length, [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-15
    )
    v = np.array(vehicle_vector(p))
    s = np.array([400.0, 450.0, 500.0, 550.0]) ** 2
    U = bind(thrust_and_torques, "numba")(*s, v)
    np.testing.assert_allclose(bind(squared_speeds, "numba")(*U, v), s, rtol=1e-12)


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("name", AIRFRAMES)
def test_every_airframe_inverts_and_mixes(name, target):
    """squared_speeds(thrust_and_torques(s)) = s; mix() of a reachable request gives it back
    with no clipping; out of reach, the delivered (tau_x, tau_y) keeps the request's
    direction and the rotors stay within their limits."""
    p = AIRFRAME[name]
    v = np.array(vehicle_vector(p))
    forward, inverse, mixer = (bind(f, target) for f in (thrust_and_torques, squared_speeds, mix))
    lo, hi = _limits(p)
    rng = np.random.default_rng(14)
    for w in rng.uniform(0.05, 0.95, (50, 4)) * p.max_rotor_speed:
        U = forward(*(w**2), v)
        np.testing.assert_allclose(inverse(*U, v), w**2, rtol=1e-12, atol=1e-12 * hi)
        for clip in (True, False):
            *got, clipping = mixer(*U, v, clip)
            np.testing.assert_allclose(got, w, rtol=1e-10)
            assert clipping <= 1e-9 * hi
    _check_desaturated(p, v, mixer, _saturating_requests(p, 100, seed=15))
    # Most of these requests are out of reach.
    clipped = [mixer(*U, v, False)[4] > 0 for U in _saturating_requests(p, 100, seed=15)]
    assert sum(clipped) > 80
