"""Rotational integral backstepping loop (equations.md §2.2)."""

import numpy as np
from pydrake.math import atan2, cos, sin
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.controller.mixer import ROTOR_FREEZE_SCALE, integration_enabled, mix
from quad_drake.params import QuadrotorParams
from quad_drake.plant import body_rates_from_euler_rates, euler_rate_coupling

__all__ = ["AttitudeLoop", "AttitudeLoop_", "attitude_errors", "attitude_law", "wrap_angle"]

# Fixed-point passes for the rotor speed sum Omega_r inside the gyroscopic
# compensation (it depends on the torques being computed, §2.2). From
# Omega_r = 0, two passes leave an error of ~1e-13 rad/s near hover and up to
# ~1e-3 rad/s at 0.6 rad / 2 rad/s states (a residual torque of order
# Jr * 1e-3 * 2 ~ 1e-7 N m, far below anything the loop responds to).
_GYRO_PASSES = 2


def wrap_angle(angle):
    """angle wrapped to (-pi, pi] [rad], for any scalar type."""
    return atan2(sin(angle), cos(angle))


def attitude_errors(state, reference) -> np.ndarray:
    """(e1, e3, e5): desired minus measured roll, pitch, wrapped yaw [rad]."""
    return np.array([reference[0] - state[3], reference[1] - state[4],
                     wrap_angle(reference[2] - state[5])])


def _desired_euler_accelerations(state, errors, derivatives, chi, gains):
    """nu = desired (roll, pitch, yaw) accelerations [rad/s^2], §2.1 (*) per axis."""
    nu = []
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        c_a, c_b, lam = gains.channel(axis)
        e_a = errors[i]
        e_b = c_a * e_a + derivatives[i] + lam * chi[i] - state[9 + i]
        nu.append(derivatives[3 + i] + (1 - c_a * c_a + lam) * e_a + (c_a + c_b) * e_b
                  - c_a * lam * chi[i])
    return nu


def _torques_exact(state, nu, omega_r, params: QuadrotorParams, gyro: bool):
    """tau = J (W^-1 nu + d/dt(W^-1) eta_dot) + Omega x J Omega - Jr Omega_r (q, -p, 0).

    The exact inversion of the plant's Euler-angle dynamics (§2.2 "exact
    variant"); returns (U2 [N], U3 [N], U4 [N m]).
    """
    phi, theta, euler_rates = state[3], state[4], state[9:12]
    Ix, Iy, Iz, Jr = params.Ixx, params.Iyy, params.Izz, params.Jr
    p, q, r = body_rates_from_euler_rates(phi, theta, euler_rates)
    # Omega_dot wanted = W^-1 nu + d/dt(W^-1) eta_dot.
    w0, w1, w2 = body_rates_from_euler_rates(phi, theta, nu)
    c0, c1, c2 = euler_rate_coupling(phi, theta, euler_rates)
    dp, dq, dr = w0 + c0, w1 + c1, w2 + c2
    tx = Ix * dp - (Iy - Iz) * q * r
    ty = Iy * dq - (Iz - Ix) * p * r
    tz = Iz * dr - (Ix - Iy) * p * q
    if gyro:
        tx = tx - Jr * omega_r * q
        ty = ty + Jr * omega_r * p
    return tx / params.arm_length, ty / params.arm_length, tz


def _torques_small_angle(state, nu, omega_r, params: QuadrotorParams, gyro: bool):
    """Eq. 12 (corrected): cancels the small-angle model of §1.5 with Omega ~ eta_dot."""
    dphi, dtheta, dpsi = state[9], state[10], state[11]
    Ix, Iy, Iz, Jr, l = params.Ixx, params.Iyy, params.Izz, params.Jr, params.arm_length
    a1, a3, a5 = (Iy - Iz) / Ix, (Iz - Ix) / Iy, (Ix - Iy) / Iz
    gx = Jr / Ix * dtheta * omega_r if gyro else 0.0
    gy = -Jr / Iy * dphi * omega_r if gyro else 0.0
    U2 = Ix / l * (nu[0] - a1 * dtheta * dpsi - gx)
    U3 = Iy / l * (nu[1] - a3 * dphi * dpsi - gy)
    U4 = Iz * (nu[2] - a5 * dphi * dtheta)
    return U2, U3, U4


