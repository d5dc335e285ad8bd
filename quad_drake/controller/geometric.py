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
frozen while the mixer clips). R and Omega are read directly from the
plant's kinematics output (quad_drake.laws.rotation; for the Euler plants
R(eta) of §1.2 and Omega = W(eta)^-1 eta_dot of §1.4), so with the
quaternion plant (§10) no attitude is singular. The law, one source for
every scalar type: quad_drake.laws.geometric.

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
from quad_drake.controller.peer_ports import PeerControllerPorts
from quad_drake.laws.geometric import DERIVATIVE_SOURCES, geometric_controller, geometric_gains
from quad_drake.laws.layout import vehicle_vector
from quad_drake.params import QuadrotorParams

__all__ = [
    "GeometricConfig",
    "GeometricController",
    "GeometricController_",
    "GEOMETRIC_ATTITUDE_DERIVATIVES",
]

#: Sources of Omega_d, Omega_d_dot (module docstring): "flatness" (the
#: reference jerk and snap and the measured velocity error), "model" (Lee's
#: appendix, with the model's acceleration) or "zero".
GEOMETRIC_ATTITUDE_DERIVATIVES = tuple(DERIVATIVE_SOURCES)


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
                f"are {', '.join(GEOMETRIC_ATTITUDE_DERIVATIVES)}"
            )
        return self


@TemplateSystem.define("GeometricController_")
def GeometricController_(T):

    class Impl(PeerControllerPorts, LeafSystem_[T]):
        """Lee's geometric SE(3) tracking controller (module docstring).

        .. pydrake_system::

            name: GeometricController
            input_ports:
            - kinematics
            - reference
            - yaw_reference
            - reference_jerk_snap ("flatness" and "model" attitude derivatives)
            output_ports:
            - rotor_speeds
            - thrust_and_torques
            - attitude_reference

        - kinematics (18): the plant's kinematics output (position [m],
          velocity [m/s], R's columns, body rates [rad/s]): R directly, so
          any attitude is fine (100 deg pitch, upside down).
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

        def _construct(
            self,
            params: QuadrotorParams | None = None,
            config: GeometricConfig | None = None,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.config = (config or GeometricConfig()).validate()
            self._declare_peer_ports(
                T,
                geometric_controller,
                (
                    np.array(vehicle_vector(self.params)),
                    np.array(geometric_gains(self.config)),
                    DERIVATIVE_SOURCES[self.config.attitude_derivatives],
                ),
                jerk_snap=self.config.attitude_derivatives != "zero",
                integral=self.config.ki > 0,
                kinematics=True,
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.config, converter=converter)

    return Impl


GeometricController = GeometricController_[None]
