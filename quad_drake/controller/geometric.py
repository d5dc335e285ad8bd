"""Geometric tracking controller on SE(3) (Lee, Leok, McClamroch, CDC 2010).

T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking control of a
quadrotor UAV on SE(3)", 49th IEEE CDC, 2010 ("Lee"; Eq. N is theirs). Lee's
world and body z axes point down; here both point up (docs/equations.md
§1.1), so the thrust is +f R e3 and gravity -m g e3, and the laws read

    e_x = p - p_d,  e_v = v - v_d,  e_i = integral of e_x dt          [m, m/s, m s]
    F_d = -kx e_x - kv e_v - ki e_i + m g e3 + m a_d                   [N]  (Lee 12, 15)
    f   = F_d . R e3                                                   [N]  (Lee 15)
    b3d = F_d/|F_d|,  b2d = b3d x b1c/|b3d x b1c|,  b1d = b2d x b3d,
    b1c = (cos psi_d, sin psi_d, 0),  R_d = [b1d b2d b3d]                   (Lee 11, 13)
    e_R = vee(R_d^T R - R^T R_d)/2,   e_Omega = Omega - R^T R_d Omega_d      (Lee 10, 11)
    M   = -kR e_R - kOmega e_Omega + Omega x J Omega
          - J (hat(Omega) R^T R_d Omega_d - R^T R_d Omega_d_dot)     [N m] (Lee 16)

with ki = 0 giving Lee's law exactly (the integral is this module's option,
frozen while the mixer clips). R is built from the plant's ZYX Euler angles
(docs/equations.md §1.2) and Omega = W(eta)^-1 eta_dot (§1.4), the
conversions of quad_drake.plant.

Omega_d and Omega_d_dot come from differentiating R_d twice (the yaw
reference is a constant input, so psi_d_dot = psi_d_ddot = 0), with F_d_dot
and F_d_ddot from one of (``attitude_derivatives``):

- "flatness" (default, needs_jerk_snap = True): F_d_dot = m j_d - kx e_v -
  ki e_x and F_d_ddot = m s_d - ki e_v, the terms known from the reference
  jerk j_d and snap s_d and the measured state. The terms with the
  acceleration error (kv e_v_dot, kx e_v_dot, kv e_v_ddot) are left out, so
  an unmodelled force biases nothing: with ki = 0 and a constant force F_w
  the vehicle settles at e_x = F_w/kx exactly.
- "model" (needs_jerk_snap = True): Lee's appendix, all terms, the
  acceleration being the model's a = f R e3/m - g e3 and its derivative
  through f_dot and R_dot = R hat(Omega). Without disturbance the hover loop
  then splits exactly into Lee's error systems (the closed-loop eigenvalues
  are the roots of m s^3 + kv s^2 + kx s + ki and J s^2 + kOmega s + kR),
  but an unmodelled force makes the model's acceleration wrong and leaves a
  steady attitude offset (and, with ki = 0, a position offset other than
  F_w/kx: 0.212 m instead of 0.118 m for 1 N).
- "zero": Omega_d = Omega_d_dot = 0, no jerk/snap input.

The rotors' gyroscopic torque (docs/equations.md §1.4, Jr Omega_r) is not
compensated: Jr = 6e-5 kg m^2 and Omega_r = w1 - w2 + w3 - w4 stays near
zero while the yaw torque is small, so it is a small unmodelled torque.
f and M become rotor speeds through the project's desaturating mixer
(docs/equations.md §3.1), with U1 = f, U2 = M_x/l, U3 = M_y/l, U4 = M_z.
"""


from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.config import ConfigError, check_nonnegative, check_positive
from quad_drake.controller.mixer import mix
from quad_drake.controller.peer_ports import PeerControllerPorts
from quad_drake.params import QuadrotorParams
from quad_drake.plant import inverse_euler_rate_map
from quad_drake.scalar_math import DRAKE_MATH, scalar_math

__all__ = ["GeometricConfig", "GeometricController", "GeometricController_",
           "GEOMETRIC_ATTITUDE_DERIVATIVES", "rotation_from_euler", "body_rates",
           "euler_from_rotation", "geometric_law"]

