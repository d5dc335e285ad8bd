"""The closed loop's equations as one compiled function (numba, float64 only).

Each function here transcribes one function of the modular systems, in the
same order of operations so that the two agree to rounding; the modular code
(quad_drake.plant, quad_drake.controller) stays the source of truth:

- _mix: controller.mixer.mix (both modes);
- _torques_exact, _torques_small_angle: controller.attitude;
- _scale_to, the solver block of closed_loop: controller.attitude_reference;
- _flatness: controller.attitude_derivatives (gate and formulas);
- _plant: plant.quadrotor_derivatives (both models).

Parameters travel as float64 arrays (indices below) and switches as an
int64 array, so one compiled specialisation serves every scenario and the
on-disk cache (``cache=True``) is reused by later processes.
"""

import math

import numpy as np
from numba import njit

# Vehicle parameter vector (controller model and plant alike).
V_MASS, V_GRAVITY, V_ARM, V_IXX, V_IYY, V_IZZ, V_JR, V_KF, V_KM = range(9)
V_LO, V_HI, V_A_MAX, V_A_MIN = 9, 10, 11, 12  # w_min^2, w_max^2 [(rad/s)^2]; m/s^2
N_VEHICLE = 13
# Gain vector: c_a, c_b, lambda for (x, y, z, roll, pitch, yaw), then scalars.
G_CA, G_CB, G_LAM = 0, 6, 12
G_WN, G_ZETA, G_MIN_VERTICAL, G_TAN_TILT, G_MOTOR_TAU = 18, 19, 20, 21, 22
N_GAINS = 23
# Switch vector.
F_MODEL_PAPER, F_DERIVATIVES, F_PAPER_FAITHFUL, F_HEADING_MEASURED = 0, 1, 2, 3
F_MIXER_CLIP, F_GYRO, F_ANTI_WINDUP, F_MOTOR = 4, 5, 6, 7
N_FLAGS = 8
DERIVATIVES_ZERO, DERIVATIVES_FILTER, DERIVATIVES_FLATNESS = 0, 1, 2
# Outputs: rotor_speeds (4), thrust_and_torques (4), attitude_reference (3).
N_OUTPUTS = 11

# The modular systems' constants (controller.mixer, controller.position,
# controller.attitude_reference, controller.attitude).
_ROTOR_FREEZE_SCALE = 1.0
_SHORTFALL_FREEZE_SCALE = 1e-3
_TINY = 1e-18
_GYRO_PASSES = 2
_GATE_SCALE = 1e-9


@njit(cache=True)
def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True)
def _mix(U1, U2, U3, U4, v, minv, clip):
    """Rotor speeds [rad/s] and the clipping [(rad/s)^2] (mixer.mix)."""
    lo, hi = v[V_LO], v[V_HI]
    if clip:
        U = (U1, U2, U3, U4)
        w = np.empty(4)
        clipping = 0.0
        for i in range(4):
            # params._matvec: a sum from 0 over the non-zero entries.
            w2 = 0.0
            for j in range(4):
                if minv[i, j] != 0:
                    w2 = w2 + minv[i, j] * U[j]
            v2 = _clamp(w2, lo, hi)
            clipping = clipping + abs(w2 - v2)
            w[i] = math.sqrt(v2)
        return w[0], w[1], w[2], w[3], clipping
    b, d = v[V_KF], v[V_KM]
    c0, R0, P0, Y0 = U1 / (4 * b), U2 / (2 * b), U3 / (2 * b), U4 / (4 * d)
    half_range = 0.5 * (hi - lo)
    scale = half_range / max(half_range, max(abs(P0), abs(R0)))
    P, R = scale * P0, scale * R0
    aP, aR = abs(P), abs(R)
    c = _clamp(c0, lo + 0.5 * (aP + aR), hi - 0.5 * (aP + aR))
    Y = _clamp(Y0, max(lo + aP - c, c - hi + aR), min(hi - aP - c, c - lo - aR))
    dc, dY, dP, dR = c - c0, Y - Y0, P - P0, R - R0
    change = (abs(dc + dY - dP) + abs(dc - dY - dR) + abs(dc + dY + dP)
              + abs(dc - dY + dR))
    return (math.sqrt(_clamp(c + Y - P, lo, hi)), math.sqrt(_clamp(c - Y - R, lo, hi)),
            math.sqrt(_clamp(c + Y + P, lo, hi)), math.sqrt(_clamp(c - Y + R, lo, hi)),
            change)


