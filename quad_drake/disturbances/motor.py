"""Motor dynamics: a first-order lag from commanded to actual rotor speed."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.laws import bind, target_for, warm_up
from quad_drake.laws.motor import motor_lag

__all__ = ["MotorDynamics", "MotorDynamics_"]


@TemplateSystem.define("MotorDynamics_")
def MotorDynamics_(T):

    class Impl(LeafSystem_[T]):
        """omega_dot = (omega_cmd - omega) / time_constant for each rotor (quad_drake.laws.motor).

        .. pydrake_system::

            name: MotorDynamics
            input_ports:
            - rotor_speed_commands
            output_ports:
            - rotor_speeds

        - rotor_speed_commands (4): commanded rotor speeds [rad/s].
        - rotor_speeds (4): the actual rotor speeds [rad/s], the continuous
          state itself (no direct feedthrough).

        The default state is ``initial_speeds`` [rad/s] (e.g. the hover
        speed, so a simulation started from the default context begins with
        the rotors carrying the weight). DC gain 1.
        """

        def _construct(
            self, time_constant: float, initial_speeds=(0.0, 0.0, 0.0, 0.0), converter=None
        ):
            LeafSystem_[T].__init__(self, converter)
            if not (time_constant > 0 and np.isfinite(time_constant)):
                raise ValueError(
                    f"MotorDynamics time_constant = {time_constant!r}: "
                    "must be a finite number > 0 (s)"
                )
            self.time_constant = float(time_constant)
            self._law = bind(motor_lag, target_for(T))
            warm_up(self._law, np.zeros(4), np.zeros(4), self.time_constant)
            self.initial_speeds = np.asarray(initial_speeds, float).reshape(4)
            self.rotor_speed_commands_input_port = self.DeclareVectorInputPort(
                "rotor_speed_commands", 4
            )
            index = self.DeclareContinuousState(BasicVector_[T](self.initial_speeds))
            self.rotor_speeds_output_port = self.DeclareStateOutputPort("rotor_speeds", index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.time_constant, other.initial_speeds, converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            w = context.get_continuous_state_vector().CopyToVector()
            w_cmd = self.rotor_speed_commands_input_port.Eval(context)
            derivatives.get_mutable_vector().SetFromVector(self._law(w_cmd, w, self.time_constant))

    return Impl


MotorDynamics = MotorDynamics_[None]
