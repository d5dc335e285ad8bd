"""MocapSensor: the plant's pose sampled, noisy, late and sometimes lost (equations.md §13.2)."""

from __future__ import annotations

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.sensors.config import MocapConfig

__all__ = ["MocapSensor", "mocap_draws"]


def mocap_draws(seed: int, k: int) -> np.ndarray:
    """Sample k's draws: position noise (3), attitude noise (3) standard normal, then the
    dropout's uniform (1). A pure function of (seed, k)."""
    rng = np.random.default_rng([int(seed), int(k), 1])
    return np.concatenate([rng.standard_normal(6), rng.uniform(size=1)])


def _perturbed(R: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of R exp(hat(angle)) (a body-frame error rotation)."""
    theta = float(np.linalg.norm(angle))
    if theta == 0.0:
        error = np.eye(3)
    else:
        k = angle / theta
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        error = np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * K @ K
    q = RotationMatrix(R @ error).ToQuaternion()
    return np.array([q.w(), q.x(), q.y(), q.z()])


class MocapSensor(LeafSystem):
    """Position and attitude measurements at ``config.rate``, delayed by ``config.latency``.

    .. pydrake_system::

        name: MocapSensor
        input_ports:
        - kinematics
        output_ports:
        - mocap

    - kinematics (18): the plant's kinematics view (position [m], rotation).
    - mocap (8): the latest delivered measurement: position [m] (3), attitude as a unit
      quaternion (w, x, y, z), and valid (1 when that sample arrived, 0 when it was lost:
      the pose is then the last one delivered).

    Discrete state: the output (8), then the samples in flight (latency x rate of them,
    8 numbers each as the output's, oldest first; "not yet taken" before t = 0) and the
    sample index. A periodic update every 1/rate s takes sample k and delivers sample
    k - latency x rate.
    """

    def __init__(self, config: MocapConfig):
        LeafSystem.__init__(self)
        self.config = c = config.validate()
        self.delay = int(round(c.latency * c.rate))
        nothing = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])  # no pose, not valid
        initial = np.concatenate([nothing, np.tile(nothing, self.delay), [0.0]])
        self._state = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / c.rate, 0.0, self._sample)
        self.kinematics_input_port = self.DeclareVectorInputPort("kinematics", 18)
        self.mocap_output_port = self.DeclareVectorOutputPort(
            "mocap", 8, self._calc_mocap, prerequisites_of_calc={self.xd_ticket()}
        )

    def _sample(self, context, discrete_state):
        x = context.get_discrete_state(self._state).CopyToVector()
        k, d = int(x[-1]), self.delay
        kin = self.kinematics_input_port.Eval(context)
        draws = mocap_draws(self.config.seed, k)
        R = np.array(kin[6:15]).reshape(3, 3).T  # columns -> matrix
        sample = np.concatenate(
            [
                kin[0:3] + self.config.position_std * draws[0:3],
                _perturbed(R, self.config.attitude_std * draws[3:6]),
                [1.0 if draws[6] >= self.config.dropout else 0.0],
            ]
        )
        out = x.copy()
        if d:
            flight = x[8 : 8 + 8 * d].reshape(d, 8)
            delivered = flight[0].copy()
            out[8 : 8 + 8 * d] = np.vstack([flight[1:], sample[None, :]]).ravel()
        else:
            delivered = sample
        if delivered[7] == 1.0:
            out[:7] = delivered[:7]
        out[7] = delivered[7]
        out[-1] = k + 1
        discrete_state.get_mutable_vector(self._state).SetFromVector(out)

    def _calc_mocap(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).CopyToVector()[:8])