@njit(cache=True)
def _body_rates(cf, sf, ct, st, a, b, c):
    return a - st * c, cf * b + sf * ct * c, -sf * b + cf * ct * c


@njit(cache=True)
def _coupling(cf, sf, ct, st, dphi, dtheta, dpsi):
    return (-ct * dtheta * dpsi,
            -sf * dphi * dtheta + (cf * ct * dphi - sf * st * dtheta) * dpsi,
            -cf * dphi * dtheta - (sf * ct * dphi + cf * st * dtheta) * dpsi)


@njit(cache=True)
def _torques_exact(x, nu0, nu1, nu2, omega_r, v, gyro):
    cf, sf, ct, st = math.cos(x[3]), math.sin(x[3]), math.cos(x[4]), math.sin(x[4])
    Ix, Iy, Iz, Jr = v[V_IXX], v[V_IYY], v[V_IZZ], v[V_JR]
    p, q, r = _body_rates(cf, sf, ct, st, x[9], x[10], x[11])
    w0, w1, w2 = _body_rates(cf, sf, ct, st, nu0, nu1, nu2)
    c0, c1, c2 = _coupling(cf, sf, ct, st, x[9], x[10], x[11])
    dp, dq, dr = w0 + c0, w1 + c1, w2 + c2
    tx = Ix * dp - (Iy - Iz) * q * r
    ty = Iy * dq - (Iz - Ix) * p * r
    tz = Iz * dr - (Ix - Iy) * p * q
    if gyro:
        tx = tx - Jr * omega_r * q
        ty = ty + Jr * omega_r * p
    return tx / v[V_ARM], ty / v[V_ARM], tz


@njit(cache=True)
def _torques_small_angle(x, nu0, nu1, nu2, omega_r, v, gyro):
    dphi, dtheta, dpsi = x[9], x[10], x[11]
    Ix, Iy, Iz, Jr, l = v[V_IXX], v[V_IYY], v[V_IZZ], v[V_JR], v[V_ARM]
    a1, a3, a5 = (Iy - Iz) / Ix, (Iz - Ix) / Iy, (Ix - Iy) / Iz
    gx = Jr / Ix * dtheta * omega_r if gyro else 0.0
    gy = -Jr / Iy * dphi * omega_r if gyro else 0.0
    return (Ix / l * (nu0 - a1 * dtheta * dpsi - gx), Iy / l * (nu1 - a3 * dphi * dpsi - gy),
            Iz * (nu2 - a5 * dphi * dtheta))


@njit(cache=True)
def _scale_to(hx, hy, limit):
    h2 = hx * hx + hy * hy
    s = math.sqrt(min(1.0, limit * limit / max(h2, _TINY)))
    return hx * s, hy * s


@njit(cache=True)
def _gate(margin):
    return min(1.0, max(0.0, margin / _GATE_SCALE))


@njit(cache=True)
def _atan2_derivatives(y, dy, ddy, x, dx, ddx):
    r2 = x * x + y * y
    d1 = (x * dy - y * dx) / r2
    d2 = (x * ddy - y * ddx) / r2 - d1 * 2 * (x * dx + y * dy) / r2
    return d1, d2


