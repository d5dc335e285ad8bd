"""Sensor noise and bias on the state the controller sees."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.disturbances.config import SensorNoiseConfig

__all__ = ["SensorNoise", "noise_sample"]


def noise_sample(config: SensorNoiseConfig, k: int) -> np.ndarray:
    """The noise held over [k period, (k+1) period): a pure function of (seed, k)."""
    rng = np.random.default_rng((config.seed, int(k)))
    return np.asarray(config.std) * rng.standard_normal(12)


class SensorNoise(LeafSystem):
    """measured_state = state + bias + noise, the noise sampled and held.

    .. pydrake_system::

        name: SensorNoise
        input_ports:
        - state
        output_ports:
        - measured_state

    - state (12): the plant's true state.
    - measured_state (12): what the controller sees, same units and order.

    The held noise is the discrete state, refreshed by a periodic update
    every ``config.period`` s (offset 0); sample k is noise_sample(config, k),
    so re-running or re-initialising a Context gives the same sequence.
    """

    def __init__(self, config: SensorNoiseConfig):
        LeafSystem.__init__(self)
        self.config = config.validate()
        self._bias = np.asarray(self.config.bias, float)
        self._noise = self.DeclareDiscreteState(BasicVector(noise_sample(self.config, 0)))
        self.DeclarePeriodicDiscreteUpdateEvent(self.config.period, 0.0, self._refresh)
        self.state_input_port = self.DeclareVectorInputPort("state", 12)
        self.measured_state_output_port = self.DeclareVectorOutputPort(
            "measured_state", 12, self._calc_measured_state)

    def _refresh(self, context, discrete_state):
        k = round(context.get_time() / self.config.period)
        discrete_state.get_mutable_vector(self._noise).SetFromVector(
            noise_sample(self.config, k))

    def _calc_measured_state(self, context, output):
        noise = context.get_discrete_state(self._noise).CopyToVector()
        output.SetFromVector(self.state_input_port.Eval(context) + self._bias + noise)
