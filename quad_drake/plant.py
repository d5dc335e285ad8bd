"""Quadrotor rigid-body plant (equations.md §1) as a scalar-generic Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.params import QuadrotorParams
from quad_drake.scalar_math import DRAKE_MATH, scalar_math
from quad_drake.kinds import PLANT_MODELS

__all__ = [
    "QuadrotorPlant", "QuadrotorPlant_", "PLANT_MODELS", "STATE_NAMES",
    "ROTOR_NAMES", "quadrotor_derivatives", "thrust_and_torques",
    "body_rates_from_euler_rates", "euler_rate_coupling", "inverse_euler_rate_map",
    "euler_rate_coupling_from",
]

#: The plant's state order (the same as pydrake.examples.QuadrotorPlant).
STATE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw",
               "xdot", "ydot", "zdot", "rolldot", "pitchdot", "yawdot")
ROTOR_NAMES = ("omega1", "omega2", "omega3", "omega4")
_NO_DISTURBANCE = (0.0,) * 6


def body_rates_from_euler_rates(roll, pitch, euler_rates, sm=DRAKE_MATH):
    """W(eta)^-1 applied to a 3-vector (Eq. 8 inverted): Omega = W^-1 eta_dot.

    Any scalar type (``sm``: quad_drake.scalar_math for it); used for body
    rates [rad/s] and, by the controller, to map desired Euler accelerations
    into body-rate accelerations.
    """
    return inverse_euler_rate_map(sm.cos(roll), sm.sin(roll), sm.cos(pitch), sm.sin(pitch),
                                  euler_rates)


def inverse_euler_rate_map(cf, sf, ct, st, euler_rates):
    """body_rates_from_euler_rates from cos/sin of roll (cf, sf) and pitch (ct, st)."""
    a, b, c = euler_rates
    return (a - st * c, cf * b + sf * ct * c, -sf * b + cf * ct * c)


def euler_rate_coupling(roll, pitch, euler_rates, sm=DRAKE_MATH):
    """d/dt(W^-1) eta_dot: the term with Omega_dot = W^-1 eta_ddot + this [rad/s^2]."""
    return euler_rate_coupling_from(sm.cos(roll), sm.sin(roll), sm.cos(pitch), sm.sin(pitch),
                                    euler_rates)


def euler_rate_coupling_from(cf, sf, ct, st, euler_rates):
    """euler_rate_coupling from cos/sin of roll (cf, sf) and pitch (ct, st)."""
    dphi, dtheta, dpsi = euler_rates
    return (-ct * dtheta * dpsi,
            -sf * dphi * dtheta + (cf * ct * dphi - sf * st * dtheta) * dpsi,
            -cf * dphi * dtheta - (sf * ct * dphi + cf * st * dtheta) * dpsi)


def thrust_and_torques(rotor_speeds, params: QuadrotorParams):
    """Eq. 10 on squared speeds: (U1 [N], U2 [N], U3 [N], U4 [N m], Omega_r [rad/s])."""
    w = rotor_speeds
    U1, U2, U3, U4 = params.thrust_and_torques_from_squared_speeds(
        (w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3]))
    omega_r = w[0] - w[1] + w[2] - w[3]  # Eq. 6; rotors 1 and 3 spin clockwise
    return U1, U2, U3, U4, omega_r


def quadrotor_derivatives(state, rotor_speeds, disturbance,
                          params: QuadrotorParams, model: str = "newton_euler",
                          sm=DRAKE_MATH):
    """Time derivative of the 12-state (equations.md §1.4, or §1.5 for "paper").

    Args:
        state: [x, y, z, roll, pitch, yaw, xdot, ydot, zdot, rolldot,
            pitchdot, yawdot] in m, rad, m/s, rad/s (world frame, z up, ZYX).
        rotor_speeds: omega_1..4 [rad/s].
        disturbance: [Fx, Fy, Fz] world-frame force [N], then
            [tau_x, tau_y, tau_z] body-frame torque [N m].
        model: "newton_euler" (exact rigid body with Euler-rate states) or
            "paper" (small-angle rotational model, Eq. 11 corrected).
        sm: quad_drake.scalar_math's functions for the scalar type.
    Works for float, AutoDiffXd and symbolic Expression scalars.
    """
    _, _, _, phi, theta, psi, vx, vy, vz, dphi, dtheta, dpsi = state
    U1, U2, U3, U4, omega_r = thrust_and_torques(rotor_speeds, params)
    Fx, Fy, Fz, tx, ty, tz = disturbance
    m, g, l = params.mass, params.gravity, params.arm_length
    Ix, Iy, Iz, Jr = params.Ixx, params.Iyy, params.Izz, params.Jr

    cf, sf = sm.cos(phi), sm.sin(phi)
    ct, st = sm.cos(theta), sm.sin(theta)
    cp, sp = sm.cos(psi), sm.sin(psi)
    # Eq. 4: the thrust acts along the body z axis, R e_z.
    ax = (cf * st * cp + sf * sp) * U1 / m + Fx / m
    ay = (cf * st * sp - sf * cp) * U1 / m + Fy / m
    az = cf * ct * U1 / m - g + Fz / m

    if model == "newton_euler":
        p, q, r = inverse_euler_rate_map(cf, sf, ct, st, (dphi, dtheta, dpsi))
        # J Omega_dot = tau - Omega x J Omega + Jr Omega_r (q, -p, 0)  (§1.4).
        dp = ((Iy - Iz) * q * r + Jr * omega_r * q + l * U2 + tx) / Ix
        dq = ((Iz - Ix) * p * r - Jr * omega_r * p + l * U3 + ty) / Iy
        dr = ((Ix - Iy) * p * q + U4 + tz) / Iz
        # eta_ddot = W (Omega_dot - d/dt(W^-1) eta_dot).
        c0, c1, c2 = euler_rate_coupling_from(cf, sf, ct, st, (dphi, dtheta, dpsi))
        h0, h1, h2 = dp - c0, dq - c1, dr - c2
        tt = sm.tan(theta)
        ddphi = h0 + sf * tt * h1 + cf * tt * h2
        ddtheta = cf * h1 - sf * h2
        ddpsi = (sf * h1 + cf * h2) / ct
    elif model == "paper":
        ddphi = (Iy - Iz) / Ix * dtheta * dpsi + Jr / Ix * dtheta * omega_r \
            + (l * U2 + tx) / Ix
        ddtheta = (Iz - Ix) / Iy * dphi * dpsi - Jr / Iy * dphi * omega_r \
            + (l * U3 + ty) / Iy
        ddpsi = (Ix - Iy) / Iz * dphi * dtheta + (U4 + tz) / Iz
    else:
        raise ValueError(f"model = {model!r}: valid models are {', '.join(PLANT_MODELS)}")
    return np.array([vx, vy, vz, dphi, dtheta, dpsi, ax, ay, az,
                     ddphi, ddtheta, ddpsi])


@TemplateSystem.define("QuadrotorPlant_")
def QuadrotorPlant_(T):

    class Impl(LeafSystem_[T]):
        """Quadrotor rigid body driven by rotor speeds (equations.md §1).

        .. pydrake_system::

            name: QuadrotorPlant
            input_ports:
            - rotor_speeds
            - disturbance
            output_ports:
            - state

        - rotor_speeds (4): omega_1..4 [rad/s]; rotor 1 front (+x_B), 2 right,
          3 rear, 4 left; rotors 1 and 3 spin clockwise seen from above.
        - disturbance (6): world-frame force [N] then body-frame torque [N m];
          unconnected means zero.
        - state (12): [x, y, z, roll, pitch, yaw, xdot, ydot, zdot, rolldot,
          pitchdot, yawdot] (m, rad, m/s, rad/s; world frame z up, ZYX Euler
          angles). It is the continuous state itself, so the output has no
          direct feedthrough.

        ``model`` is "newton_euler" (the full rigid body with gyroscopic rotor
        term, §1.4) or "paper" (the small-angle model of Eq. 11, corrected).
        """

        def _construct(self, params: QuadrotorParams | None = None,
                       model: str = "newton_euler", converter=None):
            LeafSystem_[T].__init__(self, converter)
            if model not in PLANT_MODELS:
                raise ValueError(
                    f"QuadrotorPlant model = {model!r}: valid models are "
                    f"{', '.join(PLANT_MODELS)}")
            self.params = (params or QuadrotorParams()).validate()
            self.model = model
            self._sm = scalar_math(T)
            self.rotor_speeds_input_port = self.DeclareVectorInputPort(
                "rotor_speeds", 4)
            self.disturbance_input_port = self.DeclareVectorInputPort(
                "disturbance", 6)
            state_index = self.DeclareContinuousState(12)
            self.state_output_port = self.DeclareStateOutputPort(
                "state", state_index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.model, converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            # Lists: Python floats are cheaper to compute with than numpy scalars.
            x = context.get_continuous_state_vector().CopyToVector().tolist()
            w = self.rotor_speeds_input_port.Eval(context).tolist()
            if self.disturbance_input_port.HasValue(context):
                dist = self.disturbance_input_port.Eval(context).tolist()
            else:
                dist = _NO_DISTURBANCE
            xdot = quadrotor_derivatives(x, w, dist, self.params, self.model, self._sm)
            derivatives.get_mutable_vector().SetFromVector(xdot)

        def hover_rotor_speeds(self) -> np.ndarray:
            """The four equal rotor speeds that hold the vehicle still [rad/s]."""
            return np.full(4, self.params.hover_rotor_speed())

    return Impl


QuadrotorPlant = QuadrotorPlant_[None]
