"""The ports, law cache and anti-windup integral the peer controllers share.

A peer controller (controller/lqr.py, controller/geometric.py) is a
LeafSystem with IntegralBacksteppingController's ports. Its ``_calc_law``
computes, once per context, the tuple (rotor speeds [rad/s], requested U1..U4,
attitude reference [rad], the mixer's clipping measure), which the three
outputs and the integral's derivative read.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import ValueProducer

from quad_drake.controller.mixer import ROTOR_FREEZE_SCALE

__all__ = ["PeerControllerPorts"]


class PeerControllerPorts:
    """Mixin for a LeafSystem_[T] subclass that defines ``_calc_law(context, value)``.

    It must come before LeafSystem_[T] among the bases, so that its
    DoCalcTimeDerivatives overrides the framework's.
    """

    def _declare_peer_ports(self, *, jerk_snap: bool, integral: bool) -> None:
        """Declares the ports, the law cache and (``integral``) 3 position-error integrals [m s]."""
        self._integral = integral
        self.state_input_port = self.DeclareVectorInputPort("state", 12)
        self.reference_input_port = self.DeclareVectorInputPort("reference", 9)
        self.yaw_reference_input_port = self.DeclareVectorInputPort("yaw_reference", 1)
        inputs = [self.state_input_port, self.reference_input_port,
                  self.yaw_reference_input_port]
        self.reference_jerk_snap_input_port = None
        if jerk_snap:
            self.reference_jerk_snap_input_port = self.DeclareVectorInputPort(
                "reference_jerk_snap", 6)
            inputs.append(self.reference_jerk_snap_input_port)
        if integral:
            self.DeclareContinuousState(3)
        tickets = {self.input_port_ticket(p.get_index()) for p in inputs}
        tickets.add(self.xc_ticket())
        self._law_cache = self.DeclareCacheEntry(
            "law", ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                 calc=self._calc_law), tickets)
        deps = {self._law_cache.ticket()}
        self.rotor_speeds_output_port = self.DeclareVectorOutputPort(
            "rotor_speeds", 4, self._calc_rotor_speeds, deps)
        self.thrust_and_torques_output_port = self.DeclareVectorOutputPort(
            "thrust_and_torques", 4, self._calc_thrust_and_torques, deps)
        self.attitude_reference_output_port = self.DeclareVectorOutputPort(
            "attitude_reference", 3, self._calc_attitude_reference, deps)

    @property
    def needs_jerk_snap(self) -> bool:
        """Whether the reference_jerk_snap input exists and must be connected."""
        return self.reference_jerk_snap_input_port is not None

    def _jerk_snap(self, context):
        """The reference jerk and snap as a list, or None without that input."""
        return (self.reference_jerk_snap_input_port.Eval(context).tolist()
                if self.needs_jerk_snap else None)

    def _integrals(self, context) -> list:
        """The position-error integrals [m s], or [] without them."""
        return (context.get_continuous_state_vector().CopyToVector().tolist()
                if self._integral else [])

    def _calc_rotor_speeds(self, context, output):
        output.SetFromVector(self._law_cache.Eval(context)[0])

    def _calc_thrust_and_torques(self, context, output):
        output.SetFromVector(self._law_cache.Eval(context)[1])

    def _calc_attitude_reference(self, context, output):
        output.SetFromVector(self._law_cache.Eval(context)[2])

    def DoCalcTimeDerivatives(self, context, derivatives):
        # Conditional integration: the integrals stop while the mixer clips.
        if not self._integral:
            return
        state = self.state_input_port.Eval(context)
        reference = self.reference_input_port.Eval(context)
        clipping = self._law_cache.Eval(context)[3]
        enabled = 1.0 - self._sm.min(clipping / ROTOR_FREEZE_SCALE, 1.0)
        derivatives.get_mutable_vector().SetFromVector(
            np.array([(state[i] - reference[i]) * enabled for i in range(3)]))
