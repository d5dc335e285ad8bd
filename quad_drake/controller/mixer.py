"""Rotor mixer: the inverse of Eq. 10 within the rotor speed limits (docs/equations.md §1.3, §3.1).

Two ways to meet the limits:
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
from quad_drake.params import QuadrotorParams
from quad_drake.scalar_math import DRAKE_MATH, scalar_math

__all__ = ["RotorMixer", "RotorMixer_", "MIXER_MODES", "mix", "mixed_rotor_speeds",
           "integration_enabled", "ROTOR_FREEZE_SCALE"]

# Clipping [(rad/s)^2] at which the integrals are fully frozen. Tiny next to
# omega_max^2 = 67600 (rad/s)^2, so the freeze acts like an on/off switch, but
# it is written with min() so the law stays one expression for every scalar type.
ROTOR_FREEZE_SCALE = 1.0


def _clamp(x, lo, hi, sm):
    return sm.min(sm.max(x, lo), hi)


def _desaturated_channels(thrust_and_torques, params: QuadrotorParams, lo, hi, sm):
    """The requested (c0, Y0, P0, R0) and delivered (c, Y, P, R) channels [(rad/s)^2].

    In squared speeds the request is omega^2 = c + (-P, -R, P, R) + (Y, -Y, Y, -Y)
    with c = U1/(4 Kf), R = U2/(2 Kf), P = U3/(2 Kf), Y = U4/(4 Km) (the inverse
    of Eq. 10). The pairs (1, 3) and (2, 4) are independent: pair (1, 3) sits
    at a = c + Y and needs a in [lo + |P|, hi - |P|], pair (2, 4) at b = c - Y
    in [lo + |R|, hi - |R|]. So: P and R are scaled together (the torque
    keeps its direction) until both intervals exist; the thrust (a + b)/2 is
    clamped to what the two intervals allow; the yaw (a - b)/2 to what is left
    at that thrust. A request within the limits is returned unchanged, and
    the formulas use min/max only, so they hold for every scalar type.
    """
    U1, U2, U3, U4 = thrust_and_torques
    b, d = params.Kf, params.Km
    smin, smax, sabs = sm.min, sm.max, sm.abs  # the mixer runs 3 times per step
    c0, R0, P0, Y0 = U1 / (4 * b), U2 / (2 * b), U3 / (2 * b), U4 / (4 * d)
    half_range = 0.5 * (hi - lo)
    scale = half_range / smax(half_range, smax(sabs(P0), sabs(R0)))
    P, R = scale * P0, scale * R0
    aP, aR = sabs(P), sabs(R)
    c = smin(smax(c0, lo + 0.5 * (aP + aR)), hi - 0.5 * (aP + aR))
    Y = smin(smax(Y0, smax(lo + aP - c, c - hi + aR)), smin(hi - aP - c, c - lo - aR))
    return (c0, Y0, P0, R0), (c, Y, P, R)


def _desaturated_speeds(c, Y, P, R, lo, hi, sm):
    smin, smax, sqrt = sm.min, sm.max, sm.sqrt
    # The clamp only removes rounding here.
    return (sqrt(smin(smax(c + Y - P, lo), hi)), sqrt(smin(smax(c - Y - R, lo), hi)),
            sqrt(smin(smax(c + Y + P, lo), hi)), sqrt(smin(smax(c - Y + R, lo), hi)))


def _clipped_speeds(thrust_and_torques, params: QuadrotorParams, lo, hi, sm):
    omega, clipping = [], 0.0
    for w2 in params.squared_speeds_from_thrust_and_torques(thrust_and_torques):
        v2 = _clamp(w2, lo, hi, sm)
        clipping = clipping + sm.abs(w2 - v2)
        omega.append(sm.sqrt(v2))
    return omega, clipping


def _check_mode(mode: str):
    if mode not in MIXER_MODES:
        raise ValueError(f"mixer mode = {mode!r}: valid modes are {', '.join(MIXER_MODES)}")


def mixed_rotor_speeds(thrust_and_torques, params: QuadrotorParams, *,
                       mode: str = "desaturating", sm=DRAKE_MATH) -> tuple:
    """mix()'s rotor speeds [rad/s] alone, as a 4-tuple (no clipping sum)."""
    lo, hi = params.min_rotor_speed ** 2, params.max_rotor_speed ** 2
    if mode == "desaturating":
        _, (c, Y, P, R) = _desaturated_channels(thrust_and_torques, params, lo, hi, sm)
        return _desaturated_speeds(c, Y, P, R, lo, hi, sm)
    _check_mode(mode)
    return tuple(_clipped_speeds(thrust_and_torques, params, lo, hi, sm)[0])


