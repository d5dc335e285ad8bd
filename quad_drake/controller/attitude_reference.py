"""Under-actuation solver: thrust and desired roll/pitch from accelerations (equations.md §3)."""

import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.params import QuadrotorParams
from quad_drake.scalar_math import DRAKE_MATH, scalar_math

__all__ = ["AttitudeReferenceSolver", "AttitudeReferenceSolver_", "solve_attitude_reference",
           "acceleration_shortfall"]

# Squared norms below this [(m/s^2)^2] count as zero when scaling a horizontal
# demand; it keeps the scaling free of 0/0 without changing any real command.
_TINY = 1e-18


def _scale_to(hx, hy, limit, sm):
    """(hx, hy) shrunk to norm <= limit (limit >= 0), smooth where no limit acts.

    Works on squared norms so that AutoDiff sees no sqrt(0) at hover.
    """
    h2 = hx * hx + hy * hy
    s2 = sm.min(1.0, limit * limit / sm.max(h2, _TINY))
    s = sm.sqrt(s2)
    return hx * s, hy * s


def _limited_specific_thrust(acceleration_command, params: QuadrotorParams,
                             gains: BacksteppingGains, sm):
    """(hx, hy, az): the commanded specific thrust [m/s^2] after the limits of §3."""
    Ux, Uy, Uz = acceleration_command
    a_max = params.max_thrust() / params.mass
    az = sm.min(sm.max(params.gravity + Uz, gains.min_vertical_acceleration), a_max)
    hx, hy = _scale_to(Ux, Uy, az * math.tan(gains.tilt_limit), sm)
    # Thrust limit: what is left of a_max after the vertical part (>= 0 by the clip).
    hx, hy = _scale_to(hx, hy, sm.sqrt(sm.max(a_max * a_max - az * az, 0.0)), sm)
    return hx, hy, az


def _attitude_from_limited(limited, yaw_d, params: QuadrotorParams, sm):
    """solve_attitude_reference from _limited_specific_thrust's (hx, hy, az)."""
    m = params.mass
    a_min = 4.0 * params.Kf * params.min_rotor_speed ** 2 / m
    hx, hy, az = limited
    # az >= min_vertical_acceleration > 0, so the direction is always defined;
    # the minimum-thrust clamp changes only the magnitude, never the angles.
    a_norm = sm.sqrt(hx * hx + hy * hy + az * az)
    U1 = m * sm.max(a_norm, a_min)
    cy, sy = sm.cos(yaw_d), sm.sin(yaw_d)
    sin_roll = sm.min(sm.max((hx * sy - hy * cy) / a_norm, -1.0), 1.0)
    roll_d = sm.asin(sin_roll)
    pitch_d = sm.atan2(hx * cy + hy * sy, az)
    return U1, roll_d, pitch_d


def _shortfall_from_limited(acceleration_command, limited, params: QuadrotorParams, sm):
    """acceleration_shortfall from _limited_specific_thrust's (hx, hy, az)."""
    Ux, Uy, Uz = acceleration_command
    hx, hy, az = limited
    return sm.abs(Ux - hx) + sm.abs(Uy - hy) + sm.abs(params.gravity + Uz - az)


def solve_attitude_reference(acceleration_command, yaw_d, params: QuadrotorParams,
                             gains: BacksteppingGains, sm=DRAKE_MATH):
    """Solve R(roll_d, pitch_d, yaw_d) e_z U1/m = (Ux, Uy, g + Uz) (§3).

    yaw_d is the heading at which roll_d and pitch_d realise the thrust
    direction: the measured yaw (gains.heading = "measured") or the yaw
    reference (the paper); the caller picks it.

    Limits, applied in this order: g + Uz >= min_vertical_acceleration; the
    horizontal part is scaled so the tilt stays within tilt_limit; the total
    thrust stays within [4 Kf w_min^2, 4 Kf w_max^2] with vertical priority
    (the horizontal part shrinks first, then the vertical part is clipped).
    Valid at any yaw; never NaN for finite inputs. sm: quad_drake.scalar_math's
    functions for the scalar type.
    Returns (U1 [N], roll_d [rad], pitch_d [rad]).
    """
    return _attitude_from_limited(
        _limited_specific_thrust(acceleration_command, params, gains, sm), yaw_d, params, sm)


def acceleration_shortfall(acceleration_command, params: QuadrotorParams,
                           gains: BacksteppingGains, sm=DRAKE_MATH):
    """|requested - realised| specific thrust [m/s^2] (1-norm) after the limits of §3.

    Zero exactly when no limit of solve_attitude_reference acts. The position
    loop freezes its integrals while it is positive: an integral that keeps
    growing while the tilt limit holds the vehicle back would overshoot the
    target by what it stored.
    """
    return _shortfall_from_limited(
        acceleration_command, _limited_specific_thrust(acceleration_command, params, gains, sm),
        params, sm)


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

        def _construct(self, params: QuadrotorParams | None = None,
                       gains: BacksteppingGains | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.gains = (gains or BacksteppingGains()).validate()
            self.acceleration_command_input_port = self.DeclareVectorInputPort(
                "acceleration_command", 3)
            self.yaw_reference_input_port = self.DeclareVectorInputPort(
                "yaw_reference", 1)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self._sm = scalar_math(T)
            self._measured_heading = self.gains.effective_heading == "measured"

            # One solve per context serves all three outputs.
            self._solution_cache = self.DeclareCacheEntry(
                "solution", ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                          calc=self._calc_solution),
                {self.input_port_ticket(p.get_index())
                 for p in (self.acceleration_command_input_port,
                           self.yaw_reference_input_port, self.state_input_port)})
            self.thrust_output_port = self.DeclareVectorOutputPort(
                "thrust", 1, self._calc_thrust, {self._solution_cache.ticket()})
            self.attitude_reference_output_port = self.DeclareVectorOutputPort(
                "attitude_reference", 3, self._calc_attitude, {self._solution_cache.ticket()})
            self.acceleration_shortfall_output_port = self.DeclareVectorOutputPort(
                "acceleration_shortfall", 1, self._calc_shortfall,
                {self._solution_cache.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _calc_solution(self, context, value):
            sm = self._sm
            command = self.acceleration_command_input_port.Eval(context).tolist()
            limited = _limited_specific_thrust(command, self.params, self.gains, sm)
            yaw = self.yaw_reference_input_port.Eval(context).item()
            heading = (self.state_input_port.Eval(context).item(5) if self._measured_heading
                       else yaw)
            U1, roll, pitch = _attitude_from_limited(limited, heading, self.params, sm)
            value.set_value((U1, [roll, pitch, yaw],
                             _shortfall_from_limited(command, limited, self.params, sm)))

        def _calc_thrust(self, context, output):
            output.SetAtIndex(0, self._solution_cache.Eval(context)[0])

        def _calc_attitude(self, context, output):
            output.SetFromVector(self._solution_cache.Eval(context)[1])

        def _calc_shortfall(self, context, output):
            output.SetAtIndex(0, self._solution_cache.Eval(context)[2])

    return Impl


AttitudeReferenceSolver = AttitudeReferenceSolver_[None]