#: Sources of Omega_d, Omega_d_dot (module docstring): "flatness" (the
#: reference jerk and snap and the measured velocity error), "model" (Lee's
#: appendix, with the model's acceleration) or "zero".
GEOMETRIC_ATTITUDE_DERIVATIVES = ("flatness", "model", "zero")


@dataclass
class GeometricConfig:
    """Gains of Lee's geometric controller for the OS4 vehicle (m = 0.53 kg, J ~ 6e-3 kg m^2).

    The defaults give, at hover, translational error dynamics
    m s^3 + kv s^2 + kx s + ki with poles -5.09, -2.43 and -0.49 1/s
    (kx/m = 16 1/s^2, kv/m = 8 1/s, ki/m = 6 1/s^3) and roll/pitch error
    dynamics Ixx s^2 + kOmega s + kR with a double pole at -20 1/s:
    critically damped at 20 rad/s, near the backstepping attitude loop
    (c = 25); yaw (Izz) then has poles -11.1 +- 9.9j 1/s. In "model" mode
    these are exactly the closed-loop hover eigenvalues (a test checks it);
    "flatness" couples tilt and horizontal motion (hover eigenvalues with
    the defaults: slowest -0.486 1/s, least damped -3.56 +- 9.48j 1/s).
    """

    kx: float = 8.48  # N/m, position error gain (16 m)
    kv: float = 4.24  # N s/m, velocity error gain (8 m)
    kR: float = 2.4912  # N m/rad, attitude error gain (400 Ixx)
    kOmega: float = 0.24912  # N m s/rad, angular-velocity error gain (40 Ixx)
    ki: float = 3.18  # N/(m s), position-error integral gain (6 m); 0 is Lee's law
    attitude_derivatives: str = "flatness"  # one of GEOMETRIC_ATTITUDE_DERIVATIVES

    def validate(self, name: str = "geometric") -> "GeometricConfig":
        """Raises ConfigError (a ValueError) naming the first bad field and value."""
        for field_name in ("kx", "kv", "kR", "kOmega"):
            check_positive(name, field_name, getattr(self, field_name))
        check_nonnegative(name, "ki", self.ki)
        if self.attitude_derivatives not in GEOMETRIC_ATTITUDE_DERIVATIVES:
            raise ConfigError(
                f"{name}.attitude_derivatives = {self.attitude_derivatives!r}: valid values "
                f"are {', '.join(GEOMETRIC_ATTITUDE_DERIVATIVES)}")
        return self


# ---- small 3-vector algebra on lists, for any scalar type -----------------------------
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _lin(*terms):
    """sum of c_k v_k for (c_k, v_k) pairs."""
    return [sum((c * v[i] for c, v in terms), 0.0) for i in range(3)]


def _normalized(v, v_dot, v_ddot, sm):
    """u = v/|v| and its first two time derivatives."""
    n = sm.sqrt(_dot(v, v))
    u = [x / n for x in v]
    n_dot = _dot(u, v_dot)
    u_dot = [(v_dot[i] - u[i] * n_dot) / n for i in range(3)]
    n_ddot = _dot(u_dot, v_dot) + _dot(u, v_ddot)
    u_ddot = [(v_ddot[i] - 2 * u_dot[i] * n_dot - u[i] * n_ddot) / n for i in range(3)]
    return u, u_dot, u_ddot


def _columns_T_times(A_cols, B_cols):
    """A^T B for matrices given by their columns."""
    return [[_dot(A_cols[i], B_cols[j]) for j in range(3)] for i in range(3)]


def _vee_skew(X):
    """vee((X - X^T)/2)."""
    return [0.5 * (X[2][1] - X[1][2]), 0.5 * (X[0][2] - X[2][0]), 0.5 * (X[1][0] - X[0][1])]