def mix(thrust_and_torques, params: QuadrotorParams, *, mode: str = "desaturating",
        sm=DRAKE_MATH):
    """Rotor speeds [rad/s] for U1 [N], U2 [N], U3 [N], U4 [N m], and the clipping.

    mode: "desaturating" or "clip" (see the module docstring). The squared
    speeds stay within [min_rotor_speed^2, max_rotor_speed^2] and are then
    square-rooted. Returns (omega (4,), clipping) where clipping =
    sum_i |omega_i^2 requested - omega_i^2 delivered| [(rad/s)^2] is zero
    exactly when the request was within the limits. sm:
    quad_drake.scalar_math's functions for the scalar type.
    """
    lo, hi = params.min_rotor_speed ** 2, params.max_rotor_speed ** 2
    if mode == "desaturating":
        (c0, Y0, P0, R0), (c, Y, P, R) = _desaturated_channels(
            thrust_and_torques, params, lo, hi, sm)
        # Summed from the channel changes, so that it is exactly zero when no limit acts.
        dc, dY, dP, dR = c - c0, Y - Y0, P - P0, R - R0
        clipping = (sm.abs(dc + dY - dP) + sm.abs(dc - dY - dR) + sm.abs(dc + dY + dP)
                    + sm.abs(dc - dY + dR))
        return np.array(_desaturated_speeds(c, Y, P, R, lo, hi, sm)), clipping
    _check_mode(mode)
    omega, clipping = _clipped_speeds(thrust_and_torques, params, lo, hi, sm)
    return np.array(omega), clipping


def integration_enabled(system, context, *saturation_ports, sm=DRAKE_MATH):
    """1 while no limit acts, falling to 0 as soon as one does (conditional integration).

    saturation_ports: (port, scale) pairs; a port carries how much a limit
    removed (zero when none acts) and ``scale`` is the amount at which the
    integrals are fully frozen. Unconnected ports count as no limit. sm:
    quad_drake.scalar_math's functions for the scalar type.
    """
    enabled = 1.0
    if not system.gains.anti_windup:
        return enabled
    for port, scale in saturation_ports:
        if port.HasValue(context):
            enabled = enabled * (1.0 - sm.min(port.Eval(context).item() / scale, 1.0))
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

        def _construct(self, params: QuadrotorParams | None = None,
                       mode: str = "desaturating", converter=None):
            LeafSystem_[T].__init__(self, converter)
            if mode not in MIXER_MODES:
                raise ValueError(f"RotorMixer mode = {mode!r}: valid modes are "
                                 f"{', '.join(MIXER_MODES)}")
            self.params = (params or QuadrotorParams()).validate()
            self.mode = mode
            self._sm = scalar_math(T)
            self.thrust_and_torques_input_port = self.DeclareVectorInputPort(
                "thrust_and_torques", 4)
            # Both outputs read one mix per context.
            self._mix_cache = self.DeclareCacheEntry(
                "mix", ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                     calc=self._calc_mix),
                {self.input_port_ticket(self.thrust_and_torques_input_port.get_index())})
            self.rotor_speeds_output_port = self.DeclareVectorOutputPort(
                "rotor_speeds", 4, self._calc_speeds, {self._mix_cache.ticket()})
            self.rotor_saturation_output_port = self.DeclareVectorOutputPort(
                "rotor_saturation", 1, self._calc_saturation, {self._mix_cache.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other.params, other.mode, converter=converter)

        def _calc_mix(self, context, value):
            value.set_value(mix(self.thrust_and_torques_input_port.Eval(context).tolist(),
                                self.params, mode=self.mode, sm=self._sm))

        def _calc_speeds(self, context, output):
            output.SetFromVector(self._mix_cache.Eval(context)[0])

        def _calc_saturation(self, context, output):
            output.SetAtIndex(0, self._mix_cache.Eval(context)[1])

    return Impl


RotorMixer = RotorMixer_[None]
