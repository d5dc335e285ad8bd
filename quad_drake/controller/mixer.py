"""Rotor mixer: the inverse of Eq. 10 with rotor speed limits (equations.md §1.3)."""

import numpy as np
from pydrake.math import max as smax
from pydrake.math import min as smin
from pydrake.math import sqrt
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.params import QuadrotorParams

__all__ = ["RotorMixer", "RotorMixer_", "mix", "integration_enabled"]

# Clipping [(rad/s)^2] at which the integrals are fully frozen. Tiny next to
# omega_max^2 = 67600 (rad/s)^2, so the freeze acts like an on/off switch, but
# it is written with min() so the law stays one expression for every scalar type.
_FREEZE_SCALE = 1.0


def mix(thrust_and_torques, params: QuadrotorParams):
    """Rotor speeds [rad/s] for U1 [N], U2 [N], U3 [N], U4 [N m], and the clipping.

    Squared speeds from the closed-form inverse of Eq. 10, clipped to
    [min_rotor_speed^2, max_rotor_speed^2], then square-rooted.
    Returns (omega (4,), clipping) where clipping = sum_i |omega_i^2 requested -
    omega_i^2 delivered| [(rad/s)^2] is zero exactly when no rotor clipped.
    """
    lo, hi = params.min_rotor_speed ** 2, params.max_rotor_speed ** 2
    requested = params.squared_speeds_from_thrust_and_torques(thrust_and_torques)
    omega, clipping = [], 0.0
    for w2 in requested:
        clipping = clipping + smax(w2 - hi, 0.0) + smax(lo - w2, 0.0)
        omega.append(sqrt(smin(smax(w2, lo), hi)))
    return np.array(omega), clipping


def integration_enabled(system, context, saturation_port):
    """1 while the mixer does not clip, falling to 0 as soon as it does.

    An unconnected saturation port counts as no clipping.
    """
    if not saturation_port.HasValue(context):
        return 1.0
    if not system.gains.anti_windup:
        return 1.0
    clipping = saturation_port.Eval(context)[0]
    return 1.0 - smin(clipping / _FREEZE_SCALE, 1.0)


@TemplateSystem.define("RotorMixer_")
def RotorMixer_(T):

    class Impl(LeafSystem_[T]):
        """Maps thrust and torques to rotor speeds within the rotor limits.

        .. pydrake_system::

            name: RotorMixer
            input_ports:
            - thrust_and_torques
            output_ports:
            - rotor_speeds
            - rotor_saturation

        - thrust_and_torques (4): U1 [N], U2 [N], U3 [N], U4 [N m] (Eq. 10).
        - rotor_speeds (4): omega_1..4 [rad/s], clipped to the rotor limits.
        - rotor_saturation (1): sum of |omega_i^2 requested - delivered|
          [(rad/s)^2]; zero when no rotor clipped.

        No state.
        """

        def _construct(self, params: QuadrotorParams | None = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self.params = (params or QuadrotorParams()).validate()
            self.thrust_and_torques_input_port = self.DeclareVectorInputPort(
                "thrust_and_torques", 4)
            self.rotor_speeds_output_port = self.DeclareVectorOutputPort(
                "rotor_speeds", 4, self._calc_speeds)
            self.rotor_saturation_output_port = self.DeclareVectorOutputPort(
                "rotor_saturation", 1, self._calc_saturation)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, converter=converter)

        def _mix(self, context):
            return mix(self.thrust_and_torques_input_port.Eval(context), self.params)

        def _calc_speeds(self, context, output):
            output.SetFromVector(self._mix(context)[0])

        def _calc_saturation(self, context, output):
            output.SetFromVector([self._mix(context)[1]])

    return Impl


RotorMixer = RotorMixer_[None]
