"""Quadrotor rigid-body plant (equations.md §1) as a scalar-generic Drake system."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.kinds import PLANT_MODELS
from quad_drake.laws import bind, rigid_body, target_for, warm_up
from quad_drake.laws.layout import vehicle_vector
from quad_drake.laws.rigid_body import euler_rate_coupling, inverse_euler_rate_map
from quad_drake.params import QuadrotorParams

__all__ = [
    "QuadrotorPlant", "QuadrotorPlant_", "PLANT_MODELS", "STATE_NAMES",
    "ROTOR_NAMES", "quadrotor_derivatives", "thrust_and_torques",
    "euler_rate_coupling", "inverse_euler_rate_map",
]

#: The plant's state order (the same as pydrake.examples.QuadrotorPlant).
STATE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw",
               "xdot", "ydot", "zdot", "rolldot", "pitchdot", "yawdot")
ROTOR_NAMES = ("omega1", "omega2", "omega3", "omega4")
_NO_DISTURBANCE = np.zeros(6)


def thrust_and_torques(rotor_speeds, params: QuadrotorParams):
    """Eq. 10 on squared speeds: (U1 [N], U2 [N], U3 [N], U4 [N m], Omega_r [rad/s])."""
    w = rotor_speeds
    v = vehicle_vector(params)
    U = rigid_body.thrust_and_torques(w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3], v)
    return (*U, rigid_body.rotor_speed_sum(w[0], w[1], w[2], w[3], v))


def quadrotor_derivatives(state, rotor_speeds, disturbance,
                          params: QuadrotorParams, model: str = "newton_euler"):
    """Time derivative of the 12-state (equations.md §1.4, or §1.5 for "paper"), any scalar.

    state: [x, y, z, roll, pitch, yaw, xdot, ydot, zdot, rolldot, pitchdot,
    yawdot] in m, rad, m/s, rad/s (world frame, z up, ZYX); rotor_speeds:
    omega_1..4 [rad/s]; disturbance: world force [N] then body torque [N m];
    model: "newton_euler" (exact rigid body) or "paper" (small-angle Eq. 11,
    corrected). The law is quad_drake.laws.rigid_body.rigid_body_derivatives.
    """
    if model not in PLANT_MODELS:
        raise ValueError(f"model = {model!r}: valid models are {', '.join(PLANT_MODELS)}")
    w = rotor_speeds
    return np.array(rigid_body.rigid_body_derivatives(
        state, w[0], w[1], w[2], w[3], disturbance, vehicle_vector(params), model == "paper"))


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

        - rotor_speeds (4): omega_1..4 [rad/s], in the airframe's rotor order
          (params.rotor_angles, rotor_spins). OS4: rotor 1 front (+x_B), 2
          right, 3 rear, 4 left; rotors 1 and 3 spin clockwise seen from above.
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
            self._law = bind(rigid_body.rigid_body_derivatives, target_for(T))
            self._vehicle = np.array(vehicle_vector(self.params))
            self._paper = model == "paper"
            warm_up(self._law, np.zeros(12), 0.0, 0.0, 0.0, 0.0, _NO_DISTURBANCE, self._vehicle,
                    self._paper)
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
            port = self.disturbance_input_port
            dist = port.Eval(context) if port.HasValue(context) else _NO_DISTURBANCE
            derivatives.get_mutable_vector().SetFromVector(np.array(self._law(
                x, w[0], w[1], w[2], w[3], dist, self._vehicle, self._paper)))

        def hover_rotor_speeds(self) -> np.ndarray:
            """The four equal rotor speeds that hold the vehicle still [rad/s]."""
            return np.full(4, self.params.hover_rotor_speed())

    return Impl


QuadrotorPlant = QuadrotorPlant_[None]
