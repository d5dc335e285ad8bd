"""Rotor mixer: the inverse of Eq. 10 within the rotor speed limits (docs/equations.md §1.3, §3.1).

Two ways to meet the limits (the law: quad_drake.laws.mixer.mix):
- "clip" (the paper): each rotor's squared speed is clipped on its own. When
  the request is out of reach this changes every channel at once: a large yaw
  demand, for instance, pins the rotors at (max, 0, max, 0) and leaves no
  roll, pitch or thrust authority.
- "desaturating" (default): the channels are given up in order of
  importance for staying upright, the way PX4's multirotor mixer does in its
  roll-pitch "airmode": roll and pitch first (scaled together so the torque
  keeps its direction), then the collective thrust is moved as little as
  possible to fit them, and yaw gets only what room is left.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from quad_drake.controller.gains import MIXER_MODES
from quad_drake.laws import bind, mixer, target_for, warm_up
from quad_drake.laws.layout import vehicle_vector
from quad_drake.laws.mixer import ROTOR_FREEZE_SCALE
from quad_drake.params import QuadrotorParams

__all__ = [
    "RotorMixer",
    "RotorMixer_",
    "MIXER_MODES",
    "mix",
    "integration_enabled",
    "ROTOR_FREEZE_SCALE",
]


def _check_mode(mode: str):
    if mode not in MIXER_MODES:
        raise ValueError(f"mixer mode = {mode!r}: valid modes are {', '.join(MIXER_MODES)}")


def mix(thrust_and_torques, params: QuadrotorParams, *, mode: str = "desaturating"):
    """Rotor speeds [rad/s] for U1 [N], U2 [N], U3 [N], U4 [N m], and the clipping.

    mode: "desaturating" or "clip" (see the module docstring). The squared
    speeds stay within [min_rotor_speed^2, max_rotor_speed^2]. Returns
    (omega (4,), clipping) where clipping = sum_i |omega_i^2 requested -
    omega_i^2 delivered| [(rad/s)^2] is zero exactly when the request was
    within the limits. Any scalar type.
    """
    _check_mode(mode)
    U1, U2, U3, U4 = thrust_and_torques
    *omega, clipping = mixer.mix(U1, U2, U3, U4, vehicle_vector(params), mode == "clip")
    return np.array(omega), clipping


def integration_enabled(system, context, freeze, *saturation_ports):
    """1 while no limit acts, falling to 0 as soon as one does (conditional integration).

    freeze: quad_drake.laws.mixer.freeze bound for the system's scalar type;
    saturation_ports: (port, scale) pairs; a port carries how much a limit
    removed (zero when none acts) and ``scale`` is the amount at which the
    integrals are fully frozen. Unconnected ports count as no limit.
    """
    enabled = 1.0
    if not system.gains.anti_windup:
        return enabled
    for port, scale in saturation_ports:
        if port.HasValue(context):
            enabled = enabled * freeze(port.Eval(context).item(), scale)
    return enabled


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
        - rotor_speeds (4): omega_1..4 [rad/s], within the rotor limits.
        - rotor_saturation (1): sum of |omega_i^2 requested - delivered|
          [(rad/s)^2]; zero when the request was within the limits.

        ``mode`` is "desaturating" (roll/pitch, then thrust, then yaw) or
        "clip" (each rotor on its own, the paper). No state.
        """

        def _construct(
            self, params: QuadrotorParams | None = None, mode: str = "desaturating", converter=None
        ):
            LeafSystem_[T].__init__(self, converter)
            if mode not in MIXER_MODES:
                raise ValueError(
                    f"RotorMixer mode = {mode!r}: valid modes are {', '.join(MIXER_MODES)}"
                )
            self.params = (params or QuadrotorParams()).validate()
            self.mode = mode
            self._mix = bind(mixer.mix, target_for(T))
            self._vehicle = np.array(vehicle_vector(self.params))
            self._clip = mode == "clip"
            warm_up(self._mix, 0.0, 0.0, 0.0, 0.0, self._vehicle, self._clip)
            self.thrust_and_torques_input_port = self.DeclareVectorInputPort(
                "thrust_and_torques", 4
            )
            # Both outputs read one mix per context.
            self._mix_cache = self.DeclareCacheEntry(
                "mix",
                ValueProducer(allocate=lambda: AbstractValue.Make(None), calc=self._calc_mix),
                {self.input_port_ticket(self.thrust_and_torques_input_port.get_index())},
            )
            self.rotor_speeds_output_port = self.DeclareVectorOutputPort(
                "rotor_speeds", 4, self._calc_speeds, {self._mix_cache.ticket()}
            )
            self.rotor_saturation_output_port = self.DeclareVectorOutputPort(
                "rotor_saturation", 1, self._calc_saturation, {self._mix_cache.ticket()}
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.mode, converter=converter)

        def _calc_mix(self, context, value):
            U = self.thrust_and_torques_input_port.Eval(context)
            value.set_value(self._mix(U[0], U[1], U[2], U[3], self._vehicle, self._clip))

        def _calc_speeds(self, context, output):
            output.SetFromVector(np.array(self._mix_cache.Eval(context)[:4]))

        def _calc_saturation(self, context, output):
            output.SetAtIndex(0, self._mix_cache.Eval(context)[4])

    return Impl


RotorMixer = RotorMixer_[None]
