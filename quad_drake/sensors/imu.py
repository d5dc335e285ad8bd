"""ImuSensor: an accelerometer and a gyroscope sampled from the plant (equations.md §13)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.laws import bind, warm_up
from quad_drake.laws.sources import inertial_measurement, random_walk_step
from quad_drake.sensors.config import ImuConfig

__all__ = ["ImuSensor", "imu_white_noise"]


def imu_white_noise(seed: int, k: int) -> np.ndarray:
    """The 12 standard normal draws of sample k: measurement noise (accel 3, gyro 3), then
    the bias steps (accel 3, gyro 3). A pure function of (seed, k), so a sample taken again
    (a re-initialised Context, a rejected step) is the same sample."""
    return np.random.default_rng([int(seed), int(k)]).standard_normal(12)


class ImuSensor(LeafSystem):
    """Samples an IMU at ``config.rate``: specific force and body rates with bias, noise, range.

    .. pydrake_system::

        name: ImuSensor
        input_ports:
        - specific_force
        - kinematics
        output_ports:
        - imu

    - specific_force (3): R^T (a + g e_z) [m/s^2], body frame (QuadrotorPlant's output).
    - kinematics (18): the plant's kinematics view; its body rates [rad/s] are read.
    - imu (6): the latest sample, accelerometer [m/s^2] then gyroscope [rad/s] (body
      axes), held between samples.

    Discrete state: the held sample (6), then the biases (accel 3 [m/s^2], gyro 3
    [rad/s]) and the sample index. A periodic update every 1/rate s (offset 0) takes
    sample k from the inputs at t_k = k / rate and the biases b_k, then steps the biases
    to b_{k+1} (the laws inertial_measurement and random_walk_step).
    """

    def __init__(self, config: ImuConfig):
        LeafSystem.__init__(self)
        self.config = c = config.validate()
        self._measure = bind(inertial_measurement, "numba")
        self._walk = bind(random_walk_step, "numba")
        warm_up(self._measure, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0)
        warm_up(self._walk, 0.0, 0.0, 1.0, 1.0)
        inf = math.inf
        self._densities = [c.accel_noise_density] * 3 + [c.gyro_noise_density] * 3
        self._walks = [c.accel_random_walk] * 3 + [c.gyro_random_walk] * 3
        self._limits = [c.accel_range or inf] * 3 + [c.gyro_range or inf] * 3
        initial = np.concatenate([np.zeros(6), c.accel_initial_bias, c.gyro_initial_bias, [0.0]])
        self._state = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / c.rate, 0.0, self._sample)
        self.specific_force_input_port = self.DeclareVectorInputPort("specific_force", 3)
        self.kinematics_input_port = self.DeclareVectorInputPort("kinematics", 18)
        self.imu_output_port = self.DeclareVectorOutputPort(
            "imu", 6, self._calc_imu, prerequisites_of_calc={self.xd_ticket()}
        )

    def _sample(self, context, discrete_state):
        x = context.get_discrete_state(self._state).CopyToVector()
        k = int(x[12])
        true = np.concatenate(
            [
                self.specific_force_input_port.Eval(context),
                self.kinematics_input_port.Eval(context)[15:18],
            ]
        )
        white = imu_white_noise(self.config.seed, k)
        rate = self.config.rate
        out = np.empty(13)
        for i in range(6):
            out[i] = self._measure(
                true[i], x[6 + i], white[i], self._densities[i], rate, self._limits[i]
            )
            out[6 + i] = self._walk(x[6 + i], white[6 + i], self._walks[i], rate)
        out[12] = k + 1
        discrete_state.get_mutable_vector(self._state).SetFromVector(out)

    def _calc_imu(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).CopyToVector()[:6])
