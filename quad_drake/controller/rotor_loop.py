"""The rotor-speed loop: the backstepping law carried through the motors' lag (§14)."""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.config import ConfigError
from quad_drake.controller.gains import BacksteppingGains
from quad_drake.laws import bind, target_for, warm_up
from quad_drake.laws.layout import backstepping_switches, gain_vector, vehicle_vector
from quad_drake.laws.rotor_loop import motor_aware_speeds
from quad_drake.params import QuadrotorParams

__all__ = ["RotorSpeedLoop", "RotorSpeedLoop_", "check_rotor_loop", "check_motor_model"]


def check_motor_model(gains: BacksteppingGains, params: QuadrotorParams) -> None:
    """ConfigError unless a rotor-speed loop's vehicle model has a motor lag to invert."""
    if gains.rotor_speed_loop and not params.motor_time_constant > 0:
        raise ConfigError(
            "controller.rotor_speed_loop = true needs the vehicle's "
            f"motor_time_constant > 0 (it is {params.motor_time_constant!r} s)"
        )


def check_rotor_loop(
    gains: BacksteppingGains, params: QuadrotorParams, motor_time_constant: float, controller=None
) -> None:
    """ConfigError unless a rotor-speed loop (``gains.rotor_speed_loop``, the backstepping
    law: ``controller`` None) has motors to read: a lag in the simulation
    (``motor_time_constant`` [s] > 0: its state is the measured rotor speeds; without one
    the command would be its own measurement) and one in the controller's vehicle model."""
    if controller is not None or not gains.rotor_speed_loop:
        return
    if not motor_time_constant > 0:
        raise ConfigError(
            "controller.rotor_speed_loop = true needs a motor lag in the "
            f"simulation (motor.time_constant = {motor_time_constant!r} s): "
            "the loop reads the motors' speeds"
        )
    check_motor_model(gains, params)


# Float and AutoDiffXd (Linearize) only. Drake proves a LeafSystem's feedthrough by
# evaluating it on Expressions when it converts to them, and walks the result's variables
# without sharing subexpressions: three nested evaluations of the whole law make that walk
# exponential (BuildInto did not return in minutes).
@TemplateSystem.define("RotorSpeedLoop_", T_list=(float, AutoDiffXd))
def RotorSpeedLoop_(T):

    class Impl(LeafSystem_[T]):
        """Motor commands that make the rotors follow the backstepping law's speeds.

        .. pydrake_system::

            name: RotorSpeedLoop
            input_ports:
            - state
            - reference
            - yaw_reference
            - reference_jerk_snap
            - reference_crackle
            - position_integrals
            - attitude_integrals
            - measured_rotor_speeds
            output_ports:
            - rotor_speed_commands

        - state (12): the plant's Euler 12-state as the controller sees it.
        - reference (9) [m, m/s, m/s^2], yaw_reference (1) [rad],
          reference_jerk_snap (6) [m/s^3, m/s^4], reference_crackle (3) [m/s^5].
        - position_integrals (3) [m s], attitude_integrals (3) [rad s]: the
          PositionLoop's and AttitudeLoop's states.
        - measured_rotor_speeds (4): the motors' speeds [rad/s] (the lag's state:
          no algebraic loop).
        - rotor_speed_commands (4): w + tau (w_d' + k_w (w_d - w)) [rad/s] within
          the rotor limits, with w_d the law's rotor speeds (the mixer's output),
          tau the vehicle's motor_time_constant and k_w gains.rotor_speed_gain
          (quad_drake.laws.rotor_loop.motor_aware_speeds).

        No state: w_d' is the law differentiated along the model's flow. Scalar
        types: float and AutoDiffXd (not Expression, see above).
        """

        def _construct(
            self,
            params: QuadrotorParams | None = None,
            gains: BacksteppingGains | None = None,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.gains = (gains or BacksteppingGains()).validate()
            self._law = bind(motor_aware_speeds, target_for(T))
            self._vehicle = np.array(vehicle_vector(self.params))
            self._gains = np.array(gain_vector(self.gains))
            self._switches = np.array(
                backstepping_switches(self.gains, self.params), dtype=np.int64
            )
            warm_up(
                self._law,
                np.zeros(6),
                np.zeros(12),
                np.zeros(9),
                np.zeros(9),
                0.0,
                np.zeros(4),
                self._vehicle,
                self._gains,
                self._switches,
                0,
                np.zeros(6),
                np.zeros(11),
            )
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
            self.yaw_reference_input_port = self.DeclareVectorInputPort("yaw_reference", 1)
            self.reference_jerk_snap_input_port = self.DeclareVectorInputPort(
                "reference_jerk_snap", 6
            )
            self.reference_crackle_input_port = self.DeclareVectorInputPort("reference_crackle", 3)
            self.position_integrals_input_port = self.DeclareVectorInputPort(
                "position_integrals", 3
            )
            self.attitude_integrals_input_port = self.DeclareVectorInputPort(
                "attitude_integrals", 3
            )
            self.measured_rotor_speeds_input_port = self.DeclareVectorInputPort(
                "measured_rotor_speeds", 4
            )
            self.rotor_speed_commands_output_port = self.DeclareVectorOutputPort(
                "rotor_speed_commands", 4, self._calc_commands
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _calc_commands(self, context, output):
            x = np.concatenate(
                [
                    self.position_integrals_input_port.Eval(context),
                    self.attitude_integrals_input_port.Eval(context),
                ]
            )
            js = np.concatenate(
                [
                    self.reference_jerk_snap_input_port.Eval(context),
                    self.reference_crackle_input_port.Eval(context),
                ]
            )
            # Scratch for the law's integral rates and logged outputs, of the scalar type T.
            xdot, out = x.copy(), np.concatenate([x, x[:5]])
            result = self._law(
                x,
                self.state_input_port.Eval(context),
                self.reference_input_port.Eval(context),
                js,
                self.yaw_reference_input_port.Eval(context)[0],
                self.measured_rotor_speeds_input_port.Eval(context),
                self._vehicle,
                self._gains,
                self._switches,
                0,
                xdot,
                out,
            )
            output.SetFromVector(np.array(result[:4]))

    return Impl


RotorSpeedLoop = RotorSpeedLoop_[None]
