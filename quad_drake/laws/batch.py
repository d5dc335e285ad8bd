"""Many closed loops in one derivative: the batched system's kernel.

Mission i's state is X[i n:(i + 1) n] in FusedQuadrotorLoop's layout; its
inputs, which the modular diagram takes from a TrajectorySource, WindForce,
PushForce, SensorNoise and a constant source, are computed here from packed
per-mission parameters (rows of ``floats`` and ``ints``, columns below) with
the same laws. A mission that is not active (ended or stopped) keeps its
state: its derivative is zero. ``held`` is the batch's discrete state: the
push flags (N) then the held noise sample indices (N; -1 without a sensor).
"""

import numpy as np

from quad_drake.laws.binding import law
from quad_drake.laws.closed_loop import N_PARAMETERS, P_PV, P_QUATERNION, packed_closed_loop
from quad_drake.laws.layout import V_AERO_ON
from quad_drake.laws.reference import reference_derivatives
from quad_drake.laws.rotation import euler_view
from quad_drake.laws.sources import measured, pulse
from quad_drake.laws.wind import drag_force, sampled_value
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["mission_inputs", "batch_derivatives", "mission_outputs"]

# Float columns: yaw [rad], closed_loop's packed parameters (closed_loop.pack_parameters:
# the controller and the simulated vehicle), constant disturbance [N, N m], drag coefficient
# [kg/m], gust sample period [s], push force [N], sensor bias (state units).
F_YAW = 0
F_LOOP = 1
F_CONSTANT = F_LOOP + N_PARAMETERS
F_WIND_K = F_CONSTANT + 6
F_AIR_PERIOD = F_WIND_K + 1
F_PUSH = F_AIR_PERIOD + 1
F_BIAS = F_PUSH + 3
N_FLOATS = F_BIAS + 12
# Int columns: the reference's first and last segment, the first gust sample and their
# count (0: no wind).
I_SEGMENTS = 0
I_AIR_FIRST = 2
I_AIR_COUNT = 3
N_INTS = 4


@law
def mission_inputs(
    t,
    x,
    p,
    q,
    orders,
    push_on,
    noise_index,
    breaks,
    coefficients,
    air,
    noise,
    ref,
    js,
    xm,
    dist,
    wind,
):
    """One mission's reference (9), jerk, snap and crackle (9), measured Euler state (12),
    disturbance (6) and wind velocity (3) at time t and state x, into ref, js, xm, dist and
    wind; p, q: its float and int row, noise: its noise samples (K, 12). The wind acts
    through the simulated vehicle's aerodynamics when it has them (V_AERO_ON), else through
    the wind block's drag in dist. Returns what the controller reads: xm, or (no sensor) an
    empty slice of it, the true state."""
    quaternion = p[F_LOOP + P_QUATERNION] != 0
    aero = p[F_LOOP + P_PV + V_AERO_ON] != 0
    velocity = 7 if quaternion else 6
    derivatives = np.empty((6, 3))
    reference_derivatives(
        breaks, coefficients, q[I_SEGMENTS], q[I_SEGMENTS + 1], t, orders, derivatives
    )
    for r in range(3):
        ref[r], ref[3 + r], ref[6 + r] = derivatives[0, r], derivatives[1, r], derivatives[2, r]
        js[r] = derivatives[3, r] if orders > 3 else 0.0
        js[3 + r] = derivatives[4, r] if orders > 4 else 0.0
        js[6 + r] = derivatives[5, r] if orders > 5 else 0.0
    if noise_index >= 0:
        if quaternion:
            e = euler_view(x)
            for j in range(12):
                xm[j] = measured(e[j], p[F_BIAS + j], noise[noise_index, j])
        else:
            for j in range(12):
                xm[j] = measured(x[j], p[F_BIAS + j], noise[noise_index, j])
    for j in range(6):
        dist[j] = p[F_CONSTANT + j]
    wind[0], wind[1], wind[2] = 0.0, 0.0, 0.0
    count = q[I_AIR_COUNT]
    if count > 0:
        samples = air[:, q[I_AIR_FIRST] : q[I_AIR_FIRST] + count]
        period = p[F_AIR_PERIOD]
        for j in range(3):
            wind[j] = sampled_value(samples, j, period, count, t)
        if not aero:
            fx, fy, fz = drag_force(
                p[F_WIND_K],
                wind[0],
                wind[1],
                wind[2],
                x[velocity],
                x[velocity + 1],
                x[velocity + 2],
            )
            dist[0], dist[1], dist[2] = dist[0] + fx, dist[1] + fy, dist[2] + fz
    if push_on != 0:
        for j in range(3):
            dist[j] = dist[j] + pulse(p[F_PUSH + j], 1.0)
    return xm[:12] if noise_index >= 0 else xm[:0]


@law
def batch_derivatives(
    t, X, XDOT, n, orders, active, held, floats, ints, breaks, coefficients, air, noise
):
    """XDOT for every mission of the batch (see the module docstring)."""
    count = active.shape[0]
    ref, js, xm, dist, wind = np.empty(9), np.empty(9), np.empty(12), np.empty(6), np.empty(3)
    out = np.empty(11)
    for i in range(count):
        base = i * n
        if active[i] == 0:
            for j in range(n):
                XDOT[base + j] = 0.0
            continue
        x, p, q = X[base : base + n], floats[i], ints[i]
        seen = mission_inputs(
            t,
            x,
            p,
            q,
            orders,
            held[i],
            int(held[count + i]),
            breaks,
            coefficients,
            air,
            noise[i],
            ref,
            js,
            xm,
            dist,
            wind,
        )
        packed_closed_loop(
            x, seen, ref, js, p[F_YAW], dist, wind, p[F_LOOP:F_CONSTANT], XDOT[base : base + n], out
        )


@law
def mission_outputs(
    times,
    states,
    p,
    q,
    orders,
    push_on,
    noise_index,
    breaks,
    coefficients,
    air,
    noise,
    refs,
    measured,
    outputs,
):
    """One mission's logged signals at ``times`` (N) from its sampled ``states`` (N, n):
    the reference (N, 9), the measured state (N, 12) and closed_loop's outputs (N, 11);
    push_on, noise_index (N): the discrete state in effect at each time."""
    js, dist, wind = np.empty(9), np.empty(6), np.empty(3)
    xdot = np.empty(states.shape[1])
    for s in range(times.shape[0]):
        seen = mission_inputs(
            times[s],
            states[s],
            p,
            q,
            orders,
            push_on[s],
            noise_index[s],
            breaks,
            coefficients,
            air,
            noise,
            refs[s],
            js,
            measured[s],
            dist,
            wind,
        )
        packed_closed_loop(
            states[s],
            seen,
            refs[s],
            js,
            p[F_YAW],
            dist,
            wind,
            p[F_LOOP:F_CONSTANT],
            xdot,
            outputs[s],
        )
