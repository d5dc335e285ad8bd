"""LQR peer controller: a gain designed on the plant's own hover linearization.

Design (``design_lqr``): Drake's ``Linearize`` of ``QuadrotorPlant(params)`` at
hover (position 0, level, yaw 0, every rotor at the hover speed, the
disturbance input fixed to zero) gives x_dot = A dx + B dw with the 12-state
of quad_drake.plant and the rotor speeds w [rad/s] as input. Three integral
states xi (xi_dot = p - p_ref [m]) are appended (LQI): the augmented model is

    z = [dx; xi],   A_aug = [[A, 0], [C, 0]],   B_aug = [B; 0],   C = [I3 0 0 0],

and ``LinearQuadraticRegulator(A_aug, B_aug, Q, R)`` gives K (4 x 15). With
``integral_weight = 0`` the integral columns are dropped and K (4 x 12) is
the plain LQR of (A, B); the integral then removes no constant disturbance.

Law (quad_drake.laws.lqr.lqr_controller, one source for every scalar type):

    w = w_ff - K [dx; xi],    dx = x - x_ref

- x_ref = [p_ref, phi_ref, theta_ref, psi_ref, v_ref, phi_ref', theta_ref', 0]:
  the attitude that produces the reference acceleration (the exact solution
  of docs/equations.md §3 with no limits, at the yaw reference) and, in
  "flatness" mode, its rate from the reference jerk; the yaw rate reference
  is zero (the yaw reference is a constant input).
- w_ff: the rotor speeds for the thrust U1 = m |a_ref + g e_z| [N] (and, in
  "flatness" mode, the small-angle roll and pitch torque feed-forwards
  l U2 = Ixx phi_ref'', l U3 = Iyy theta_ref'' from the reference snap).
- The linearization is at yaw 0. At any yaw psi the hover dynamics are the
  same in the frame turned by psi about z, so position, velocity and
  integral errors are rotated by R_z(-psi) (psi measured) before K applies;
  this changes nothing at yaw 0 and keeps the gain valid at any heading.
- The requested speeds go through Eq. 10 (thrust and torques, squares taken
  with their sign) and the project's desaturating mixer (docs/equations.md
  §3.1), exactly as the backstepping controller meets the rotor limits;
  within the limits the mixer returns the requested speeds unchanged.
- Anti-windup: the integrals stop while the mixer clips (conditional
  integration, as in docs/equations.md §3.2).
"""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import LinearQuadraticRegulator
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.primitives import Linearize
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.config import ConfigError, check_nonnegative, check_positive
from quad_drake.controller.peer_ports import PeerControllerPorts
from quad_drake.laws.layout import vehicle_vector
from quad_drake.laws.lqr import lqr_controller
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant

__all__ = [
    "LqrConfig",
    "LqrDesign",
    "LqrController",
    "LqrController_",
    "design_lqr",
    "linearize_plant_for_lqr",
    "LQR_FEEDFORWARDS",
]

#: Reference feed-forwards: "acceleration" (attitude and thrust for a_ref),
#: "flatness" (that, plus attitude rates from jerk and torques from snap).
LQR_FEEDFORWARDS = ("acceleration", "flatness")


@dataclass
class LqrConfig:
    """Weights of the LQR cost integral of (z^T Q z + dw^T R dw) dt, and the feed-forward.

    Q is diagonal: each weight is 1 / (acceptable deviation)^2 in the unit
    named, and R = rotor_speed_weight I. The defaults were picked on the
    linear closed loop (A_aug - B_aug K) from a small grid: a 1 m step in x
    overshoots by about 10 % and peaks at 44 rad/s of rotor deviation (no
    rotor limit reached from hover, 203.7 + 44 < 260 rad/s), the slowest
    closed-loop pole is -0.18 1/s (the integral mode) and the least damped
    has damping 0.49. Heavier integral weights settle faster but overshoot
    more (position 100, velocity 10, integral 100, rotor 0.01: 29 % and the
    rotors at their limits in the 1 m step). Stiffer weights (position 3000,
    velocity 100, integral 100, rotor 0.01) track the paper mission to
    0.19 cm instead of 1.05 cm and hold a 1 N force to 11.9 cm instead of
    35.2 cm, but tilt the vehicle to 68 deg in the 1 m step, since nothing
    in the law limits the tilt (the backstepping solver stops at 35 deg).
    """

    position_weight: float = 300.0  # 1/m^2 on x, y, z errors
    roll_pitch_weight: float = 10.0  # 1/rad^2 on roll and pitch errors
    yaw_weight: float = 100.0  # 1/rad^2 on the yaw error
    velocity_weight: float = 30.0  # 1/(m/s)^2 on velocity errors
    euler_rate_weight: float = 1.0  # 1/(rad/s)^2 on Euler-rate errors
    integral_weight: float = 10.0  # 1/(m s)^2 on the position-error integrals; 0: no LQI
    rotor_speed_weight: float = 0.1  # 1/(rad/s)^2 on each rotor's deviation from hover
    feedforward: str = "flatness"  # one of LQR_FEEDFORWARDS

    def validate(self, name: str = "lqr") -> "LqrConfig":
        """Raises ConfigError (a ValueError) naming the first bad field and value."""
        for field_name in (
            "position_weight",
            "roll_pitch_weight",
            "yaw_weight",
            "velocity_weight",
            "euler_rate_weight",
            "rotor_speed_weight",
        ):
            check_positive(name, field_name, getattr(self, field_name))
        check_nonnegative(name, "integral_weight", self.integral_weight)
        if self.feedforward not in LQR_FEEDFORWARDS:
            raise ConfigError(
                f"{name}.feedforward = {self.feedforward!r}: valid values are "
                f"{', '.join(LQR_FEEDFORWARDS)}"
            )
        return self

    @property
    def integral(self) -> bool:
        """Whether the design has the three position-error integrals (LQI)."""
        return self.integral_weight > 0

    def state_weights(self) -> np.ndarray:
        """The diagonal of Q: 12 plant-state weights, then 3 integral weights (LQI only)."""
        q = (
            [self.position_weight] * 3
            + [self.roll_pitch_weight] * 2
            + [self.yaw_weight]
            + [self.velocity_weight] * 3
            + [self.euler_rate_weight] * 3
        )
        if self.integral:
            q += [self.integral_weight] * 3
        return np.array(q, float)