@njit(cache=True)
def _flatness(ref, js, yaw, v, gains, out):
    """attitude_reference_derivatives of FlatnessFeedforward into out (6)."""
    g = v[V_GRAVITY]
    fx, fy, fz = ref[6], ref[7], ref[8] + g
    h2 = fx * fx + fy * fy
    tan_tilt, a_max = gains[G_TAN_TILT], v[V_A_MAX]
    gate = (_gate(fz - gains[G_MIN_VERTICAL]) * _gate(fz * fz * tan_tilt * tan_tilt - h2)
            * _gate(a_max * a_max - h2 - fz * fz))
    cy, sy = math.cos(yaw), math.sin(yaw)
    fx, fy, fz = ref[6], ref[7], max(ref[8], gains[G_MIN_VERTICAL] - g) + g
    u, du, ddu = fx * cy + fy * sy, js[0] * cy + js[1] * sy, js[3] * cy + js[4] * sy
    w, dw, ddw = fx * sy - fy * cy, js[0] * sy - js[1] * cy, js[3] * sy - js[4] * cy
    pitch_dot, pitch_ddot = _atan2_derivatives(u, du, ddu, fz, js[2], js[5])
    rho = math.sqrt(u * u + fz * fz)
    drho = (u * du + fz * js[2]) / rho
    ddrho = (du * du + u * ddu + js[2] * js[2] + fz * js[5] - drho * drho) / rho
    roll_dot, roll_ddot = _atan2_derivatives(w, dw, ddw, rho, drho, ddrho)
    out[0], out[1], out[2] = gate * roll_dot, gate * pitch_dot, 0.0
    out[3], out[4], out[5] = gate * roll_ddot, gate * pitch_ddot, 0.0


@njit(cache=True)
def _plant(x, w, dist, v, mmix, paper, xdot):
    """plant.quadrotor_derivatives into xdot[:12]."""
    U = np.empty(4)
    for i in range(4):
        s = 0.0
        for j in range(4):
            if mmix[i, j] != 0:
                s = s + mmix[i, j] * (w[j] * w[j])
        U[i] = s
    U1, U2, U3, U4 = U[0], U[1], U[2], U[3]
    omega_r = w[0] - w[1] + w[2] - w[3]
    phi, theta, psi = x[3], x[4], x[5]
    dphi, dtheta, dpsi = x[9], x[10], x[11]
    m, g, l = v[V_MASS], v[V_GRAVITY], v[V_ARM]
    Ix, Iy, Iz, Jr = v[V_IXX], v[V_IYY], v[V_IZZ], v[V_JR]
    Fx, Fy, Fz, tx, ty, tz = dist[0], dist[1], dist[2], dist[3], dist[4], dist[5]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    for i in range(6):
        xdot[i] = x[6 + i]
    xdot[6] = (cf * st * cp + sf * sp) * U1 / m + Fx / m
    xdot[7] = (cf * st * sp - sf * cp) * U1 / m + Fy / m
    xdot[8] = cf * ct * U1 / m - g + Fz / m
    if paper:
        xdot[9] = (Iy - Iz) / Ix * dtheta * dpsi + Jr / Ix * dtheta * omega_r \
            + (l * U2 + tx) / Ix
        xdot[10] = (Iz - Ix) / Iy * dphi * dpsi - Jr / Iy * dphi * omega_r \
            + (l * U3 + ty) / Iy
        xdot[11] = (Ix - Iy) / Iz * dphi * dtheta + (U4 + tz) / Iz
        return
    p, q, r = _body_rates(cf, sf, ct, st, dphi, dtheta, dpsi)
    dp = ((Iy - Iz) * q * r + Jr * omega_r * q + l * U2 + tx) / Ix
    dq = ((Iz - Ix) * p * r - Jr * omega_r * p + l * U3 + ty) / Iy
    dr = ((Ix - Iy) * p * q + U4 + tz) / Iz
    c0, c1, c2 = _coupling(cf, sf, ct, st, dphi, dtheta, dpsi)
    h0, h1, h2 = dp - c0, dq - c1, dr - c2
    tt = math.tan(theta)
    xdot[9] = h0 + sf * tt * h1 + cf * tt * h2
    xdot[10] = cf * h1 - sf * h2
    xdot[11] = (sf * h1 + cf * h2) / ct


