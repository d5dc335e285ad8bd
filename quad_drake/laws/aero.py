"""Rotor and body aerodynamics beyond the ideal thrust (docs/equations.md §11).

The model is RotorPy 3.0.0's ``Multirotor.compute_body_wrench`` with
``aero=True`` (Folk et al. 2023), term by term; the coefficients are the
``aero:`` block (quad_drake.params.AeroCoefficients, the vehicle vector's
V_AERO slots). Everything is in the body frame (x forward, y left, z up along
the thrust) and relative to the air, so a wind acts through v_body.
"""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import (
    A_DRAG_X,
    A_DRAG_Y,
    A_DRAG_Z,
    A_FLAP,
    A_LIFT,
    A_ROTOR_DRAG_AXIAL,
    A_ROTOR_DRAG_INPLANE,
    V_AERO,
    V_AERO_ON,
    V_ROTOR_X,
    V_ROTOR_Y,
)
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["aero_wrench", "rotor_aero_wrench", "loads", "AIRSPEED_SQUARED_FLOOR"]

# (m/s)^2: the smallest normal IEEE-754 binary64 number (sys.float_info.min). The parasitic
# drag's |v| is sqrt(max(|v|^2, this)): identical to sqrt(|v|^2) whenever |v|^2 is a normal
# double (|v| >= 1.5e-154 m/s, below which |v|^2 has already lost precision to underflow),
# and it keeps sqrt away from 0, whose derivative (inf) would turn the AutoDiffXd gradient of
# |v| v at v = 0 into inf * 0 = NaN. No branch, so symbolic Expressions pass through too.
AIRSPEED_SQUARED_FLOOR = 2.2250738585072014e-308


@law
def rotor_aero_wrench(vx, vy, vz, p, q, r, x, y, w, k_d, k_z, k_h, k_flap):
    """One rotor's aerodynamic wrench about the centre of mass, body frame (F, M) 6-tuple.

    The hub at r_i = (x, y, 0) [m] moves through the air at v_i = v_body + W x r_i [m/s];
    the rotor turns at w [rad/s]. Translational lift k_h (v_ix^2 + v_iy^2) e_z, rotor drag
    H = -w diag(k_d, k_d, k_z) v_i, both acting at the hub, and the blade-flapping moment
    -k_flap w (v_i x e_z).
    """
    # v_i = v + W x r_i with r_i = (x, y, 0).
    ux = vx - r * y
    uy = vy + r * x
    uz = vz + p * y - q * x
    fx = -w * k_d * ux
    fy = -w * k_d * uy
    fz = k_h * (ux * ux + uy * uy) - w * k_z * uz
    # r_i x F_i + M_flap, with v_i x e_z = (v_iy, -v_ix, 0).
    mx = y * fz - k_flap * w * uy
    my = -x * fz + k_flap * w * ux
    mz = x * fy - y * fx
    return fx, fy, fz, mx, my, mz


@law
def aero_wrench(v_body, W, w0, w1, w2, w3, v):
    """The aerodynamic body wrench (F_x, F_y, F_z [N], M_x, M_y, M_z [N m]) beyond the ideal
    thrust Kf w_i^2 e_z and the yaw reaction torques.

    v_body: the body's velocity relative to the air, R^T (v_world - wind_world), body frame
    [m/s]; W: body rates [rad/s]; w0..w3: rotor speeds [rad/s] in the airframe's rotor order;
    v: the vehicle vector (quad_drake.laws.layout; hubs V_ROTOR_X/Y, coefficients V_AERO).
    The rotors' terms are rotor_aero_wrench's; the body adds the parasitic drag
    D = -|v_body| diag(c_Dx, c_Dy, c_Dz) v_body at the centre of mass.
    """
    vx, vy, vz = v_body[0], v_body[1], v_body[2]
    p, q, r = W[0], W[1], W[2]
    k_d, k_z = v[V_AERO + A_ROTOR_DRAG_INPLANE], v[V_AERO + A_ROTOR_DRAG_AXIAL]
    k_h, k_flap = v[V_AERO + A_LIFT], v[V_AERO + A_FLAP]
    a = rotor_aero_wrench(
        vx, vy, vz, p, q, r, v[V_ROTOR_X], v[V_ROTOR_Y], w0, k_d, k_z, k_h, k_flap
    )
    b = rotor_aero_wrench(
        vx, vy, vz, p, q, r, v[V_ROTOR_X + 1], v[V_ROTOR_Y + 1], w1, k_d, k_z, k_h, k_flap
    )
    c = rotor_aero_wrench(
        vx, vy, vz, p, q, r, v[V_ROTOR_X + 2], v[V_ROTOR_Y + 2], w2, k_d, k_z, k_h, k_flap
    )
    d = rotor_aero_wrench(
        vx, vy, vz, p, q, r, v[V_ROTOR_X + 3], v[V_ROTOR_Y + 3], w3, k_d, k_z, k_h, k_flap
    )
    speed = sm.sqrt(sm.max(vx * vx + vy * vy + vz * vz, AIRSPEED_SQUARED_FLOOR))
    return (
        a[0] + b[0] + c[0] + d[0] - speed * (v[V_AERO + A_DRAG_X] * vx),
        a[1] + b[1] + c[1] + d[1] - speed * (v[V_AERO + A_DRAG_Y] * vy),
        a[2] + b[2] + c[2] + d[2] - speed * (v[V_AERO + A_DRAG_Z] * vz),
        a[3] + b[3] + c[3] + d[3],
        a[4] + b[4] + c[4] + d[4],
        a[5] + b[5] + c[5] + d[5],
    )


@law
def loads(R, velocity, air, W, w0, w1, w2, w3, dist, v):
    """The loads on the body beyond the ideal rotors: the disturbance plus, when the vehicle
    has aerodynamic coefficients (V_AERO_ON), aero_wrench. A 6-tuple: world force [N], body
    torque [N m].

    R: body to world, as its columns; velocity: the body's [m/s] and air: the wind's
    [m/s], world frame; W: body rates [rad/s]; w0..w3: rotor speeds [rad/s]; dist: the
    disturbance input (world force, body torque); v: the vehicle vector.
    """
    if v[V_AERO_ON] == 0:
        return dist[0], dist[1], dist[2], dist[3], dist[4], dist[5]
    ux, uy, uz = velocity[0] - air[0], velocity[1] - air[1], velocity[2] - air[2]
    # R^T u: the airspeed in the body frame.
    v_body = (
        R[0][0] * ux + R[0][1] * uy + R[0][2] * uz,
        R[1][0] * ux + R[1][1] * uy + R[1][2] * uz,
        R[2][0] * ux + R[2][1] * uy + R[2][2] * uz,
    )
    a = aero_wrench(v_body, W, w0, w1, w2, w3, v)
    return (
        dist[0] + R[0][0] * a[0] + R[1][0] * a[1] + R[2][0] * a[2],
        dist[1] + R[0][1] * a[0] + R[1][1] * a[1] + R[2][1] * a[2],
        dist[2] + R[0][2] * a[0] + R[1][2] * a[1] + R[2][2] * a[2],
        dist[3] + a[3],
        dist[4] + a[4],
        dist[5] + a[5],
    )
