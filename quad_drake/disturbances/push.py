"""A push: a rectangular force pulse on the vehicle, as a source of the plant's disturbance."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.disturbances.config import PushConfig
from quad_drake.laws.sources import pulse

__all__ = ["PushForce"]


class PushForce(LeafSystem):
    """The force impulse / duration on [time, time + duration), zero otherwise.

    .. pydrake_system::

        name: PushForce
        output_ports:
        - disturbance

    - disturbance (6): the pulse's world force [N], then a zero body torque
      [N m].

    The pulse is switched by a discrete state updated at the start of every
    integrator step, not by the time of each evaluation: a step that ends at
    an edge then sees the old value in all its stages, and the step that
    starts there the new one. With the integrator stopping at both edges
    (``edges``, e.g. simulate(..., breakpoints=loop.breakpoints)) the
    momentum change is the impulse to the integrator's accuracy on a smooth
    input; without the stops the pulse is shifted to the step boundaries.
    """

    def __init__(self, config: PushConfig):
        LeafSystem.__init__(self)
        self.config = config.validate()
        self._force = np.concatenate([np.asarray(self.config.force, float), np.zeros(3)])
        self._on = self.DeclareDiscreteState(BasicVector([0.0]))
        self.DeclarePerStepDiscreteUpdateEvent(self._switch)
        self.disturbance_output_port = self.DeclareVectorOutputPort(
            "disturbance",
            6,
            self._calc_disturbance,
            prerequisites_of_calc={self.discrete_state_ticket(self._on)},
        )

    @property
    def edges(self) -> tuple[float, float]:
        """Start and end of the pulse [s]: times the integrator must stop at."""
        return self.config.edges

    def _switch(self, context, discrete_state):
        start, end = self.edges
        on = 1.0 if start <= context.get_time() < end else 0.0
        discrete_state.get_mutable_vector(self._on).SetAtIndex(0, on)

    def _calc_disturbance(self, context, output):
        on = context.get_discrete_state(self._on).GetAtIndex(0)
        output.SetFromVector(pulse(self._force, on))
