"""Sources of the desired roll/pitch rates and accelerations (equations.md §2.4).

The attitude loop's law contains roll_d', pitch_d' (in e2, e4) and roll_d'',
pitch_d'' (in U2, U3). The paper sets them to zero. Two systems here supply
them instead: a second-order command filter on the solver's output, and the
differential-flatness feed-forward computed from the reference trajectory's
acceleration, jerk and snap.
"""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.params import QuadrotorParams
from quad_drake.scalar_math import DRAKE_MATH, scalar_math

__all__ = ["CommandFilter", "CommandFilter_", "FlatnessFeedforward",
           "FlatnessFeedforward_", "flatness_attitude_derivatives", "reference_within_limits"]


def _atan2_derivatives(y, dy, ddy, x, dx, ddx):
    """First and second time derivatives of atan2(y, x)."""
    r2 = x * x + y * y
    d1 = (x * dy - y * dx) / r2
    d2 = (x * ddy - y * ddx) / r2 - d1 * 2 * (x * dx + y * dy) / r2
    return d1, d2


def _gate(margin, sm, scale: float = 1e-9):
    """1 where margin >= scale, 0 where margin <= 0 (a steep ramp), for any scalar type.

    Inside the 1e-9-wide ramp the AutoDiff gradient is ~1e9; linearization
    points (hover) are far from it, where the gate is a constant 1 or 0.
    """
    return sm.min(1.0, sm.max(0.0, margin / scale))


def reference_within_limits(acceleration, params: QuadrotorParams, gains: BacksteppingGains,
                            sm=DRAKE_MATH):
    """1 if the reference acceleration alone passes the solver's limits unchanged, else 0.

    The limits of §3: g + a_z >= min_vertical_acceleration, tilt <= tilt_limit,
    |a + g e_z| <= max thrust / m. Where a limit acts the solver's angles are
    no longer the unlimited ones the flatness formulas differentiate.
    Written with squared norms and min/max so that it holds for every scalar
    type (sm: quad_drake.scalar_math's functions for it).
    """
    fx, fy, fz = acceleration[0], acceleration[1], acceleration[2] + params.gravity
    h2 = fx * fx + fy * fy
    tan_tilt = math.tan(gains.tilt_limit)
    a_max = params.max_thrust() / params.mass
    return (_gate(fz - gains.min_vertical_acceleration, sm)
            * _gate(fz * fz * tan_tilt * tan_tilt - h2, sm)
            * _gate(a_max * a_max - h2 - fz * fz, sm))


def flatness_attitude_derivatives(acceleration, jerk, snap, yaw, gravity, sm=DRAKE_MATH):
    """Rates [rad/s] and accelerations [rad/s^2] of roll_d, pitch_d along a reference.

    The desired angles of §3 (without limits) for the reference acceleration
    a_d are roll = atan2(w, rho), pitch = atan2(u, g + a_z), with
    u = f_x cos(yaw) + f_y sin(yaw), w = f_x sin(yaw) - f_y cos(yaw),
    rho = sqrt(u^2 + f_z^2), f = a_d + g e_z; they are differentiated
    analytically using the jerk and snap, for a constant yaw (sm:
    quad_drake.scalar_math's functions for the scalar type).
    Returns (roll_dot, pitch_dot, roll_ddot, pitch_ddot).
    """
    cy, sy = sm.cos(yaw), sm.sin(yaw)
    fx, fy, fz = acceleration[0], acceleration[1], acceleration[2] + gravity
    jx, jy, jz = jerk
    sx, s_y, sz = snap
    u, du, ddu = fx * cy + fy * sy, jx * cy + jy * sy, sx * cy + s_y * sy
    w, dw, ddw = fx * sy - fy * cy, jx * sy - jy * cy, sx * sy - s_y * cy
    pitch_dot, pitch_ddot = _atan2_derivatives(u, du, ddu, fz, jz, sz)
    rho = sm.sqrt(u * u + fz * fz)
    drho = (u * du + fz * jz) / rho
    ddrho = (du * du + u * ddu + jz * jz + fz * sz - drho * drho) / rho
    roll_dot, roll_ddot = _atan2_derivatives(w, dw, ddw, rho, drho, ddrho)
    return roll_dot, pitch_dot, roll_ddot, pitch_ddot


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

        def _construct(self, params: QuadrotorParams | None = None,
                       gains: BacksteppingGains | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.gains = (gains or BacksteppingGains()).validate()
            self._sm = scalar_math(T)
            self._measured_heading = self.gains.effective_heading == "measured"
            self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
            self.reference_jerk_snap_input_port = self.DeclareVectorInputPort(
                "reference_jerk_snap", 6)
            self.yaw_reference_input_port = self.DeclareVectorInputPort(
                "yaw_reference", 1)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.attitude_reference_derivatives_output_port = \
                self.DeclareVectorOutputPort("attitude_reference_derivatives", 6,
                                             self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _calc(self, context, output):
            sm = self._sm
            ref = self.reference_input_port.Eval(context).tolist()
            js = self.reference_jerk_snap_input_port.Eval(context).tolist()
            yaw = (self.state_input_port.Eval(context).item(5) if self._measured_heading
                   else self.yaw_reference_input_port.Eval(context).item())
            gate = reference_within_limits(ref[6:9], self.params, self.gains, sm)
            # Where the gate is 0 the formulas may divide by zero (g + a_z = 0):
            # evaluate them at a safe acceleration instead of masking a NaN.
            safe = [ref[6], ref[7], sm.max(ref[8], self.gains.min_vertical_acceleration
                                           - self.params.gravity)]
            droll, dpitch, ddroll, ddpitch = flatness_attitude_derivatives(
                safe, js[0:3], js[3:6], yaw, self.params.gravity, sm)
            zero = 0.0 * gate
            output.SetFromVector(np.array([gate * droll, gate * dpitch, zero,
                                           gate * ddroll, gate * ddpitch, zero]))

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
            self.attitude_reference_input_port = self.DeclareVectorInputPort(
                "attitude_reference", 3)
            self.DeclareContinuousState(4)
            self.attitude_reference_output_port = self.DeclareVectorOutputPort(
                "attitude_reference", 3, self._calc_reference)
            self.attitude_reference_derivatives_output_port = \
                self.DeclareVectorOutputPort("attitude_reference_derivatives", 6,
                                             self._calc_derivatives)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.gains, converter=converter)

        def _accelerations(self, context, x):
            wn, zeta = self.gains.filter_bandwidth, self.gains.filter_damping
            cmd = self.attitude_reference_input_port.Eval(context)
            return [wn * wn * (cmd[i] - x[i]) - 2 * zeta * wn * x[2 + i] for i in (0, 1)]

        def _calc_reference(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            yaw = self.attitude_reference_input_port.Eval(context)[2]
            output.SetFromVector(np.array([x[0], x[1], yaw]))

        def _calc_derivatives(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            acc = self._accelerations(context, x)
            output.SetFromVector(np.array([x[2], x[3], 0.0 * x[2], acc[0], acc[1],
                                           0.0 * x[2]]))

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector()
            acc = self._accelerations(context, x)
            derivatives.get_mutable_vector().SetFromVector(
                np.array([x[2], x[3], acc[0], acc[1]]))

    return Impl


FlatnessFeedforward = FlatnessFeedforward_[None]
CommandFilter = CommandFilter_[None]
