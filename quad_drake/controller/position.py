"""Translational integral backstepping loop (equations.md §2.3)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.controller.mixer import ROTOR_FREEZE_SCALE, integration_enabled
from quad_drake.laws import bind, mixer, position, target_for, warm_up
from quad_drake.laws.attitude_reference import SHORTFALL_FREEZE_SCALE
from quad_drake.laws.layout import gain_vector

__all__ = ["PositionLoop", "PositionLoop_", "position_law"]


def position_law(state, reference, chi, gains: BacksteppingGains):
    """Commanded accelerations (Ux, Uy, Uz) [m/s^2] and the integral rates, any scalar.

    state: the plant's 12-state; reference: [p_d (m), v_d (m/s), a_d (m/s^2)]
    for x, y, z; chi: integrals of the position errors [m s] in x, y, z order.
    Eq. (*) of §2.1 per axis (quad_drake.laws.position); the a_d feed-forward
    is dropped when gains.paper_faithful. Returns (U (3,), chi_dot (3,))
    where chi_dot is the position error e_a [m].
    """
    out = position.position_command(
        state, reference, chi, gain_vector(gains), not gains.paper_faithful
    )
    return np.array(out[:3]), np.array(out[3:])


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
            - integrals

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
        - integrals (3): the state chi [m s].

        State: chi = integrals of the x, y, z position errors [m s].
        """

        def _construct(self, gains: BacksteppingGains | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.gains = (gains or BacksteppingGains()).validate()
            target = target_for(T)
            self._law = bind(position.position_command, target)
            self._freeze = bind(mixer.freeze, target)
            self._gains = np.array(gain_vector(self.gains))
            self._feedforward = not self.gains.paper_faithful
            warm_up(
                self._law, np.zeros(12), np.zeros(9), np.zeros(3), self._gains, self._feedforward
            )
            warm_up(self._freeze, 0.0, 1.0)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
            self.rotor_saturation_input_port = self.DeclareVectorInputPort("rotor_saturation", 1)
            self.acceleration_shortfall_input_port = self.DeclareVectorInputPort(
                "acceleration_shortfall", 1
            )
            index = self.DeclareContinuousState(3)
            # The integrals, for the rotor-speed loop (which evaluates the whole law again).
            self.integrals_output_port = self.DeclareStateOutputPort("integrals", index)
            # One law evaluation per context serves the output and the integrals' rates.
            self._law_cache = self.DeclareCacheEntry(
                "position law",
                ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_law),
                {
                    self.input_port_ticket(self.state_input_port.get_index()),
                    self.input_port_ticket(self.reference_input_port.get_index()),
                    self.xc_ticket(),
                },
            )
            self.acceleration_command_output_port = self.DeclareVectorOutputPort(
                "acceleration_command", 3, self._calc_command, {self._law_cache.ticket()}
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.gains, converter=converter)

        def _calc_law(self, context, value):
            chi = context.get_continuous_state_vector().CopyToVector()
            value.set_value(
                self._law(
                    self.state_input_port.Eval(context),
                    self.reference_input_port.Eval(context),
                    chi,
                    self._gains,
                    self._feedforward,
                )
            )

        def _calc_command(self, context, output):
            output.SetFromVector(np.array(self._law_cache.Eval(context)[:3]))

        def DoCalcTimeDerivatives(self, context, derivatives):
            enabled = integration_enabled(
                self,
                context,
                self._freeze,
                (self.rotor_saturation_input_port, ROTOR_FREEZE_SCALE),
                (self.acceleration_shortfall_input_port, SHORTFALL_FREEZE_SCALE),
            )
            errors = self._law_cache.Eval(context)[3:]
            derivatives.get_mutable_vector().SetFromVector(np.array([e * enabled for e in errors]))

    return Impl


PositionLoop = PositionLoop_[None]
