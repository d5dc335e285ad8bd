"""The body-rate loop of the "thrust_rates" action level: commanded rates -> torques.

``BodyRateController`` turns a collective thrust and body-rate commands into the rotor
mixer's request (U1..U4); the project's ``RotorMixer`` then makes rotor speeds of it within
the limits. The law (quad_drake.gym.laws.body_rate_torques) is a proportional loop with the
rigid body's gyroscopic term cancelled, tau = J K (Omega_cmd - Omega) + Omega x J Omega, so
each rate settles on its command as a first-order lag of time constant 1/K.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.gym import laws
from quad_drake.laws import bind, target_for, warm_up
from quad_drake.laws.layout import vehicle_vector
from quad_drake.params import QuadrotorParams

__all__ = ["BodyRateGains", "BodyRateController", "BodyRateController_"]


@dataclass(frozen=True)
class BodyRateGains:
    """Bandwidths K [1/s] of the body-rate loop, per body axis.

    Each rate follows its command as Omega_dot = K (Omega_cmd - Omega): a first-order lag
    of time constant 1/K (50 ms for roll and pitch, 100 ms for yaw by default) while the
    mixer is within the rotor limits. Behind a motor lag tau the loop is a second-order one,
    tau s^2 + s + K, with damping 1 / (2 sqrt(K tau)) (0.32 for K = 20 1/s and OS4's
    tau = 0.1196 s): lower K there for less overshoot.
    """

    roll: float = 20.0  # 1/s, about body x
    pitch: float = 20.0  # 1/s, about body y
    yaw: float = 10.0  # 1/s, about body z

    def validate(self, *, owner: str = "BodyRateGains") -> BodyRateGains:
        """Raises ValueError naming the first gain that is not a finite number > 0."""
        for name in ("roll", "pitch", "yaw"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or value <= 0
            ):
                raise ValueError(f"{owner}.{name} = {value!r}: must be a finite number > 0 (1/s)")
        return self

    def as_vector(self) -> np.ndarray:
        """(roll, pitch, yaw) [1/s], the law's k."""
        return np.array([self.roll, self.pitch, self.yaw], float)


@TemplateSystem.define("BodyRateController_")
def BodyRateController_(T):

    class Impl(LeafSystem_[T]):
        """Collective thrust and body-rate commands -> the rotor mixer's U1..U4.

        .. pydrake_system::

            name: BodyRateController
            input_ports:
            - command
            - kinematics
            output_ports:
            - thrust_and_torques

        - command (4): collective thrust T [N], then the body-rate commands p, q, r
          [rad/s] (about body x forward, y left, z up).
        - kinematics (18): the plant's kinematics view (quad_drake.plant.KINEMATICS_NAMES);
          its last three entries are the measured body rates [rad/s].
        - thrust_and_torques (4): U1 = T [N], U2 = tau_x / l [N], U3 = tau_y / l [N],
          U4 = tau_z [N m] (docs/equations.md §1.3), with tau = J K (Omega_cmd - Omega) +
          Omega x J Omega [N m] (quad_drake.gym.laws.body_rate_torques; gains: BodyRateGains).

        No state; direct feedthrough from both inputs. Converts to AutoDiffXd and
        Expression, so a diagram with it can be linearized.
        """

        def _construct(
            self,
            params: QuadrotorParams | None = None,
            gains: BodyRateGains | None = None,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.gains = (gains or BodyRateGains()).validate()
            self._law = bind(laws.rate_loop_thrust_and_torques, target_for(T))
            self._vehicle = np.array(vehicle_vector(self.params))
            self._k = self.gains.as_vector()
            warm_up(self._law, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, self._k, self._vehicle)
            self.command_input_port = self.DeclareVectorInputPort("command", 4)
            self.kinematics_input_port = self.DeclareVectorInputPort("kinematics", 18)
            self.thrust_and_torques_output_port = self.DeclareVectorOutputPort(
                "thrust_and_torques", 4, self._calc_thrust_and_torques
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.gains, converter=converter)

        def _calc_thrust_and_torques(self, context, output):
            c = self.command_input_port.Eval(context)
            k = self.kinematics_input_port.Eval(context)
            output.SetFromVector(
                np.array(
                    self._law(c[0], k[15], k[16], k[17], c[1], c[2], c[3], self._k, self._vehicle)
                )
            )

    return Impl


BodyRateController = BodyRateController_[None]
