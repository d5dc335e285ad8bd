"""Lee's geometric tracking law on SE(3), z up (docs/equations.md §9.3).

The derivation, the sources of Omega_d and Omega_d_dot and the defaults are
in quad_drake.controller.geometric. Vectors are 3-tuples, rotations the
3-tuple of their columns. The law reads the plant's kinematics view
(quad_drake.laws.rotation: position, velocity, R, body rates), so it has no
attitude singularity.
"""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import V_ARM, V_GRAVITY, V_IXX, V_IYY, V_IZZ, V_MASS
from quad_drake.laws.mixer import ROTOR_FREEZE_SCALE, freeze, mix
from quad_drake.laws.rotation import euler_from_rotation
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = [
    "geometric_law",
    "geometric_controller",
    "geometric_gains",
    "DERIVATIVE_SOURCES",
    "N_GEOMETRIC",
]

# The gain vector: kx [N/m], kv [N s/m], ki [N/(m s)], kR [N m/rad], kOmega [N m s/rad].
K_X, K_V, K_I, K_R, K_OMEGA = range(5)
N_GEOMETRIC = 5
# The tilt error (angle between b3 and b3d) beyond which the upside-down term acts:
# cos(150 deg).
FLIP_COS = 0.8660254037844386
# Sources of Omega_d and Omega_d_dot (an int switch).
DESIRED_RATES_ZERO, DESIRED_RATES_FLATNESS, DESIRED_RATES_MODEL = 0, 1, 2
DERIVATIVE_SOURCES = {
    "flatness": DESIRED_RATES_FLATNESS,
    "model": DESIRED_RATES_MODEL,
    "zero": DESIRED_RATES_ZERO,
}


def geometric_gains(config) -> tuple:
    """The gain vector of GeometricConfig ``config`` (a tuple of N_GEOMETRIC floats)."""
    k = [0.0] * N_GEOMETRIC
    k[K_X], k[K_V], k[K_I] = config.kx, config.kv, config.ki
    k[K_R], k[K_OMEGA] = config.kR, config.kOmega
    return tuple(float(x) for x in k)


@law
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@law
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@law
def _normalized(v, v_dot, v_ddot):
    """u = v/|v| and its first two time derivatives."""
    n = sm.sqrt(_dot(v, v))
    u = (v[0] / n, v[1] / n, v[2] / n)
    n_dot = _dot(u, v_dot)
    u_dot = (
        (v_dot[0] - u[0] * n_dot) / n,
        (v_dot[1] - u[1] * n_dot) / n,
        (v_dot[2] - u[2] * n_dot) / n,
    )
    n_ddot = _dot(u_dot, v_dot) + _dot(u, v_ddot)
    u_ddot = (
        (v_ddot[0] - 2 * u_dot[0] * n_dot - u[0] * n_ddot) / n,
        (v_ddot[1] - 2 * u_dot[1] * n_dot - u[1] * n_ddot) / n,
        (v_ddot[2] - 2 * u_dot[2] * n_dot - u[2] * n_ddot) / n,
    )
    return u, u_dot, u_ddot


@law
def _transpose_times(A, B):
    """A^T B for matrices given by their columns, as rows."""
    return (
        (_dot(A[0], B[0]), _dot(A[0], B[1]), _dot(A[0], B[2])),
        (_dot(A[1], B[0]), _dot(A[1], B[1]), _dot(A[1], B[2])),
        (_dot(A[2], B[0]), _dot(A[2], B[1]), _dot(A[2], B[2])),
    )


@law
def _vee_skew(X):
    """vee((X - X^T)/2) of X given by its rows."""
    return (0.5 * (X[2][1] - X[1][2]), 0.5 * (X[0][2] - X[2][0]), 0.5 * (X[1][0] - X[0][1]))


@law
def _times(X, a):
    """X a for X given by its rows."""
    return _dot(X[0], a), _dot(X[1], a), _dot(X[2], a)


