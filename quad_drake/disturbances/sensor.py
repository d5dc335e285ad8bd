"""Sensor noise and bias on the state the controller sees."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.disturbances.config import SensorNoiseConfig
from quad_drake.laws.sources import measured

__all__ = ["SensorNoise", "noise_sample", "noise_samples"]


def noise_samples(config: SensorNoiseConfig, count: int) -> np.ndarray:
    """The first ``count`` noise samples (count, 12); sample k is held over [k period,
    (k + 1) period).

    One random stream per seed, read in order, so a longer history starts with
    the samples of a shorter one: sample k is a pure function of (seed, k).
    """
    rng = np.random.default_rng(config.seed)
    return np.asarray(config.std) * rng.standard_normal((int(count), 12))


def noise_sample(config: SensorNoiseConfig, k: int) -> np.ndarray:
    """Sample k of noise_samples (the noise held over [k period, (k+1) period))."""
    return noise_samples(config, int(k) + 1)[-1]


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
        self._history = noise_samples(self.config, 1024)
        self._noise = self.DeclareDiscreteState(BasicVector(self._history[0]))
        self.DeclarePeriodicDiscreteUpdateEvent(self.config.period, 0.0, self._refresh)
        self.state_input_port = self.DeclareVectorInputPort("state", 12)
        self.measured_state_output_port = self.DeclareVectorOutputPort(
            "measured_state", 12, self._calc_measured_state
        )

    def _refresh(self, context, discrete_state):
        k = round(context.get_time() / self.config.period)
        if k >= len(self._history):
            self._history = noise_samples(self.config, 2 * k + 1)
        discrete_state.get_mutable_vector(self._noise).SetFromVector(self._history[k])

    def _calc_measured_state(self, context, output):
        noise = context.get_discrete_state(self._noise).CopyToVector()
        output.SetFromVector(measured(self.state_input_port.Eval(context), self._bias, noise))
