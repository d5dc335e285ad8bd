"""The ports, law cache and anti-windup integral the peer controllers share.

A peer controller (controller/lqr.py, controller/geometric.py) is a
LeafSystem with IntegralBacksteppingController's ports whose math is one
composed law (quad_drake.laws.lqr.lqr_controller,
quad_drake.laws.geometric.geometric_controller) of::

    (state (12), reference (9), yaw_reference, jerk_snap (6), integrals (3), *parameters)

(the geometric law reads the plant's kinematics view (18) instead of the
Euler 12-state: its input port is then "kinematics", and ``reads_kinematics``
is True)
returning the 15-tuple (rotor speeds [rad/s] (4), requested U1..U4 (4),
attitude reference [rad] (3), the mixer's clipping, the integrals'
derivatives (3)). It is evaluated once per context; the three outputs and
the integrals' derivative read it.
"""

from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import ValueProducer

from quad_drake.laws import bind, target_for, warm_up
from quad_drake.laws.rotation import N_KINEMATICS

if TYPE_CHECKING:
    # What the mixin is mixed into, for the checker: the LeafSystem_[T] methods it calls.
    from pydrake.systems.framework import LeafSystem as _MixedInto
else:
    _MixedInto = object

__all__ = ["PeerControllerPorts"]

# Where the composed law's result holds each output.
ROTOR_SPEEDS, THRUST_AND_TORQUES, ATTITUDE_REFERENCE = slice(0, 4), slice(4, 8), slice(8, 11)
INTEGRAL_RATES = slice(12, 15)
_ZEROS3, _ZEROS6 = np.zeros(3), np.zeros(6)


class PeerControllerPorts(_MixedInto):
    """Mixin for a LeafSystem_[T] subclass: ports, state and cache around one composed law.

    It must come before LeafSystem_[T] among the bases, so that its
    DoCalcTimeDerivatives overrides the framework's. ``law_parameters``: the
    law's arguments after the integrals (the same on every scalar type).
    """

    def _declare_peer_ports(
        self, T, law, parameters, *, jerk_snap: bool, integral: bool, kinematics: bool = False
    ) -> None:
        """Binds ``law`` for T with its trailing ``parameters`` (compiled now for float) and
        declares the ports, the law cache and (``integral``) 3 position-error integrals [m s].
        ``kinematics``: the law reads the kinematics view (18) on an input port of that
        name, not the Euler 12-state on "state"; either is ``state_input_port``."""
        self._integral = integral
        self._law = bind(law, target_for(T))
        self.law_parameters = tuple(parameters)
        self.reads_kinematics = kinematics
        size = N_KINEMATICS if kinematics else 12
        at_rest = np.zeros(size)
        if kinematics:
            at_rest[6:15] = np.eye(3).ravel()
        warm_up(self._law, at_rest, np.zeros(9), 0.0, _ZEROS6, _ZEROS3, *self.law_parameters)
        self.state_input_port = self.DeclareVectorInputPort(
            "kinematics" if kinematics else "state", size
        )
        self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
        self.yaw_reference_input_port = self.DeclareVectorInputPort("yaw_reference", 1)
        inputs = [self.state_input_port, self.reference_input_port, self.yaw_reference_input_port]
        self.reference_jerk_snap_input_port = None
        if jerk_snap:
            self.reference_jerk_snap_input_port = self.DeclareVectorInputPort(
                "reference_jerk_snap", 6
            )
            inputs.append(self.reference_jerk_snap_input_port)
        if integral:
            self.DeclareContinuousState(3)
        tickets = {self.input_port_ticket(p.get_index()) for p in inputs}
        tickets.add(self.xc_ticket())
        self._law_cache = self.DeclareCacheEntry(
            "law",
            ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_law),
            tickets,
        )
        deps = {self._law_cache.ticket()}
        self.rotor_speeds_output_port = self.DeclareVectorOutputPort(
            "rotor_speeds", 4, self._calc_rotor_speeds, deps
        )
        self.thrust_and_torques_output_port = self.DeclareVectorOutputPort(
            "thrust_and_torques", 4, self._calc_thrust_and_torques, deps
        )
        self.attitude_reference_output_port = self.DeclareVectorOutputPort(
            "attitude_reference", 3, self._calc_attitude_reference, deps
        )

    @property
    def needs_jerk_snap(self) -> bool:
        """Whether the reference_jerk_snap input exists and must be connected."""
        return self.reference_jerk_snap_input_port is not None

    def _calc_law(self, context, value):
        js = self.reference_jerk_snap_input_port.Eval(context) if self.needs_jerk_snap else _ZEROS6
        # Without the state the law still reads three integrals: zeros.
        integrals = (
            context.get_continuous_state_vector().CopyToVector() if self._integral else _ZEROS3
        )
        value.set_value(
            self._law(
                self.state_input_port.Eval(context),
                self.reference_input_port.Eval(context),
                self.yaw_reference_input_port.Eval(context)[0],
                js,
                integrals,
                *self.law_parameters,
            )
        )

    def _calc_rotor_speeds(self, context, output):
        output.SetFromVector(np.array(self._law_cache.Eval(context)[ROTOR_SPEEDS]))

    def _calc_thrust_and_torques(self, context, output):
        output.SetFromVector(np.array(self._law_cache.Eval(context)[THRUST_AND_TORQUES]))

    def _calc_attitude_reference(self, context, output):
        output.SetFromVector(np.array(self._law_cache.Eval(context)[ATTITUDE_REFERENCE]))

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self._integral:
            derivatives.get_mutable_vector().SetFromVector(
                np.array(self._law_cache.Eval(context)[INTEGRAL_RATES])
            )
