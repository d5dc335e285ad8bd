"""Quadrotor rigid-body plant (equations.md §1) as a scalar-generic Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.math import cos, sin, tan
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.params import QuadrotorParams

__all__ = [
    "QuadrotorPlant", "QuadrotorPlant_", "PLANT_MODELS", "STATE_NAMES",
    "ROTOR_NAMES", "quadrotor_derivatives", "rotation_matrix", "thrust_and_torques",
]

#: The plant's state order (the same as pydrake.examples.QuadrotorPlant).
STATE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw",
               "xdot", "ydot", "zdot", "rolldot", "pitchdot", "yawdot")
ROTOR_NAMES = ("omega1", "omega2", "omega3", "omega4")
PLANT_MODELS = ("newton_euler", "paper")


def rotation_matrix(roll, pitch, yaw) -> np.ndarray:
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll), body to world (Eq. 3), any scalar type."""
    cf, sf = cos(roll), sin(roll)
    ct, st = cos(pitch), sin(pitch)
    cp, sp = cos(yaw), sin(yaw)
    return np.array([
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct],
    ])


def thrust_and_torques(rotor_speeds, params: QuadrotorParams):
    """Eq. 10 on squared speeds: (U1 [N], U2 [N], U3 [N], U4 [N m], Omega_r [rad/s])."""
    w1, w2, w3, w4 = rotor_speeds
    b, d = params.Kf, params.Km
    s1, s2, s3, s4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    U1 = b * (s1 + s2 + s3 + s4)
    U2 = b * (s4 - s2)
    U3 = b * (s3 - s1)
    U4 = d * (s1 - s2 + s3 - s4)
    omega_r = w1 - w2 + w3 - w4  # Eq. 6; rotors 1 and 3 spin clockwise
    return U1, U2, U3, U4, omega_r


def quadrotor_derivatives(state, rotor_speeds, disturbance,
                          params: QuadrotorParams, model: str = "newton_euler"):
    """Time derivative of the 12-state (equations.md §1.4, or §1.5 for "paper").

    Args:
        state: [x, y, z, roll, pitch, yaw, xdot, ydot, zdot, rolldot,
            pitchdot, yawdot] in m, rad, m/s, rad/s (world frame, z up, ZYX).
        rotor_speeds: omega_1..4 [rad/s].
        disturbance: [Fx, Fy, Fz] world-frame force [N], then
            [tau_x, tau_y, tau_z] body-frame torque [N m].
        model: "newton_euler" (exact rigid body with Euler-rate states) or
            "paper" (small-angle rotational model, Eq. 11 corrected).
    Works for float, AutoDiffXd and symbolic Expression scalars.
    """
    _, _, _, phi, theta, psi, vx, vy, vz, dphi, dtheta, dpsi = state
    U1, U2, U3, U4, omega_r = thrust_and_torques(rotor_speeds, params)
    Fx, Fy, Fz, tx, ty, tz = disturbance
    m, g, l = params.mass, params.gravity, params.arm_length
    Ix, Iy, Iz, Jr = params.Ixx, params.Iyy, params.Izz, params.Jr

    cf, sf = cos(phi), sin(phi)
    ct, st = cos(theta), sin(theta)
    cp, sp = cos(psi), sin(psi)
    # Eq. 4: the thrust acts along the body z axis, R e_z.
    ax = (cf * st * cp + sf * sp) * U1 / m + Fx / m
    ay = (cf * st * sp - sf * cp) * U1 / m + Fy / m
    az = cf * ct * U1 / m - g + Fz / m

    if model == "newton_euler":
        # Body rates from Euler rates, Omega = W^-1 eta_dot (inverse of Eq. 8).
        p = dphi - st * dpsi
        q = cf * dtheta + sf * ct * dpsi
        r = -sf * dtheta + cf * ct * dpsi
        # J Omega_dot = tau - Omega x J Omega + Jr Omega_r (q, -p, 0)  (§1.4).
        dp = ((Iy - Iz) * q * r + Jr * omega_r * q + l * U2 + tx) / Ix
        dq = ((Iz - Ix) * p * r - Jr * omega_r * p + l * U3 + ty) / Iy
        dr = ((Ix - Iy) * p * q + U4 + tz) / Iz
        # eta_ddot = W (Omega_dot - d/dt(W^-1) eta_dot).
        h0 = dp + ct * dtheta * dpsi
        h1 = dq + sf * dphi * dtheta - (cf * ct * dphi - sf * st * dtheta) * dpsi
        h2 = dr + cf * dphi * dtheta + (sf * ct * dphi + cf * st * dtheta) * dpsi
        tt = tan(theta)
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
            x = context.get_continuous_state_vector().CopyToVector()
            w = self.rotor_speeds_input_port.Eval(context)
            if self.disturbance_input_port.HasValue(context):
                dist = self.disturbance_input_port.Eval(context)
            else:
                dist = np.zeros(6)
            xdot = quadrotor_derivatives(x, w, dist, self.params, self.model)
            derivatives.get_mutable_vector().SetFromVector(xdot)

        def hover_rotor_speeds(self) -> np.ndarray:
            """The four equal rotor speeds that hold the vehicle still [rad/s]."""
            return np.full(4, self.params.hover_rotor_speed())

    return Impl


QuadrotorPlant = QuadrotorPlant_[None]
