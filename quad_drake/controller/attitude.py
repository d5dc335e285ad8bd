"""Rotational integral backstepping loop (equations.md §2.2)."""

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.controller.mixer import (ROTOR_FREEZE_SCALE, integration_enabled,
                                         mixed_rotor_speeds)
from quad_drake.controller.position import channel_coefficients
from quad_drake.params import QuadrotorParams
from quad_drake.plant import euler_rate_coupling_from, inverse_euler_rate_map
from quad_drake.scalar_math import DRAKE_MATH, scalar_math

__all__ = ["AttitudeLoop", "AttitudeLoop_", "attitude_errors", "attitude_law", "wrap_angle"]

# Fixed-point passes for the rotor speed sum Omega_r inside the gyroscopic
# compensation (it depends on the torques being computed, §2.2). From
# Omega_r = 0, two passes leave an error of ~1e-13 rad/s near hover and up to
# ~1e-3 rad/s at 0.6 rad / 2 rad/s states (a residual torque of order
# Jr * 1e-3 * 2 ~ 1e-7 N m, far below anything the loop responds to).
_GYRO_PASSES = 2
_AXES = ("roll", "pitch", "yaw")
_NO_DERIVATIVES = (0.0,) * 6


def wrap_angle(angle, sm=DRAKE_MATH):
    """angle wrapped to (-pi, pi] [rad], for any scalar type (sm: quad_drake.scalar_math)."""
    return sm.atan2(sm.sin(angle), sm.cos(angle))


def attitude_errors(state, reference, sm=DRAKE_MATH) -> np.ndarray:
    """(e1, e3, e5): desired minus measured roll, pitch, wrapped yaw [rad]."""
    return np.array(_errors(state, reference, sm))


def _errors(state, reference, sm) -> list:
    return [reference[0] - state[3], reference[1] - state[4],
            wrap_angle(reference[2] - state[5], sm)]


def _desired_euler_accelerations(state, errors, derivatives, chi, coefficients):
    """nu = desired (roll, pitch, yaw) accelerations [rad/s^2], §2.1 (*) per axis.

    coefficients: channel_coefficients(gains, ("roll", "pitch", "yaw")).
    """
    nu = []
    for i, (c_a, lam, k_a, k_b, k_chi) in enumerate(coefficients):
        e_a = errors[i]
        e_b = c_a * e_a + derivatives[i] + lam * chi[i] - state[9 + i]
        nu.append(derivatives[3 + i] + k_a * e_a + k_b * e_b - k_chi * chi[i])
    return nu


def _torques_exact(state, nu, params: QuadrotorParams, gyro: bool, sm):
    """tau = J (W^-1 nu + d/dt(W^-1) eta_dot) + Omega x J Omega - Jr Omega_r (q, -p, 0).

    The exact inversion of the plant's Euler-angle dynamics (§2.2 "exact
    variant"); returns omega_r -> (U2 [N], U3 [N], U4 [N m]), so that the
    gyroscopic passes redo only the Omega_r terms.
    """
    phi, theta, euler_rates = state[3], state[4], state[9:12]
    cf, sf, ct, st = sm.cos(phi), sm.sin(phi), sm.cos(theta), sm.sin(theta)
    Ix, Iy, Iz, Jr, l = params.Ixx, params.Iyy, params.Izz, params.Jr, params.arm_length
    p, q, r = inverse_euler_rate_map(cf, sf, ct, st, euler_rates)
    # Omega_dot wanted = W^-1 nu + d/dt(W^-1) eta_dot.
    w0, w1, w2 = inverse_euler_rate_map(cf, sf, ct, st, nu)
    c0, c1, c2 = euler_rate_coupling_from(cf, sf, ct, st, euler_rates)
    dp, dq, dr = w0 + c0, w1 + c1, w2 + c2
    tx = Ix * dp - (Iy - Iz) * q * r
    ty = Iy * dq - (Iz - Ix) * p * r
    tz = Iz * dr - (Ix - Iy) * p * q

    def torques(omega_r):
        if gyro:
            return (tx - Jr * omega_r * q) / l, (ty + Jr * omega_r * p) / l, tz
        return tx / l, ty / l, tz
    return torques