@law
def _force_derivatives(x, ref, js, e_x, e_v, F, f, R, W, v, k, source):
    """(F_dot, F_ddot) [N/s, N/s^2] of the desired force for the rates' ``source``."""
    if source == DESIRED_RATES_ZERO:
        zero = (0.0, 0.0, 0.0)
        return zero, zero
    m, g = v[V_MASS], v[V_GRAVITY]
    kx, kv, ki = k[K_X], k[K_V], k[K_I]
    if source == DESIRED_RATES_MODEL:
        # The model's acceleration and its derivative (R_dot e3 = R (Omega x e3)).
        b3 = R[2]
        b3_dot = (
            W[1] * R[0][0] + -W[0] * R[1][0],
            W[1] * R[0][1] + -W[0] * R[1][1],
            W[1] * R[0][2] + -W[0] * R[1][2],
        )
        ev_dot = (f * b3[0] / m - ref[6], f * b3[1] / m - ref[7], f * b3[2] / m - ref[8] - g)
        F_dot = (
            -kx * e_v[0] - kv * ev_dot[0] - ki * e_x[0] + m * js[0],
            -kx * e_v[1] - kv * ev_dot[1] - ki * e_x[1] + m * js[1],
            -kx * e_v[2] - kv * ev_dot[2] - ki * e_x[2] + m * js[2],
        )
        f_dot = _dot(F_dot, b3) + _dot(F, b3_dot)
        ev_ddot = (
            (f_dot * b3[0] + f * b3_dot[0]) / m - js[0],
            (f_dot * b3[1] + f * b3_dot[1]) / m - js[1],
            (f_dot * b3[2] + f * b3_dot[2]) / m - js[2],
        )
        return F_dot, (
            -kx * ev_dot[0] - kv * ev_ddot[0] - ki * e_v[0] + m * js[3],
            -kx * ev_dot[1] - kv * ev_ddot[1] - ki * e_v[1] + m * js[4],
            -kx * ev_dot[2] - kv * ev_ddot[2] - ki * e_v[2] + m * js[5],
        )
    # Flatness: only the terms known without the acceleration.
    return (
        (
            -kx * e_v[0] - ki * e_x[0] + m * js[0],
            -kx * e_v[1] - ki * e_x[1] + m * js[1],
            -kx * e_v[2] - ki * e_x[2] + m * js[2],
        ),
        (-ki * e_v[0] + m * js[3], -ki * e_v[1] + m * js[4], -ki * e_v[2] + m * js[5]),
    )


