"""FusedVehicle: the vehicle under a command (rate loop, mixer, motor lag, plant) in one system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from quad_drake.gym import laws
from quad_drake.gym.rate_controller import BodyRateGains
from quad_drake.gym.vehicle_model import VehicleModel
from quad_drake.laws import bind, warm_up
from quad_drake.laws.rotation import (
    N_KINEMATICS,
    euler_view,
    kinematics_from_euler,
    kinematics_from_quaternion,
)
from quad_drake.params import QuadrotorParams

__all__ = ["FusedVehicle"]


class FusedVehicle(VehicleModel, LeafSystem):
    """The vehicle under a physical command, as one system with a compiled derivative.

    .. pydrake_system::

        name: FusedVehicle
        input_ports:
        - command
        - disturbance
        output_ports:
        - state
        - kinematics
        - rotor_speeds

    - command (4): ``level`` "thrust_rates": collective thrust [N], then the body-rate
      commands p, q, r [rad/s]; "rotor_speeds": the rotor speeds omega_1..4 [rad/s].
    - disturbance (6): world-frame force [N] then body-frame torque [N m]; unconnected:
      zero.
    - state (12): the plant's Euler view [x, y, z, roll, pitch, yaw, xdot, ydot, zdot,
      rolldot, pitchdot, yawdot] (m, rad, m/s, rad/s), as QuadrotorPlant's ``state``.
    - kinematics (18): QuadrotorPlant's kinematics view (position, velocity, R's columns,
      body rates).
    - rotor_speeds (4): the commanded rotor speeds [rad/s] (the mixer's, or the command).

    Continuous state: the plant's first (12, or 13 for model "quaternion", as
    QuadrotorPlant's), then, when motor_time_constant > 0 [s], the 4 actual rotor speeds
    [rad/s] (default: the simulated vehicle's hover speed). The derivative is
    quad_drake.gym.laws.vehicle_derivatives, the composition of the laws the modular
    systems evaluate (BodyRateController, RotorMixer in "desaturating" mode, MotorDynamics,
    QuadrotorPlant), compiled with numba. No direct feedthrough to state and kinematics.
    Float only.
    """

    def __init__(
        self,
        level: str,
        params: QuadrotorParams | None = None,
        *,
        plant_params: QuadrotorParams | None = None,
        model: str = "newton_euler",
        motor_time_constant: float = 0.0,
        rate_gains: BodyRateGains | None = None,
    ):
        LeafSystem.__init__(self)
        self._configure(
            "FusedVehicle", level, params, plant_params, model, motor_time_constant, rate_gains
        )
        self._zeros3, self._zeros6 = np.zeros(3), np.zeros(6)
        x0 = self.initial_state(np.zeros(12))
        self._n = n = x0.size
        self._xdot, self._out = np.empty(n), np.empty(laws.N_VEHICLE_OUTPUTS)
        self._law = bind(laws.vehicle_derivatives, "numba")
        # Compiled (or loaded from numba's cache) now: a first compile inside a
        # simulation would spend seconds of its wall time.
        self._call(x0, np.zeros(4), self._zeros6, self._xdot, self._out)
        self.command_input_port = self.DeclareVectorInputPort("command", 4)
        self.disturbance_input_port = self.DeclareVectorInputPort("disturbance", 6)
        self.DeclareContinuousState(BasicVector(x0))
        state_only = {self.xc_ticket()}
        self._euler_view = bind(euler_view, "numba") if self._quaternion else None
        if self._euler_view is not None:
            warm_up(self._euler_view, x0)
        self.state_output_port = self.DeclareVectorOutputPort(
            "state", 12, self._calc_state, prerequisites_of_calc=state_only
        )
        self._kinematics = bind(
            kinematics_from_quaternion if self._quaternion else kinematics_from_euler, "numba"
        )
        warm_up(self._kinematics, x0)
        self.kinematics_output_port = self.DeclareVectorOutputPort(
            "kinematics",
            N_KINEMATICS,
            lambda context, output: output.SetFromVector(
                np.array(self._kinematics(context.get_continuous_state_vector().CopyToVector()))
            ),
            prerequisites_of_calc=state_only,
        )
        self._evaluation = self.DeclareCacheEntry(
            "vehicle evaluation",
            ValueProducer(
                allocate=lambda: AbstractValue.Make(np.zeros(n + laws.N_VEHICLE_OUTPUTS)),
                calc=self._evaluate,
            ),
        )
        self.rotor_speeds_output_port = self.DeclareVectorOutputPort(
            "rotor_speeds",
            4,
            lambda context, output: output.SetFromVector(self._evaluation.Eval(context)[n : n + 4]),
        )

    def _call(self, x, command, dist, xdot, out) -> None:
        self._law(
            x,
            command,
            self._thrust_rates,
            self._k,
            self._cv,
            self._pv,
            self._paper,
            self._quaternion,
            self.motor_time_constant,
            dist,
            self._zeros3,
            xdot,
            out,
        )

    def _inputs(self, context):
        port = self.disturbance_input_port
        dist = port.Eval(context) if port.HasValue(context) else self._zeros6
        return self.command_input_port.Eval(context), dist

    def _evaluate(self, context, value):
        result = value.get_mutable_value()
        command, dist = self._inputs(context)
        x = context.get_continuous_state_vector().CopyToVector()
        self._call(x, command, dist, result[: self._n], result[self._n :])

    def _calc_state(self, context, output):
        x = context.get_continuous_state_vector().CopyToVector()
        output.SetFromVector(x[:12] if self._euler_view is None else np.array(self._euler_view(x)))

    def DoCalcTimeDerivatives(self, context, derivatives):
        command, dist = self._inputs(context)
        x = context.get_continuous_state_vector().CopyToVector()
        self._call(x, command, dist, self._xdot, self._out)
        derivatives.get_mutable_vector().SetFromVector(self._xdot)