def _torques_small_angle(state, nu, params: QuadrotorParams, gyro: bool, sm):
    """Eq. 12 (corrected): cancels the small-angle model of §1.5 with Omega ~ eta_dot.

    Returns omega_r -> (U2 [N], U3 [N], U4 [N m]), as _torques_exact.
    """
    dphi, dtheta, dpsi = state[9], state[10], state[11]
    Ix, Iy, Iz, Jr, l = params.Ixx, params.Iyy, params.Izz, params.Jr, params.arm_length
    a1, a3, a5 = (Iy - Iz) / Ix, (Iz - Ix) / Iy, (Ix - Iy) / Iz
    vx = nu[0] - a1 * dtheta * dpsi
    vy = nu[1] - a3 * dphi * dpsi
    U4 = Iz * (nu[2] - a5 * dphi * dtheta)

    def torques(omega_r):
        gx = Jr / Ix * dtheta * omega_r if gyro else 0.0
        gy = -Jr / Iy * dphi * omega_r if gyro else 0.0
        return Ix / l * (vx - gx), Iy / l * (vy - gy), U4
    return torques


def attitude_law(state, reference, derivatives, chi, thrust,
                 params: QuadrotorParams, gains: BacksteppingGains, sm=DRAKE_MATH,
                 coefficients=None):
    """Torques (U2 [N], U3 [N], U4 [N m]) of the attitude loop, as a (3,) array.

    state: plant 12-state; reference: desired (roll, pitch, yaw) [rad];
    derivatives: their rates [rad/s] then accelerations [rad/s^2] (6);
    chi: integrals of the (roll, pitch, wrapped yaw) errors [rad s];
    thrust: U1 [N], needed for Omega_r in the gyroscopic compensation.
    sm: quad_drake.scalar_math's functions for the scalar type;
    coefficients: channel_coefficients(gains, ("roll", "pitch", "yaw")) when
    the caller keeps them (computed here otherwise).
    """
    if coefficients is None:
        coefficients = channel_coefficients(gains, _AXES)
    errors = _errors(state, reference, sm)
    nu = _desired_euler_accelerations(state, errors, derivatives, chi, coefficients)
    law = _torques_small_angle if gains.paper_faithful else _torques_exact
    gyro = gains.gyro_compensation and params.Jr != 0
    torques = law(state, nu, params, gyro, sm)
    omega_r = 0.0
    U = torques(omega_r)
    for _ in range(_GYRO_PASSES if gyro else 0):
        w = mixed_rotor_speeds((thrust, *U), params, mode=gains.effective_mixer, sm=sm)
        omega_r = w[0] - w[1] + w[2] - w[3]
        U = torques(omega_r)
    return np.array(U)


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
            self._sm = scalar_math(T)
            self._coefficients = channel_coefficients(self.gains, _AXES)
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

        def _calc_torques(self, context, output):
            port = self.attitude_reference_derivatives_input_port
            derivatives = (port.Eval(context).tolist() if port.HasValue(context)
                           else _NO_DERIVATIVES)
            chi = context.get_continuous_state_vector().CopyToVector().tolist()
            output.SetFromVector(attitude_law(
                self.state_input_port.Eval(context).tolist(),
                self.attitude_reference_input_port.Eval(context).tolist(),
                derivatives, chi, self.thrust_input_port.Eval(context).item(),
                self.params, self.gains, self._sm, self._coefficients))

        def DoCalcTimeDerivatives(self, context, derivatives):
            errors = _errors(self.state_input_port.Eval(context).tolist(),
                             self.attitude_reference_input_port.Eval(context).tolist(),
                             self._sm)
            enabled = integration_enabled(
                self, context, (self.rotor_saturation_input_port, ROTOR_FREEZE_SCALE),
                sm=self._sm)
            derivatives.get_mutable_vector().SetFromVector(
                np.array([e * enabled for e in errors]))

    return Impl


AttitudeLoop = AttitudeLoop_[None]
