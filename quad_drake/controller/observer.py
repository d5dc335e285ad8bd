"""The drag-aware controller's external-acceleration observer (docs/equations.md §16)."""

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.config import check_positive
from quad_drake.laws import bind, target_for
from quad_drake.laws.layout import vehicle_vector
from quad_drake.laws.observer import external_acceleration, observer_rates
from quad_drake.params import QuadrotorParams

__all__ = ["ExternalAccelerationObserver", "ExternalAccelerationObserver_", "add_observer"]


@TemplateSystem.define("ExternalAccelerationObserver_")
def ExternalAccelerationObserver_(T):

    class Impl(LeafSystem_[T]):
        """Estimates the acceleration that is not the rotors' thrust, and takes it out of
        the reference the controller tracks.

        .. pydrake_system::

            name: ExternalAccelerationObserver
            input_ports:
            - reference
            - specific_force
            - state
            - rotor_speeds
            output_ports:
            - compensated_reference
            - external_acceleration

        - reference (9): desired position [m], velocity [m/s], acceleration [m/s^2].
        - specific_force (3): the accelerometer's R^T (a + g e_z) [m/s^2] (body).
        - state (12): the Euler 12-state the controller sees (its attitude turns the
          specific force into the world frame).
        - rotor_speeds (4): the rotors' speeds [rad/s] (measured: the motor lag's state,
          or the commands on ideal rotors).
        - compensated_reference (9): the reference with a_d - a_ext, so the controller's
          feed-forward asks the thrust to cancel a_ext.
        - external_acceleration (3): the estimate a_ext [m/s^2] (world), the state.

        State: a_ext, a first-order low-pass (``bandwidth`` [rad/s]) of
        quad_drake.laws.observer.external_acceleration (drag, wind, pushes and the
        model's mass and thrust errors as one acceleration). No direct feedthrough
        from the measurements, so no algebraic loop through the controller.
        """

        def _construct(
            self, params: QuadrotorParams | None = None, bandwidth: float = 20.0, converter=None
        ):
            LeafSystem_[T].__init__(self, converter)
            check_positive("controller", "disturbance_observer_bandwidth", bandwidth)
            self.params = (params or QuadrotorParams()).validate()
            self.bandwidth = float(bandwidth)
            target = target_for(T)
            self._raw = bind(external_acceleration, target)
            self._rates = bind(observer_rates, target)
            self._vehicle = np.array(vehicle_vector(self.params))
            self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
            self.specific_force_input_port = self.DeclareVectorInputPort("specific_force", 3)
            self.state_input_port = self.DeclareVectorInputPort("state", 12)
            self.rotor_speeds_input_port = self.DeclareVectorInputPort("rotor_speeds", 4)
            index = self.DeclareContinuousState(BasicVector_[T](np.zeros(3)))
            self.compensated_reference_output_port = self.DeclareVectorOutputPort(
                "compensated_reference",
                9,
                self._calc_reference,
                prerequisites_of_calc={
                    self.input_port_ticket(self.reference_input_port.get_index()),
                    self.xc_ticket(),
                },
            )
            self.external_acceleration_output_port = self.DeclareStateOutputPort(
                "external_acceleration", index
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.bandwidth, converter=converter)

        def _calc_reference(self, context, output):
            reference = self.reference_input_port.Eval(context).copy()
            reference[6:9] = reference[6:9] - context.get_continuous_state_vector().CopyToVector()
            output.SetFromVector(reference)

        def DoCalcTimeDerivatives(self, context, derivatives):
            w = self.rotor_speeds_input_port.Eval(context)
            raw = self._raw(
                self.specific_force_input_port.Eval(context),
                self.state_input_port.Eval(context),
                w[0],
                w[1],
                w[2],
                w[3],
                self._vehicle,
            )
            estimate = context.get_continuous_state_vector().CopyToVector()
            derivatives.get_mutable_vector().SetFromVector(
                np.array(self._rates(raw, estimate, self.bandwidth))
            )

    return Impl


ExternalAccelerationObserver = ExternalAccelerationObserver_[None]


def add_observer(
    builder, params: QuadrotorParams, bandwidth: float, reference, specific_force, state
):
    """Adds an ExternalAccelerationObserver of ``bandwidth`` [rad/s] to ``builder`` when it
    is > 0, fed by the output ports ``reference`` (9), ``specific_force`` (3) and
    ``state`` (12); its rotor_speeds input is the caller's to connect. Returns (observer,
    the reference the controller reads): (None, ``reference``) when off."""
    if not bandwidth > 0:
        return None, reference
    observer = builder.AddNamedSystem(
        "disturbance_observer", ExternalAccelerationObserver(params, bandwidth)
    )
    builder.Connect(reference, observer.reference_input_port)
    builder.Connect(specific_force, observer.specific_force_input_port)
    builder.Connect(state, observer.state_input_port)
    return observer, observer.compensated_reference_output_port
