"""Many closed loops in one derivative: the batched system's kernel (numba only in practice).

Mission i's state is X[i n:(i + 1) n] in FusedQuadrotorLoop's layout; its
inputs, which the modular diagram takes from a TrajectorySource, WindForce,
PushForce, SensorNoise and a constant source, are computed here from packed
per-mission arrays with the same laws. A mission that is not active (ended
or stopped) keeps its state: its derivative is zero.
"""

import numpy as np

from quad_drake.laws.binding import law
from quad_drake.laws.closed_loop import closed_loop
from quad_drake.laws.reference import reference_derivatives
from quad_drake.laws.wind import drag_force, sampled_value
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["mission_inputs", "batch_derivatives"]


@law
def mission_inputs(i, t, x, breaks, coefficients, segments, orders, constant, wind_k, air,
                   air_first, air_count, air_period, push_force, push_on, bias, noise,
                   noise_index, ref, js, xm, dist):
    """Mission i's reference (9), jerk and snap (6), measured state (12) and disturbance (6)
    at time t and state x, into ref, js, xm and dist."""
    derivatives = np.empty((5, 3))
    reference_derivatives(breaks, coefficients, segments[i, 0], segments[i, 1], t, orders,
                          derivatives)
    for r in range(3):
        ref[r], ref[3 + r], ref[6 + r] = derivatives[0, r], derivatives[1, r], derivatives[2, r]
        js[r] = derivatives[3, r] if orders > 3 else 0.0
        js[3 + r] = derivatives[4, r] if orders > 4 else 0.0
    k = noise_index[i]
    for j in range(12):
        xm[j] = x[j] + bias[i, j] + noise[i, k, j] if k >= 0 else x[j]
    for j in range(6):
        dist[j] = constant[i, j]
    if air_count[i] > 0:
        samples = air[:, air_first[i]:air_first[i] + air_count[i]]
        fx, fy, fz = drag_force(
            wind_k[i], sampled_value(samples, 0, air_period[i], air_count[i], t),
            sampled_value(samples, 1, air_period[i], air_count[i], t),
            sampled_value(samples, 2, air_period[i], air_count[i], t), x[6], x[7], x[8])
        dist[0], dist[1], dist[2] = dist[0] + fx, dist[1] + fy, dist[2] + fz
    if push_on[i] != 0:
        for j in range(3):
            dist[j] = dist[j] + push_force[i, j]


@law
def batch_derivatives(t, X, XDOT, n, active, breaks, coefficients, segments, orders, yaw, cv,
                      gv, sw, pv, paper_plant, motor_tau, constant, wind_k, air, air_first,
                      air_count, air_period, push_force, push_on, bias, noise, noise_index):
    """XDOT for every mission of the batch (see the module docstring)."""
    ref, js, xm, dist = np.empty(9), np.empty(6), np.empty(12), np.empty(6)
    out = np.empty(11)
    for i in range(active.shape[0]):
        base = i * n
        if active[i] == 0:
            for j in range(n):
                XDOT[base + j] = 0.0
            continue
        x = X[base:base + n]
        mission_inputs(i, t, x, breaks, coefficients, segments, orders, constant, wind_k, air,
                       air_first, air_count, air_period, push_force, push_on, bias, noise,
                       noise_index, ref, js, xm, dist)
        closed_loop(x, xm, ref, js, yaw[i], dist, cv[i], gv[i], sw[i], pv[i], paper_plant[i] != 0,
                    motor_tau[i], XDOT[base:base + n], out)


@law
def mission_outputs(i, times, states, breaks, coefficients, segments, orders, yaw, cv, gv, sw,
                    pv, paper_plant, motor_tau, constant, wind_k, air, air_first, air_count,
                    air_period, push_force, push_on_at, bias, noise, noise_index_at, refs,
                    measured, outputs):
    """Mission i's logged signals at ``times`` (N) from its sampled ``states`` (N, n): the
    reference (N, 9), the measured state (N, 12) and closed_loop's outputs (N, 11); the push
    flags and noise indices in effect at each time are push_on_at, noise_index_at (N)."""
    js, dist = np.empty(6), np.empty(6)
    xdot = np.empty(states.shape[1])
    on = np.zeros(1, dtype=np.int64)
    index = np.zeros(1, dtype=np.int64)
    for s in range(times.shape[0]):
        on[0], index[0] = push_on_at[s], noise_index_at[s]
        mission_inputs(0, times[s], states[s], breaks, coefficients, segments[i:i + 1], orders,
                       constant[i:i + 1], wind_k[i:i + 1], air, air_first[i:i + 1],
                       air_count[i:i + 1], air_period[i:i + 1], push_force[i:i + 1], on,
                       bias[i:i + 1], noise[i:i + 1], index, refs[s], js, measured[s], dist)
        closed_loop(states[s], measured[s], refs[s], js, yaw[i], dist, cv[i], gv[i], sw[i], pv[i],
                    paper_plant[i] != 0, motor_tau[i], xdot, outputs[s])
