"""Under-actuation solver: thrust and desired roll/pitch from accelerations (equations.md §3)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.laws import attitude_reference as solver
from quad_drake.laws import bind, target_for, warm_up
from quad_drake.laws.layout import gain_vector, vehicle_vector
from quad_drake.params import QuadrotorParams

__all__ = [
    "AttitudeReferenceSolver",
    "AttitudeReferenceSolver_",
    "solve_attitude_reference",
    "acceleration_shortfall",
]


def solve_attitude_reference(
    acceleration_command, yaw_d, params: QuadrotorParams, gains: BacksteppingGains
):
    """Solve R(roll_d, pitch_d, yaw_d) e_z U1/m = (Ux, Uy, g + Uz) (§3), any scalar type.

    yaw_d is the heading at which roll_d and pitch_d realise the thrust
    direction: the measured yaw (gains.heading = "measured") or the yaw
    reference (the paper); the caller picks it.

    Limits, applied in this order: g + Uz >= min_vertical_acceleration; the
    horizontal part is scaled so the tilt stays within tilt_limit; the total
    thrust stays within [4 Kf w_min^2, 4 Kf w_max^2] with vertical priority
    (the horizontal part shrinks first, then the vertical part is clipped).
    Valid at any yaw; never NaN for finite inputs (quad_drake.laws.attitude_reference).
    Returns (U1 [N], roll_d [rad], pitch_d [rad]).
    """
    v = vehicle_vector(params)
    Ux, Uy, Uz = acceleration_command
    hx, hy, az = solver.limited_specific_thrust(Ux, Uy, Uz, v, gain_vector(gains))
    return solver.attitude_from_limited(hx, hy, az, yaw_d, v)


def acceleration_shortfall(acceleration_command, params: QuadrotorParams, gains: BacksteppingGains):
    """|requested - realised| specific thrust [m/s^2] (1-norm) after the limits of §3.

    Zero exactly when no limit of solve_attitude_reference acts. The position
    loop freezes its integrals while it is positive: an integral that keeps
    growing while the tilt limit holds the vehicle back would overshoot the
    target by what it stored.
    """
    v = vehicle_vector(params)
    Ux, Uy, Uz = acceleration_command
    hx, hy, az = solver.limited_specific_thrust(Ux, Uy, Uz, v, gain_vector(gains))
    return solver.acceleration_shortfall(Ux, Uy, Uz, hx, hy, az, v)


@TemplateSystem.define("AttitudeReferenceSolver_")
def AttitudeReferenceSolver_(T):

    class Impl(LeafSystem_[T]):
        """Thrust and desired attitude that realise a commanded acceleration (§3).

        .. pydrake_system::

            name: AttitudeReferenceSolver
            input_ports:
            - acceleration_command
            - yaw_reference
            - state
            output_ports:
            - thrust
            - attitude_reference
            - acceleration_shortfall

        - acceleration_command (3): (Ux, Uy, Uz) [m/s^2] from the position loop.
        - yaw_reference (1): desired yaw [rad].
        - state (12): the plant state; its yaw is the heading at which roll
          and pitch are solved when gains.effective_heading == "measured"
          (unused, and may stay unconnected, with "reference").
        - thrust (1): total thrust U1 [N].
        - attitude_reference (3): desired roll, pitch [rad] and the yaw
          reference passed through [rad].
        - acceleration_shortfall (1): how much of the commanded acceleration
          the limits removed [m/s^2]; zero when none acts (anti-windup of
          the position loop).

        While the vehicle turns, roll and pitch solved at the yaw reference
        tilt the thrust toward the wrong side (at a 90 deg heading error a
        commanded +x acceleration becomes a y one); solved at the measured
        yaw, the thrust always points where the position loop asks.

        No state; the outputs depend directly on the inputs.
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
            self.acceleration_command_input_port = self.DeclareVectorInputPort(
                "acceleration_command", 3
            )
            self.yaw_reference_input_port = self.DeclareVectorInputPort("yaw_reference", 1)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self._solution = bind(solver.solve, target_for(T))
            self._vehicle = np.array(vehicle_vector(self.params))
            self._gains = np.array(gain_vector(self.gains))
            warm_up(self._solution, np.zeros(3), 0.0, self._vehicle, self._gains)
            self._measured_heading = self.gains.effective_heading == "measured"

            # One solve per context serves all three outputs.
            self._solution_cache = self.DeclareCacheEntry(
                "solution",
                ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_solution),
                {
                    self.input_port_ticket(p.get_index())
                    for p in (
                        self.acceleration_command_input_port,
                        self.yaw_reference_input_port,
                        self.state_input_port,
                    )
                },
            )
            self.thrust_output_port = self.DeclareVectorOutputPort(
                "thrust", 1, self._calc_thrust, {self._solution_cache.ticket()}
            )
            self.attitude_reference_output_port = self.DeclareVectorOutputPort(
                "attitude_reference", 3, self._calc_attitude, {self._solution_cache.ticket()}
            )
            self.acceleration_shortfall_output_port = self.DeclareVectorOutputPort(
                "acceleration_shortfall", 1, self._calc_shortfall, {self._solution_cache.ticket()}
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _calc_solution(self, context, value):
            command = self.acceleration_command_input_port.Eval(context)
            yaw = self.yaw_reference_input_port.Eval(context)[0]
            heading = self.state_input_port.Eval(context)[5] if self._measured_heading else yaw
            U1, roll, pitch, shortfall = self._solution(
                command, heading, self._vehicle, self._gains
            )
            value.set_value((U1, [roll, pitch, yaw], shortfall))

        def _calc_thrust(self, context, output):
            output.SetAtIndex(0, self._solution_cache.Eval(context)[0])

        def _calc_attitude(self, context, output):
            output.SetFromVector(self._solution_cache.Eval(context)[1])

        def _calc_shortfall(self, context, output):
            output.SetAtIndex(0, self._solution_cache.Eval(context)[2])

    return Impl


AttitudeReferenceSolver = AttitudeReferenceSolver_[None]