def rotation_from_euler(roll, pitch, yaw, sm=DRAKE_MATH):
    """R = R_z(yaw) R_y(pitch) R_x(roll) (docs/equations.md §1.2) as its three columns."""
    cf, sf = sm.cos(roll), sm.sin(roll)
    ct, st = sm.cos(pitch), sm.sin(pitch)
    cp, sp = sm.cos(yaw), sm.sin(yaw)
    return [[ct * cp, ct * sp, -st],
            [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
            [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct]]


def body_rates(state, sm=DRAKE_MATH):
    """Omega = (p, q, r) [rad/s] from the 12-state: W(eta)^-1 eta_dot (docs/equations.md §1.4)."""
    phi, theta = state[3], state[4]
    return list(inverse_euler_rate_map(sm.cos(phi), sm.sin(phi), sm.cos(theta), sm.sin(theta),
                                       *state[9:12]))


def euler_from_rotation(R_cols, sm=DRAKE_MATH):
    """(roll, pitch, yaw) [rad] of a rotation given by its columns (ZYX, |pitch| <= pi/2)."""
    b1, b2, b3 = R_cols
    pitch = sm.asin(sm.min(sm.max(-b1[2], -1.0), 1.0))
    return sm.atan2(b2[2], b3[2]), pitch, sm.atan2(b1[1], b1[0])


def geometric_law(state, reference, yaw_ref, jerk_snap, e_i, params: QuadrotorParams,
                  config: GeometricConfig, sm=DRAKE_MATH):
    """Lee's law (module docstring): (f [N], M [N m] (3,), R_d's columns).

    state: the plant's 12-state; reference: [p_d, v_d, a_d] (9); yaw_ref
    [rad]; jerk_snap: [j_d (m/s^3), s_d (m/s^4)] or None (Omega_d = 0);
    e_i: the position-error integral [m s] (3).
    """
    m, g = params.mass, params.gravity
    kx, kv, ki, kR, kW = config.kx, config.kv, config.ki, config.kR, config.kOmega
    J = (params.Ixx, params.Iyy, params.Izz)
    R = rotation_from_euler(state[3], state[4], state[5], sm)
    W = body_rates(state, sm)
    e_x = [state[i] - reference[i] for i in range(3)]
    e_v = [state[6 + i] - reference[3 + i] for i in range(3)]
    a_d = reference[6:9]
    F = [-kx * e_x[i] - kv * e_v[i] - ki * e_i[i] + m * a_d[i] for i in range(3)]
    F[2] = F[2] + m * g
    b3 = R[2]
    f = _dot(F, b3)
    yaw_c, yaw_s = sm.cos(yaw_ref), sm.sin(yaw_ref)
    b1c = [yaw_c, yaw_s, 0.0]
    if jerk_snap is None:
        zero = [0.0, 0.0, 0.0]
        F_dot = F_ddot = zero
    elif config.attitude_derivatives == "model":
        j_d, s_d = jerk_snap[0:3], jerk_snap[3:6]
        # The model's acceleration and its derivative (R_dot e3 = R (Omega x e3)).
        b3_dot = _lin((W[1], R[0]), (-W[0], R[1]))
        ev_dot = [f * b3[i] / m - a_d[i] for i in range(3)]
        ev_dot[2] = ev_dot[2] - g
        F_dot = [-kx * e_v[i] - kv * ev_dot[i] - ki * e_x[i] + m * j_d[i] for i in range(3)]
        f_dot = _dot(F_dot, b3) + _dot(F, b3_dot)
        ev_ddot = [(f_dot * b3[i] + f * b3_dot[i]) / m - j_d[i] for i in range(3)]
        F_ddot = [-kx * ev_dot[i] - kv * ev_ddot[i] - ki * e_v[i] + m * s_d[i]
                  for i in range(3)]
    else:  # "flatness": only the terms known without the acceleration
        j_d, s_d = jerk_snap[0:3], jerk_snap[3:6]
        F_dot = [-kx * e_v[i] - ki * e_x[i] + m * j_d[i] for i in range(3)]
        F_ddot = [-ki * e_v[i] + m * s_d[i] for i in range(3)]
    b3d, b3d_dot, b3d_ddot = _normalized(F, F_dot, F_ddot, sm)
    # b1c is constant (constant yaw reference).
    b2d, b2d_dot, b2d_ddot = _normalized(_cross(b3d, b1c), _cross(b3d_dot, b1c),
                                         _cross(b3d_ddot, b1c), sm)
    b1d = _cross(b2d, b3d)
    Rd = [b1d, b2d, b3d]
    RtRd = _columns_T_times(R, Rd)
    e_R = _vee_skew(_columns_T_times(Rd, R))  # vee(Rd^T R - R^T Rd)/2
    if jerk_snap is None:
        Wd_b = Wd_dot_b = [0.0, 0.0, 0.0]
    else:
        b1d_dot = _lin((1.0, _cross(b2d_dot, b3d)), (1.0, _cross(b2d, b3d_dot)))
        b1d_ddot = _lin((1.0, _cross(b2d_ddot, b3d)), (2.0, _cross(b2d_dot, b3d_dot)),
                        (1.0, _cross(b2d, b3d_ddot)))
        Wd = _vee_skew(_columns_T_times(Rd, [b1d_dot, b2d_dot, b3d_dot]))
        # d/dt(Rd^T Rd_dot) = Rd_dot^T Rd_dot + Rd^T Rd_ddot, the first term symmetric.
        Wd_dot = _vee_skew(_columns_T_times(Rd, [b1d_ddot, b2d_ddot, b3d_ddot]))
        # R^T Rd applied to the desired rates: in the body frame.
        Wd_b = [sum(RtRd[i][j] * Wd[j] for j in range(3)) for i in range(3)]
        Wd_dot_b = [sum(RtRd[i][j] * Wd_dot[j] for j in range(3)) for i in range(3)]
    e_W = [W[i] - Wd_b[i] for i in range(3)]
    JW = [J[i] * W[i] for i in range(3)]
    gyro = _cross(W, JW)
    WxWd = _cross(W, Wd_b)
    M = [-kR * e_R[i] - kW * e_W[i] + gyro[i] - J[i] * (WxWd[i] - Wd_dot_b[i])
         for i in range(3)]
    return f, M, Rd


@TemplateSystem.define("GeometricController_")
def GeometricController_(T):

    class Impl(PeerControllerPorts, LeafSystem_[T]):
        """Lee's geometric SE(3) tracking controller (module docstring).

        .. pydrake_system::

            name: GeometricController
            input_ports:
            - state
            - reference
            - yaw_reference
            - reference_jerk_snap ("flatness" and "model" attitude derivatives)
            output_ports:
            - rotor_speeds
            - thrust_and_torques
            - attitude_reference

        - state (12): the plant's state (m, rad, m/s, rad/s).
        - reference (9): desired position [m], velocity [m/s], acceleration [m/s^2].
        - yaw_reference (1): desired yaw [rad] (b1c's heading).
        - reference_jerk_snap (6): desired jerk [m/s^3] and snap [m/s^4].
        - rotor_speeds (4): omega_1..4 [rad/s] from the desaturating mixer,
          within the params' rotor limits.
        - thrust_and_torques (4): U1 = f [N], U2 = M_x/l [N], U3 = M_y/l [N],
          U4 = M_z [N m] as requested (before the mixer meets the limits).
        - attitude_reference (3): roll, pitch, yaw [rad] (ZYX) of R_d.

        State: the position-error integral e_i [m s] (3), frozen while the
        mixer clips; none when ki = 0 (Lee's law).
        """

        def _construct(self, params: QuadrotorParams | None = None,
                       config: GeometricConfig | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.config = (config or GeometricConfig()).validate()
            self._sm = scalar_math(T)
            self._declare_peer_ports(jerk_snap=self.config.attitude_derivatives != "zero",
                                     integral=self.config.ki > 0)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.config, converter=converter)

        def _calc_law(self, context, value):
            sm = self._sm
            js = self._jerk_snap(context)
            e_i = self._integrals(context) or (0.0, 0.0, 0.0)
            f, M, Rd = geometric_law(self.state_input_port.Eval(context).tolist(),
                                     self.reference_input_port.Eval(context).tolist(),
                                     self.yaw_reference_input_port.Eval(context)[0], js, e_i,
                                     self.params, self.config, sm)
            l = self.params.arm_length
            request = (f, M[0] / l, M[1] / l, M[2])
            omega, clipping = mix(request, self.params, mode="desaturating")
            value.set_value((omega, np.array(request), np.array(euler_from_rotation(Rd, sm)),
                             clipping))

    return Impl


GeometricController = GeometricController_[None]