@law
def geometric_law(x, ref, yaw_ref, js, e_i, v, k, source):
    """Lee's law: (f [N], M [N m] (3-tuple), R_d's columns).

    x: the plant's kinematics view (18: p [m], v [m/s], R's columns, Omega
    [rad/s]; quad_drake.laws.rotation); ref: [p_d, v_d, a_d] (9); yaw_ref [rad] (b1c's
    heading, constant); js: [j_d (m/s^3), s_d (m/s^4)] (6), read unless
    source is DESIRED_RATES_ZERO (then Omega_d = Omega_d_dot = 0); e_i: the
    position-error integral [m s] (3); v: the vehicle vector; k: the gain
    vector (geometric_gains).
    """
    m, g = v[V_MASS], v[V_GRAVITY]
    kx, kv, ki, kR, kW = k[K_X], k[K_V], k[K_I], k[K_R], k[K_OMEGA]
    J = (v[V_IXX], v[V_IYY], v[V_IZZ])
    R = ((x[6], x[7], x[8]), (x[9], x[10], x[11]), (x[12], x[13], x[14]))
    W = (x[15], x[16], x[17])
    e_x = (x[0] - ref[0], x[1] - ref[1], x[2] - ref[2])
    e_v = (x[3] - ref[3], x[4] - ref[4], x[5] - ref[5])
    F = (
        -kx * e_x[0] - kv * e_v[0] - ki * e_i[0] + m * ref[6],
        -kx * e_x[1] - kv * e_v[1] - ki * e_i[1] + m * ref[7],
        -kx * e_x[2] - kv * e_v[2] - ki * e_i[2] + m * ref[8] + m * g,
    )
    f = _dot(F, R[2])
    b1c = (sm.cos(yaw_ref), sm.sin(yaw_ref), 0.0)
    F_dot, F_ddot = _force_derivatives(x, ref, js, e_x, e_v, F, f, R, W, v, k, source)
    b3d, b3d_dot, b3d_ddot = _normalized(F, F_dot, F_ddot)
    # b1c is constant (constant yaw reference).
    b2d, b2d_dot, b2d_ddot = _normalized(
        _cross(b3d, b1c), _cross(b3d_dot, b1c), _cross(b3d_ddot, b1c)
    )
    Rd = (_cross(b2d, b3d), b2d, b3d)
    e_R = _vee_skew(_transpose_times(Rd, R))  # vee(Rd^T R - R^T Rd)/2
    # Upside down, e_R vanishes (its error function's unstable critical point, and no
    # continuous law on SO(3) is global): beyond FLIP_ANGLE of tilt error a roll term
    # grows from 0 to 1 so that an upside-down vehicle rolls back, moving the unstable
    # equilibrium to a tilt error of about 158 deg off the roll axis (equations.md §10.4).
    flip = sm.max(0.0, -_dot(R[2], Rd[2]) - FLIP_COS) / (1.0 - FLIP_COS)
    e_R = (e_R[0] + flip, e_R[1], e_R[2])
    Wd_b, Wd_dot_b = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if source != DESIRED_RATES_ZERO:
        # b1d = b2d x b3d, differentiated twice.
        a, b = _cross(b2d_dot, b3d), _cross(b2d, b3d_dot)
        b1d_dot = (a[0] + b[0], a[1] + b[1], a[2] + b[2])
        a, b, c = _cross(b2d_ddot, b3d), _cross(b2d_dot, b3d_dot), _cross(b2d, b3d_ddot)
        b1d_ddot = (a[0] + 2.0 * b[0] + c[0], a[1] + 2.0 * b[1] + c[1], a[2] + 2.0 * b[2] + c[2])
        Wd = _vee_skew(_transpose_times(Rd, (b1d_dot, b2d_dot, b3d_dot)))
        # d/dt(Rd^T Rd_dot) = Rd_dot^T Rd_dot + Rd^T Rd_ddot, the first term symmetric.
        Wd_dot = _vee_skew(_transpose_times(Rd, (b1d_ddot, b2d_ddot, b3d_ddot)))
        # R^T Rd applied to the desired rates: in the body frame.
        RtRd = _transpose_times(R, Rd)
        Wd_b, Wd_dot_b = _times(RtRd, Wd), _times(RtRd, Wd_dot)
    e_W = (W[0] - Wd_b[0], W[1] - Wd_b[1], W[2] - Wd_b[2])
    gyro = _cross(W, (J[0] * W[0], J[1] * W[1], J[2] * W[2]))
    WxWd = _cross(W, Wd_b)
    M = (
        -kR * e_R[0] - kW * e_W[0] + gyro[0] - J[0] * (WxWd[0] - Wd_dot_b[0]),
        -kR * e_R[1] - kW * e_W[1] + gyro[1] - J[1] * (WxWd[1] - Wd_dot_b[1]),
        -kR * e_R[2] - kW * e_W[2] + gyro[2] - J[2] * (WxWd[2] - Wd_dot_b[2]),
    )
    return f, M, Rd


@law
def geometric_controller(x, ref, yaw_ref, js, e_i, v, k, source):
    """Everything the geometric controller outputs, and its integral's derivative (15-tuple).

    Arguments as geometric_law. Returns (w0..w3 [rad/s] from the
    desaturating mixer, U1 = f [N], U2 = M_x/l [N], U3 = M_y/l [N],
    U4 = M_z [N m] as requested, roll, pitch, yaw [rad] of R_d (ZYX), the
    mixer's clipping [(rad/s)^2], e_i_dot (3) [m]): e_i_dot = p - p_d,
    stopped while the mixer clips.
    """
    f, M, Rd = geometric_law(x, ref, yaw_ref, js, e_i, v, k, source)
    l = v[V_ARM]
    U2, U3, U4 = M[0] / l, M[1] / l, M[2]
    w0, w1, w2, w3, clipping = mix(f, U2, U3, U4, v, False)
    roll, pitch, yaw = euler_from_rotation(Rd)
    enabled = freeze(clipping, ROTOR_FREEZE_SCALE)
    return (
        w0,
        w1,
        w2,
        w3,
        f,
        U2,
        U3,
        U4,
        roll,
        pitch,
        yaw,
        clipping,
        (x[0] - ref[0]) * enabled,
        (x[1] - ref[1]) * enabled,
        (x[2] - ref[2]) * enabled,
    )
