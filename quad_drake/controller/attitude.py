"""Rotational integral backstepping loop (equations.md §2.2)."""

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.controller.mixer import ROTOR_FREEZE_SCALE, integration_enabled
from quad_drake.laws import attitude, bind, mixer, target_for, warm_up
from quad_drake.laws.attitude import wrap_angle
from quad_drake.laws.layout import (
    S_GYRO,
    S_MIXER_CLIP,
    S_PAPER_FAITHFUL,
    backstepping_switches,
    gain_vector,
    vehicle_vector,
)
from quad_drake.params import QuadrotorParams

__all__ = ["AttitudeLoop", "AttitudeLoop_", "attitude_errors", "attitude_law", "wrap_angle"]

_NO_DERIVATIVES = np.zeros(6)


def attitude_errors(state, reference) -> np.ndarray:
    """(e1, e3, e5): desired minus measured roll, pitch, wrapped yaw [rad], any scalar."""
    return np.array(attitude.attitude_errors(state, reference))


def attitude_law(
    state, reference, derivatives, chi, thrust, params: QuadrotorParams, gains: BacksteppingGains
):
    """Torques (U2 [N], U3 [N], U4 [N m]) of the attitude loop, as a (3,) array, any scalar.

    state: plant 12-state; reference: desired (roll, pitch, yaw) [rad];
    derivatives: their rates [rad/s] then accelerations [rad/s^2] (6);
    chi: integrals of the (roll, pitch, wrapped yaw) errors [rad s];
    thrust: U1 [N], needed for Omega_r in the gyroscopic compensation.
    The law: quad_drake.laws.attitude.attitude_torques.
    """
    s = backstepping_switches(gains, params)
    return np.array(
        attitude.attitude_torques(
            state,
            reference,
            derivatives,
            chi,
            thrust,
            vehicle_vector(params),
            gain_vector(gains),
            s[S_PAPER_FAITHFUL] != 0,
            s[S_GYRO] != 0,
            s[S_MIXER_CLIP] != 0,
        )[:3]
    )


@TemplateSystem.define("AttitudeLoop_")
def AttitudeLoop_(T):

    class Impl(LeafSystem_[T]):
        """Attitude loop of the integral backstepping controller (§2.2).

        .. pydrake_system::

            name: AttitudeLoop
            input_ports:
            - state
            - attitude_reference
            - attitude_reference_derivatives
            - thrust
            - rotor_saturation
            output_ports:
            - torques
            - integrals

        - state (12): plant state.
        - attitude_reference (3): desired roll, pitch, yaw [rad].
        - attitude_reference_derivatives (6): their rates [rad/s] and
          accelerations [rad/s^2]; unconnected means zero (the paper).
        - thrust (1): U1 [N] (for the rotor speed sum Omega_r of the
          gyroscopic compensation).
        - rotor_saturation (1): how far the mixer's output is from the
          request [(rad/s)^2]; freezes the integrals while positive.
          Unconnected means no saturation.
        - torques (3): U2 [N], U3 [N] (roll/pitch thrust differences; torque
          = arm_length * U) and U4 [N m].

        - integrals (3): the state chi [rad s].

        State: chi = integrals of the roll, pitch and wrapped yaw errors [rad s].
        The default law inverts the exact Euler-angle rigid-body dynamics,
        cancelling the Coriolis (Omega x J Omega) and rotor gyroscopic
        terms; with gains.paper_faithful it is Eq. 12 (small angles).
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
            target = target_for(T)
            self._law = bind(attitude.attitude_torques, target)
            self._freeze = bind(mixer.freeze, target)
            self._errors = bind(attitude.attitude_errors, target)
            self._vehicle = np.array(vehicle_vector(self.params))
            self._gains = np.array(gain_vector(self.gains))
            switches = backstepping_switches(self.gains, self.params)
            self._small_angle = switches[S_PAPER_FAITHFUL] != 0
            self._gyro = switches[S_GYRO] != 0
            self._clip = switches[S_MIXER_CLIP] != 0
            warm_up(
                self._law,
                np.zeros(12),
                np.zeros(3),
                _NO_DERIVATIVES,
                np.zeros(3),
                1.0,
                self._vehicle,
                self._gains,
                self._small_angle,
                self._gyro,
                self._clip,
            )
            warm_up(self._errors, np.zeros(12), np.zeros(3))
            warm_up(self._freeze, 0.0, 1.0)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.attitude_reference_input_port = self.DeclareVectorInputPort(
                "attitude_reference", 3
            )
            self.attitude_reference_derivatives_input_port = self.DeclareVectorInputPort(
                "attitude_reference_derivatives", 6
            )
            self.thrust_input_port = self.DeclareVectorInputPort("thrust", 1)
            self.rotor_saturation_input_port = self.DeclareVectorInputPort("rotor_saturation", 1)
            index = self.DeclareContinuousState(3)
            # The integrals, for the rotor-speed loop (which evaluates the whole law again).
            self.integrals_output_port = self.DeclareStateOutputPort("integrals", index)
            used = (
                self.state_input_port,
                self.attitude_reference_input_port,
                self.attitude_reference_derivatives_input_port,
                self.thrust_input_port,
            )
            self.torques_output_port = self.DeclareVectorOutputPort(
                "torques",
                3,
                self._calc_torques,
                prerequisites_of_calc={self.input_port_ticket(p.get_index()) for p in used}
                | {self.xc_ticket()},
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _torques_and_errors(self, context):
            port = self.attitude_reference_derivatives_input_port
            derivatives = port.Eval(context) if port.HasValue(context) else _NO_DERIVATIVES
            return self._law(
                self.state_input_port.Eval(context),
                self.attitude_reference_input_port.Eval(context),
                derivatives,
                context.get_continuous_state_vector().CopyToVector(),
                self.thrust_input_port.Eval(context)[0],
                self._vehicle,
                self._gains,
                self._small_angle,
                self._gyro,
                self._clip,
            )

        def _calc_torques(self, context, output):
            output.SetFromVector(np.array(self._torques_and_errors(context)[:3]))

        def DoCalcTimeDerivatives(self, context, derivatives):
            enabled = integration_enabled(
                self, context, self._freeze, (self.rotor_saturation_input_port, ROTOR_FREEZE_SCALE)
            )
            errors = self._errors(
                self.state_input_port.Eval(context),
                self.attitude_reference_input_port.Eval(context),
            )
            derivatives.get_mutable_vector().SetFromVector(np.array([e * enabled for e in errors]))

    return Impl


AttitudeLoop = AttitudeLoop_[None]