@dataclass
class LqrDesign:
    """What the gain was computed from: x_dot = A dx + B dw at hover, and K, S."""

    A: np.ndarray  # (12, 12) the plant's hover linearization
    B: np.ndarray  # (12, 4) per rotor speed [rad/s]
    A_aug: np.ndarray  # (n, n): A, with the integrals appended when LQI
    B_aug: np.ndarray  # (n, 4)
    Q: np.ndarray  # (n, n)
    R: np.ndarray  # (4, 4)
    K: np.ndarray  # (4, n) rad/s per unit of state
    S: np.ndarray  # (n, n) the Riccati solution
    hover_rotor_speeds: np.ndarray  # (4,) rad/s


def linearize_plant_for_lqr(params: QuadrotorParams) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of QuadrotorPlant(params) at hover (Drake's Linearize, AutoDiffXd).

    Position 0, level, yaw 0, at rest; rotor speeds at the hover speed are
    the input; the disturbance input is fixed to zero.
    """
    plant = QuadrotorPlant(params)
    context = plant.CreateDefaultContext()
    context.SetContinuousState(np.zeros(12))
    plant.rotor_speeds_input_port.FixValue(context, plant.hover_rotor_speeds())
    plant.disturbance_input_port.FixValue(context, np.zeros(6))
    lin = Linearize(
        plant,
        context,
        input_port_index=plant.rotor_speeds_input_port.get_index(),
        output_port_index=plant.state_output_port.get_index(),
        equilibrium_check_tolerance=1e-9,
    )
    return lin.A(), lin.B()


def design_lqr(params: QuadrotorParams, config: LqrConfig) -> LqrDesign:
    """The LQR (or LQI) gain of the module docstring for ``params`` and ``config``."""
    A, B = linearize_plant_for_lqr(params)
    if config.integral:
        C = np.zeros((3, 12))
        C[:, :3] = np.eye(3)
        A_aug = np.block([[A, np.zeros((12, 3))], [C, np.zeros((3, 3))]])
        B_aug = np.vstack([B, np.zeros((3, 4))])
    else:
        A_aug, B_aug = A, B
    Q = np.diag(config.state_weights())
    R = config.rotor_speed_weight * np.eye(4)
    K, S = LinearQuadraticRegulator(A_aug, B_aug, Q, R)
    return LqrDesign(
        A=A,
        B=B,
        A_aug=A_aug,
        B_aug=B_aug,
        Q=Q,
        R=R,
        K=np.asarray(K),
        S=np.asarray(S),
        hover_rotor_speeds=np.full(4, params.hover_rotor_speed()),
    )


@TemplateSystem.define("LqrController_")
def LqrController_(T):

    class Impl(PeerControllerPorts, LeafSystem_[T]):
        """LQR (LQI) tracking controller on the hover linearization (module docstring).

        .. pydrake_system::

            name: LqrController
            input_ports:
            - state
            - reference
            - yaw_reference
            - reference_jerk_snap ("flatness" feed-forward only)
            output_ports:
            - rotor_speeds
            - thrust_and_torques
            - attitude_reference

        - state (12): the plant's state (m, rad, m/s, rad/s).
        - reference (9): desired position [m], velocity [m/s], acceleration [m/s^2].
        - yaw_reference (1): desired yaw [rad].
        - reference_jerk_snap (6): desired jerk [m/s^3] and snap [m/s^4].
        - rotor_speeds (4): omega_1..4 [rad/s] from the desaturating mixer,
          within the params' rotor limits.
        - thrust_and_torques (4): U1 [N], U2 [N], U3 [N], U4 [N m] (Eq. 10)
          of the requested rotor speeds, before the mixer meets the limits.
        - attitude_reference (3): roll, pitch, yaw [rad] of the reference
          state x_ref (the attitude that produces the reference acceleration).

        State: the three position-error integrals xi [m s] (world frame),
        none when config.integral_weight = 0.
        Attributes: ``design`` (an LqrDesign: A, B, Q, R, K), ``K``, ``config``.
        """

        def _construct(
            self,
            params: QuadrotorParams | None = None,
            config: LqrConfig | None = None,
            *,
            design: LqrDesign | None = None,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.config = (config or LqrConfig()).validate()
            # A converted copy reuses the float design: Riccati runs once.
            self.design = design if design is not None else design_lqr(self.params, self.config)
            self.K = self.design.K
            flatness = self.config.feedforward == "flatness"
            self._declare_peer_ports(
                T,
                lqr_controller,
                (
                    np.ascontiguousarray(self.K, dtype=float),
                    np.array(vehicle_vector(self.params)),
                    int(flatness),
                ),
                jerk_snap=flatness,
                integral=self.config.integral,
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(
                self, other.params, other.config, design=other.design, converter=converter
            )

    return Impl


LqrController = LqrController_[None]
