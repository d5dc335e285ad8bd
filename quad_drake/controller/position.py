"""Translational integral backstepping loop (equations.md §2.3)."""

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.controller.mixer import ROTOR_FREEZE_SCALE, integration_enabled
from quad_drake.scalar_math import scalar_math

# Acceleration shortfall [m/s^2] at which the integrals are fully frozen: a
# limit that removes a millimetre per second squared already counts.
_SHORTFALL_FREEZE_SCALE = 1e-3

__all__ = ["PositionLoop", "PositionLoop_", "position_law", "channel_coefficients",
           "position_coefficients",
           "position_command", "position_errors"]


def position_law(state, reference, chi, gains: BacksteppingGains):
    """Commanded accelerations (Ux, Uy, Uz) [m/s^2] and the integral rates.

    state: the plant's 12-state; reference: [p_d (m), v_d (m/s), a_d (m/s^2)]
    for x, y, z; chi: integrals of the position errors [m s] in x, y, z order.
    Uses Eq. (*) of §2.1 per axis: U = a_d + (1 - c_a^2 + lambda) e_a
    + (c_a + c_b) e_b - c_a lambda chi, with e_b = c_a e_a + v_d + lambda chi - v.
    The a_d feed-forward is dropped when gains.paper_faithful.
    Returns (U (3,), chi_dot (3,)) where chi_dot is the position error e_a [m].
    """
    return (np.array(position_command(state, reference, chi, position_coefficients(gains))),
            np.array(position_errors(state, reference)))


def channel_coefficients(gains: BacksteppingGains, axes) -> tuple:
    """Per axis: (c_a, lambda, 1 - c_a^2 + lambda, c_a + c_b, c_a lambda), the
    gain products of §2.1 (*), computed once per system rather than per step."""
    rows = []
    for axis in axes:
        c_a, c_b, lam = gains.channel(axis)
        rows.append((c_a, lam, 1 - c_a * c_a + lam, c_a + c_b, c_a * lam))
    return tuple(rows)


def position_coefficients(gains: BacksteppingGains) -> tuple:
    """channel_coefficients for x, y, z, and whether the a_d feed-forward is used."""
    return channel_coefficients(gains, ("x", "y", "z")), not gains.paper_faithful


def position_command(state, reference, chi, coefficients) -> list:
    """position_law's (Ux, Uy, Uz) [m/s^2] with position_coefficients(gains)."""
    rows, feedforward = coefficients
    U = []
    for i, (c_a, lam, k_a, k_b, k_chi) in enumerate(rows):
        e_a = reference[i] - state[i]
        e_b = c_a * e_a + reference[3 + i] + lam * chi[i] - state[6 + i]
        U.append((reference[6 + i] if feedforward else 0.0) + k_a * e_a + k_b * e_b
                 - k_chi * chi[i])
    return U


def position_errors(state, reference) -> list:
    """e_a = p_d - p for x, y, z [m] (position_law's integral rates)."""
    return [reference[0] - state[0], reference[1] - state[1], reference[2] - state[2]]


@TemplateSystem.define("PositionLoop_")
def PositionLoop_(T):

    class Impl(LeafSystem_[T]):
        """Position loop of the integral backstepping controller (§2.3).

        .. pydrake_system::

            name: PositionLoop
            input_ports:
            - state
            - reference
            - rotor_saturation
            - acceleration_shortfall
            output_ports:
            - acceleration_command

        - state (12): plant state (m, rad, m/s, rad/s).
        - reference (9): desired position [m], velocity [m/s] and acceleration
          [m/s^2], as TrajectorySource(traj, output_derivative_order=2) emits.
        - rotor_saturation (1): the mixer's clipping amount [(rad/s)^2]; while
          it is positive the integrals are frozen (anti-windup). Unconnected
          means no clipping.
        - acceleration_shortfall (1): what the attitude-reference solver's
          limits removed from the command [m/s^2]; while positive the
          integrals are frozen too. Unconnected means no limit.
        - acceleration_command (3): (Ux, Uy, Uz) [m/s^2], the acceleration the
          thrust must add to gravity compensation.

        State: chi = integrals of the x, y, z position errors [m s].
        """

        def _construct(self, gains: BacksteppingGains | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.gains = (gains or BacksteppingGains()).validate()
            self._coefficients = position_coefficients(self.gains)
            self._sm = scalar_math(T)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
            self.rotor_saturation_input_port = self.DeclareVectorInputPort(
                "rotor_saturation", 1)
            self.acceleration_shortfall_input_port = self.DeclareVectorInputPort(
                "acceleration_shortfall", 1)
            self.DeclareContinuousState(3)
            self.acceleration_command_output_port = self.DeclareVectorOutputPort(
                "acceleration_command", 3, self._calc_command,
                prerequisites_of_calc={
                    self.input_port_ticket(self.state_input_port.get_index()),
                    self.input_port_ticket(self.reference_input_port.get_index()),
                    self.xc_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.gains, converter=converter)

        def _calc_command(self, context, output):
            chi = context.get_continuous_state_vector().CopyToVector().tolist()
            output.SetFromVector(np.array(position_command(
                self.state_input_port.Eval(context).tolist(),
                self.reference_input_port.Eval(context).tolist(), chi, self._coefficients)))

        def DoCalcTimeDerivatives(self, context, derivatives):
            errors = position_errors(self.state_input_port.Eval(context).tolist(),
                                     self.reference_input_port.Eval(context).tolist())
            enabled = integration_enabled(
                self, context, (self.rotor_saturation_input_port, ROTOR_FREEZE_SCALE),
                (self.acceleration_shortfall_input_port, _SHORTFALL_FREEZE_SCALE),
                sm=self._sm)
            derivatives.get_mutable_vector().SetFromVector(
                np.array([e * enabled for e in errors]))

    return Impl


PositionLoop = PositionLoop_[None]
