"""Sources of the desired roll/pitch rates and accelerations (equations.md §2.4).

The attitude loop's law contains roll_d', pitch_d' (in e2, e4) and roll_d'',
pitch_d'' (in U2, U3). The paper sets them to zero. Two systems here supply
them instead: a second-order command filter on the solver's output, and the
differential-flatness feed-forward computed from the reference trajectory's
acceleration, jerk and snap.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.laws import attitude_derivatives as laws
from quad_drake.laws import bind, target_for, warm_up
from quad_drake.laws.layout import gain_vector, vehicle_vector
from quad_drake.params import QuadrotorParams

__all__ = [
    "CommandFilter",
    "CommandFilter_",
    "FlatnessFeedforward",
    "FlatnessFeedforward_",
    "flatness_attitude_derivatives",
    "reference_within_limits",
]


def reference_within_limits(acceleration, params: QuadrotorParams, gains: BacksteppingGains):
    """1 if the reference acceleration alone passes the solver's limits unchanged, else 0.

    Any scalar type; the law: quad_drake.laws.attitude_derivatives.
    """
    ax, ay, az = acceleration
    return laws.reference_within_limits(ax, ay, az, vehicle_vector(params), gain_vector(gains))


def flatness_attitude_derivatives(acceleration, jerk, snap, yaw, gravity):
    """(roll_dot, pitch_dot, roll_ddot, pitch_ddot) [rad/s, rad/s^2] of §3's angles along a
    reference with acceleration [m/s^2], jerk [m/s^3] and snap [m/s^4], at constant yaw [rad]."""
    return laws.flatness_attitude_derivatives(*acceleration, (*jerk, *snap), yaw, gravity)


@TemplateSystem.define("FlatnessFeedforward_")
def FlatnessFeedforward_(T):

    class Impl(LeafSystem_[T]):
        """Desired roll/pitch rates and accelerations from the reference (§2.4 b).

        .. pydrake_system::

            name: FlatnessFeedforward
            input_ports:
            - reference
            - reference_jerk_snap
            - yaw_reference
            - state
            output_ports:
            - attitude_reference_derivatives

        - reference (9): desired position [m], velocity [m/s], acceleration [m/s^2].
        - reference_jerk_snap (6): desired jerk [m/s^3] and snap [m/s^4], e.g.
          TrajectorySource(traj.derivative(3), output_derivative_order=1).
        - yaw_reference (1): desired yaw [rad], taken as constant.
        - state (12): the plant state; with gains.effective_heading ==
          "measured" its yaw is the heading the angles are differentiated
          at, the same as the attitude-reference solver's (unused, and may
          stay unconnected, with "reference").
        - attitude_reference_derivatives (6): roll_d', pitch_d', 0 [rad/s],
          roll_d'', pitch_d'', 0 [rad/s^2]; all zero while the reference
          acceleration itself would hit a limit of the attitude-reference
          solver (the commanded angles are then not the differentiated ones).

        No state.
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
            self._law = bind(laws.flatness_feedforward, target_for(T))
            self._vehicle = np.array(vehicle_vector(self.params))
            self._gains = np.array(gain_vector(self.gains))
            self._measured_heading = self.gains.effective_heading == "measured"
            warm_up(self._law, np.zeros(9), np.zeros(6), 0.0, self._vehicle, self._gains)
            self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
            self.reference_jerk_snap_input_port = self.DeclareVectorInputPort(
                "reference_jerk_snap", 6
            )
            self.yaw_reference_input_port = self.DeclareVectorInputPort("yaw_reference", 1)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.attitude_reference_derivatives_output_port = self.DeclareVectorOutputPort(
                "attitude_reference_derivatives", 6, self._calc
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _calc(self, context, output):
            yaw = (
                self.state_input_port.Eval(context)[5]
                if self._measured_heading
                else self.yaw_reference_input_port.Eval(context)[0]
            )
            output.SetFromVector(
                np.array(
                    self._law(
                        self.reference_input_port.Eval(context),
                        self.reference_jerk_snap_input_port.Eval(context),
                        yaw,
                        self._vehicle,
                        self._gains,
                    )
                )
            )

    return Impl


@TemplateSystem.define("CommandFilter_")
def CommandFilter_(T):

    class Impl(LeafSystem_[T]):
        """Second-order command filter on the desired roll and pitch.

        roll_f'' = wn^2 (roll_d - roll_f) - 2 zeta wn roll_f' (same for pitch),
        with wn = gains.filter_bandwidth [rad/s], zeta = gains.filter_damping.

        .. pydrake_system::

            name: CommandFilter
            input_ports:
            - attitude_reference
            output_ports:
            - attitude_reference
            - attitude_reference_derivatives

        - attitude_reference (input, 3): desired roll, pitch, yaw [rad].
        - attitude_reference (output, 3): filtered roll, pitch [rad]; the yaw
          passes through.
        - attitude_reference_derivatives (6): filtered rates [rad/s] and
          accelerations [rad/s^2] (zero for yaw).

        State: [roll_f, pitch_f, roll_f', pitch_f'] (rad, rad/s), level at rest.
        """

        def _construct(self, gains: BacksteppingGains | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.gains = (gains or BacksteppingGains()).validate()
            self._law = bind(laws.filter_accelerations, target_for(T))
            self._gains = np.array(gain_vector(self.gains))
            warm_up(self._law, 0.0, 0.0, np.zeros(4), self._gains)
            self.attitude_reference_input_port = self.DeclareVectorInputPort(
                "attitude_reference", 3
            )
            self.DeclareContinuousState(4)
            self.attitude_reference_output_port = self.DeclareVectorOutputPort(
                "attitude_reference", 3, self._calc_reference
            )
            self.attitude_reference_derivatives_output_port = self.DeclareVectorOutputPort(
                "attitude_reference_derivatives", 6, self._calc_derivatives
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.gains, converter=converter)

        def _accelerations(self, context, x):
            cmd = self.attitude_reference_input_port.Eval(context)
            return self._law(cmd[0], cmd[1], x, self._gains)

        def _calc_reference(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            yaw = self.attitude_reference_input_port.Eval(context)[2]
            output.SetFromVector(np.array([x[0], x[1], yaw]))

        def _calc_derivatives(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            acc = self._accelerations(context, x)
            output.SetFromVector(np.array([x[2], x[3], 0.0 * x[2], acc[0], acc[1], 0.0 * x[2]]))

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector()
            acc = self._accelerations(context, x)
            derivatives.get_mutable_vector().SetFromVector(np.array([x[2], x[3], acc[0], acc[1]]))

    return Impl


FlatnessFeedforward = FlatnessFeedforward_[None]
CommandFilter = CommandFilter_[None]