@njit(cache=True)
def closed_loop(x, ref, js, yaw_ref, dist, cv, minv, pv, mmix, gains, flags, xdot, out):
    """Time derivative of the fused state into xdot, the logged outputs into out.

    x: plant state (12), position integrals (3), attitude integrals (3), then
    [roll_f, pitch_f, roll_f', pitch_f'] in filter mode, then the actual rotor
    speeds (4) with motor lag. ref (9), js (6), yaw_ref, dist (6): the
    modular controller's and plant's inputs. cv, minv: the controller's
    vehicle model and inverse mixing matrix; pv, mmix: the simulated
    vehicle's parameters and mixing matrix. out: rotor_speeds (4),
    thrust_and_torques (4), attitude_reference (3).
    """
    paper_faithful = flags[F_PAPER_FAITHFUL] != 0
    mode = flags[F_DERIVATIVES]
    filter_at = 18
    motor_at = 22 if mode == DERIVATIVES_FILTER else 18
    ca, cb, lam = gains[G_CA:G_CA + 6], gains[G_CB:G_CB + 6], gains[G_LAM:G_LAM + 6]

    # PositionLoop.
    Ua = np.empty(3)
    for i in range(3):
        e_a = ref[i] - x[i]
        chi = x[12 + i]
        e_b = ca[i] * e_a + ref[3 + i] + lam[i] * chi - x[6 + i]
        feedforward = 0.0 if paper_faithful else ref[6 + i]
        Ua[i] = (feedforward + (1 - ca[i] * ca[i] + lam[i]) * e_a + (ca[i] + cb[i]) * e_b
                 - ca[i] * lam[i] * chi)
        xdot[12 + i] = e_a

    # AttitudeReferenceSolver.
    heading = x[5] if flags[F_HEADING_MEASURED] != 0 else yaw_ref
    az = min(max(cv[V_GRAVITY] + Ua[2], gains[G_MIN_VERTICAL]), cv[V_A_MAX])
    hx, hy = _scale_to(Ua[0], Ua[1], az * gains[G_TAN_TILT])
    hx, hy = _scale_to(hx, hy, math.sqrt(max(cv[V_A_MAX] * cv[V_A_MAX] - az * az, 0.0)))
    a_norm = math.sqrt(hx * hx + hy * hy + az * az)
    U1 = cv[V_MASS] * max(a_norm, cv[V_A_MIN])
    cy, sy = math.cos(heading), math.sin(heading)
    attitude = np.empty(3)
    attitude[0] = math.asin(min(max((hx * sy - hy * cy) / a_norm, -1.0), 1.0))
    attitude[1] = math.atan2(hx * cy + hy * sy, az)
    attitude[2] = yaw_ref
    shortfall = abs(Ua[0] - hx) + abs(Ua[1] - hy) + abs(cv[V_GRAVITY] + Ua[2] - az)

    # Attitude reference derivatives: CommandFilter, FlatnessFeedforward or zero.
    derivatives = np.zeros(6)
    if mode == DERIVATIVES_FILTER:
        wn, zeta = gains[G_WN], gains[G_ZETA]
        f = x[filter_at:filter_at + 4]
        acc0 = wn * wn * (attitude[0] - f[0]) - 2 * zeta * wn * f[2]
        acc1 = wn * wn * (attitude[1] - f[1]) - 2 * zeta * wn * f[3]
        xdot[filter_at], xdot[filter_at + 1] = f[2], f[3]
        xdot[filter_at + 2], xdot[filter_at + 3] = acc0, acc1
        attitude[0], attitude[1] = f[0], f[1]
        derivatives[0], derivatives[1], derivatives[3], derivatives[4] = f[2], f[3], acc0, acc1
    elif mode == DERIVATIVES_FLATNESS:
        _flatness(ref, js, heading, cv, gains, derivatives)

    # AttitudeLoop.
    e0, e1 = attitude[0] - x[3], attitude[1] - x[4]
    d_yaw = attitude[2] - x[5]
    e2 = math.atan2(math.sin(d_yaw), math.cos(d_yaw))
    errors = (e0, e1, e2)
    nu = np.empty(3)
    for i in range(3):
        k = 3 + i
        chi = x[15 + i]
        e_b = ca[k] * errors[i] + derivatives[i] + lam[k] * chi - x[9 + i]
        nu[i] = (derivatives[3 + i] + (1 - ca[k] * ca[k] + lam[k]) * errors[i]
                 + (ca[k] + cb[k]) * e_b - ca[k] * lam[k] * chi)
    gyro = flags[F_GYRO] != 0
    clip = flags[F_MIXER_CLIP] != 0
    omega_r = 0.0
    if paper_faithful:
        U2, U3, U4 = _torques_small_angle(x, nu[0], nu[1], nu[2], omega_r, cv, gyro)
    else:
        U2, U3, U4 = _torques_exact(x, nu[0], nu[1], nu[2], omega_r, cv, gyro)
    for _ in range(_GYRO_PASSES if gyro else 0):
        w0, w1, w2, w3, _c = _mix(U1, U2, U3, U4, cv, minv, clip)
        omega_r = w0 - w1 + w2 - w3
        if paper_faithful:
            U2, U3, U4 = _torques_small_angle(x, nu[0], nu[1], nu[2], omega_r, cv, gyro)
        else:
            U2, U3, U4 = _torques_exact(x, nu[0], nu[1], nu[2], omega_r, cv, gyro)

    # RotorMixer and the anti-windup freezes.
    w0, w1, w2, w3, clipping = _mix(U1, U2, U3, U4, cv, minv, clip)
    enabled_attitude = 1.0
    enabled_position = 1.0
    if flags[F_ANTI_WINDUP] != 0:
        enabled_attitude = enabled_attitude * (1.0 - min(clipping / _ROTOR_FREEZE_SCALE, 1.0))
        enabled_position = enabled_attitude
        if not paper_faithful:
            enabled_position = enabled_position * (
                1.0 - min(shortfall / _SHORTFALL_FREEZE_SCALE, 1.0))
    for i in range(3):
        xdot[12 + i] = xdot[12 + i] * enabled_position
        xdot[15 + i] = errors[i] * enabled_attitude

    # Plant, behind the motor lag when there is one.
    commanded = np.empty(4)
    commanded[0], commanded[1], commanded[2], commanded[3] = w0, w1, w2, w3
    if flags[F_MOTOR] != 0:
        actual = x[motor_at:motor_at + 4]
        for i in range(4):
            xdot[motor_at + i] = (commanded[i] - actual[i]) / gains[G_MOTOR_TAU]
        _plant(x, actual, dist, pv, mmix, flags[F_MODEL_PAPER] != 0, xdot)
    else:
        _plant(x, commanded, dist, pv, mmix, flags[F_MODEL_PAPER] != 0, xdot)

    out[0:4] = commanded
    out[4], out[5], out[6], out[7] = U1, U2, U3, U4
    out[8:11] = attitude


@njit(cache=True)
def closed_loop_outputs(states, refs, jss, yaw_ref, dists, cv, minv, pv, mmix, gains, flags,
                        outputs):
    """closed_loop's logged outputs at N points: rows of states (N, n), refs (N, 9),
    jss (N, 6), dists (N, 6) into outputs (N, N_OUTPUTS)."""
    xdot = np.empty(states.shape[1])
    for j in range(states.shape[0]):
        closed_loop(states[j], refs[j], jss[j], yaw_ref, dists[j], cv, minv, pv, mmix, gains,
                    flags, xdot, outputs[j])