def attitude_law(state, reference, derivatives, chi, thrust,
                 params: QuadrotorParams, gains: BacksteppingGains):
    """Torques (U2 [N], U3 [N], U4 [N m]) and the integral rates of the attitude loop.

    state: plant 12-state; reference: desired (roll, pitch, yaw) [rad];
    derivatives: their rates [rad/s] then accelerations [rad/s^2] (6);
    chi: integrals of the (roll, pitch, wrapped yaw) errors [rad s];
    thrust: U1 [N], needed for Omega_r in the gyroscopic compensation.
    Returns (U2..U4 as a (3,) array, chi_dot (3,) = the angle errors [rad]).
    """
    errors = attitude_errors(state, reference)
    nu = _desired_euler_accelerations(state, errors, derivatives, chi, gains)
    torques = _torques_small_angle if gains.paper_faithful else _torques_exact
    gyro = gains.gyro_compensation and params.Jr != 0
    omega_r = 0.0
    U = torques(state, nu, omega_r, params, gyro)
    for _ in range(_GYRO_PASSES if gyro else 0):
        w, _ = mix((thrust, *U), params, mode=gains.effective_mixer)
        omega_r = w[0] - w[1] + w[2] - w[3]
        U = torques(state, nu, omega_r, params, gyro)
    return np.array(U), errors


@TemplateSystem.define("AttitudeLoop_")
def AttitudeLoop_(T):

    class Impl(LeafSystem_[T]):
        """Attitude loop of the integral backstepping controller (§2.2).

        .. pydrake_system::

            name: AttitudeLoop
            input_ports:
            - state
            - attitude_reference
            - attitude_reference_derivatives
            - thrust
            - rotor_saturation
            output_ports:
            - torques

        - state (12): plant state.
        - attitude_reference (3): desired roll, pitch, yaw [rad].
        - attitude_reference_derivatives (6): their rates [rad/s] and
          accelerations [rad/s^2]; unconnected means zero (the paper).
        - thrust (1): U1 [N] (for the rotor speed sum Omega_r of the
          gyroscopic compensation).
        - rotor_saturation (1): how far the mixer's output is from the
          request [(rad/s)^2]; freezes the integrals while positive.
          Unconnected means no saturation.
        - torques (3): U2 [N], U3 [N] (roll/pitch thrust differences; torque
          = arm_length * U) and U4 [N m].

        State: chi = integrals of the roll, pitch and wrapped yaw errors [rad s].
        The default law inverts the exact Euler-angle rigid-body dynamics,
        cancelling the Coriolis (Omega x J Omega) and rotor gyroscopic
        terms; with gains.paper_faithful it is Eq. 12 (small angles).
        """

        def _construct(self, params: QuadrotorParams | None = None,
                       gains: BacksteppingGains | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.gains = (gains or BacksteppingGains()).validate()
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.attitude_reference_input_port = self.DeclareVectorInputPort(
                "attitude_reference", 3)
            self.attitude_reference_derivatives_input_port = \
                self.DeclareVectorInputPort("attitude_reference_derivatives", 6)
            self.thrust_input_port = self.DeclareVectorInputPort("thrust", 1)
            self.rotor_saturation_input_port = self.DeclareVectorInputPort(
                "rotor_saturation", 1)
            self.DeclareContinuousState(3)
            used = (self.state_input_port, self.attitude_reference_input_port,
                    self.attitude_reference_derivatives_input_port,
                    self.thrust_input_port)
            self.torques_output_port = self.DeclareVectorOutputPort(
                "torques", 3, self._calc_torques,
                prerequisites_of_calc={self.input_port_ticket(p.get_index()) for p in used}
                | {self.xc_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _law(self, context):
            port = self.attitude_reference_derivatives_input_port
            derivatives = port.Eval(context) if port.HasValue(context) else np.zeros(6)
            chi = context.get_continuous_state_vector().CopyToVector()
            return attitude_law(self.state_input_port.Eval(context),
                                self.attitude_reference_input_port.Eval(context),
                                derivatives, chi, self.thrust_input_port.Eval(context)[0],
                                self.params, self.gains)

        def _calc_torques(self, context, output):
            output.SetFromVector(self._law(context)[0])

        def DoCalcTimeDerivatives(self, context, derivatives):
            errors = attitude_errors(self.state_input_port.Eval(context),
                                     self.attitude_reference_input_port.Eval(context))
            enabled = integration_enabled(
                self, context, (self.rotor_saturation_input_port, ROTOR_FREEZE_SCALE))
            derivatives.get_mutable_vector().SetFromVector(errors * enabled)

    return Impl


AttitudeLoop = AttitudeLoop_[None]
