"""The equations of the environments' vehicle: the body-rate loop and the vehicle under a command.

Laws in the sense of quad_drake.laws (one source, bound to pydrake.math or compiled with
numba by ``quad_drake.laws.bind``). The modular systems evaluate them through ports
(``BodyRateController``, then the project's ``RotorMixer``, ``MotorDynamics`` and
``QuadrotorPlant``); the fused system (``FusedVehicle``) calls ``vehicle_derivatives``, their
composition in the same order, on one state vector.

Body-rate loop (a proportional loop with the rigid body's gyroscopic term cancelled)::

    tau = J K (Omega_cmd - Omega) + Omega x J Omega        [N m]

With the plant's J Omega_dot = tau - Omega x J Omega - Omega x h_r (docs/equations.md §1.4)
each body rate then follows its command as a first-order lag, Omega_dot = K (Omega_cmd -
Omega), time constant 1/K per axis; the rotors' gyroscopic term Jr Omega_r (q, -p, 0) is left
uncompensated (zero at hover: Omega_r = 0 for equal speeds). The mixer receives (U1, U2, U3,
U4) = (T, tau_x / l, tau_y / l, tau_z) (§1.3) and meets the rotor limits its way (§3.1).

The batched vehicle (``BatchedVehicle``) loops ``vehicle_derivatives`` over the vehicles of
one stacked state (``batched_vehicle_derivatives``), and the plant's views of each
(``batched_vehicle_views``), in one compiled call.
"""

from quad_drake.laws.binding import law
from quad_drake.laws.closed_loop import plant_size, rotors_and_body
from quad_drake.laws.layout import V_ARM, V_IXX, V_IYY, V_IZZ
from quad_drake.laws.mixer import mix
from quad_drake.laws.rigid_body import thrust_and_torques
from quad_drake.laws.rotation import (
    euler_view,
    inverse_euler_rate_map,
    kinematics_from_euler,
    kinematics_from_quaternion,
)
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = [
    "body_rate_torques",
    "rate_loop_thrust_and_torques",
    "body_rates",
    "vehicle_derivatives",
    "batched_vehicle_derivatives",
    "batched_vehicle_views",
    "N_VEHICLE_OUTPUTS",
]

#: vehicle_derivatives' outputs: commanded rotor speeds (4) [rad/s], U1..U4 (4) [N, N, N, N m].
N_VEHICLE_OUTPUTS = 8


@law
def body_rate_torques(p, q, r, p_cmd, q_cmd, r_cmd, k, v):
    """tau = J K (Omega_cmd - Omega) + Omega x J Omega [N m] for body rates (p, q, r) and
    their commands [rad/s]; k: the loop's bandwidths (roll, pitch, yaw) [1/s]; v: the
    vehicle vector (quad_drake.laws.layout), whose J = diag(Ixx, Iyy, Izz) [kg m^2]."""
    ix, iy, iz = v[V_IXX], v[V_IYY], v[V_IZZ]
    return (
        ix * k[0] * (p_cmd - p) + (iz - iy) * q * r,
        iy * k[1] * (q_cmd - q) + (ix - iz) * p * r,
        iz * k[2] * (r_cmd - r) + (iy - ix) * p * q,
    )


@law
def rate_loop_thrust_and_torques(thrust, p, q, r, p_cmd, q_cmd, r_cmd, k, v):
    """The mixer's request (U1 [N], U2 [N], U3 [N], U4 [N m]) = (T, tau_x / l, tau_y / l,
    tau_z) for the collective thrust T [N] and body_rate_torques' torques."""
    tx, ty, tz = body_rate_torques(p, q, r, p_cmd, q_cmd, r_cmd, k, v)
    arm = v[V_ARM]
    return thrust, tx / arm, ty / arm, tz


@law
def body_rates(x, quaternion):
    """The body rates (p, q, r) [rad/s] of the plant state x: the quaternion state's own,
    or W(eta)^-1 eta_dot of the Euler 12-state (Eq. 8 inverted)."""
    if quaternion:
        return x[10], x[11], x[12]
    return inverse_euler_rate_map(
        sm.cos(x[3]), sm.sin(x[3]), sm.cos(x[4]), sm.sin(x[4]), x[9], x[10], x[11]
    )


@law
def vehicle_derivatives(
    x, command, thrust_rates, k, cv, pv, paper, quaternion, motor_tau, dist, air, xdot, out
):
    """Time derivative of the vehicle under ``command`` into xdot; its rotor commands into out.

    x: the plant state (12, or 13 for the ``quaternion`` plant), then, when motor_tau > 0
    [s], the 4 actual rotor speeds [rad/s]. command: with ``thrust_rates``, the collective
    thrust [N] and the body-rate commands (p, q, r) [rad/s], which the body-rate loop (gains
    k [1/s], vehicle model cv) and the desaturating mixer turn into rotor speeds; otherwise
    the 4 rotor speeds [rad/s] themselves. dist (6): world force [N] then body torque [N m];
    air (3): the wind's velocity [m/s]; pv: the simulated vehicle; paper: the §1.5 plant.
    out: the commanded rotor speeds (4) [rad/s], then U1..U4 (4) [N, N, N, N m] as requested
    (rotor-speed commands: what those speeds give, by Eq. 10).
    """
    if thrust_rates:
        p, q, r = body_rates(x, quaternion)
        u1, u2, u3, u4 = rate_loop_thrust_and_torques(
            command[0], p, q, r, command[1], command[2], command[3], k, cv
        )
        w0, w1, w2, w3, clipping = mix(u1, u2, u3, u4, cv, False)
    else:
        w0, w1, w2, w3 = command[0], command[1], command[2], command[3]
        u1, u2, u3, u4 = thrust_and_torques(w0 * w0, w1 * w1, w2 * w2, w3 * w3, cv)
    rotors_and_body(
        x, w0, w1, w2, w3, plant_size(quaternion), motor_tau, quaternion, dist, air, pv, paper, xdot
    )
    out[0], out[1], out[2], out[3] = w0, w1, w2, w3
    out[4], out[5], out[6], out[7] = u1, u2, u3, u4


@law
def batched_vehicle_derivatives(
    x,
    commands,
    count,
    n,
    thrust_rates,
    k,
    cv,
    pv,
    paper,
    quaternion,
    motor_tau,
    dist,
    air,
    xdot,
    out,
):
    """vehicle_derivatives of each of ``count`` vehicles of the stacked state x (count n):
    vehicle i's state x[i n : (i + 1) n], command commands[4 i : 4 i + 4] and disturbance
    dist[6 i : 6 i + 6] give xdot[i n : (i + 1) n] and out[i] (N_VEHICLE_OUTPUTS); every
    other argument is vehicle_derivatives', shared by the vehicles."""
    for i in range(count):
        vehicle_derivatives(
            x[i * n : (i + 1) * n],
            commands[4 * i : 4 * i + 4],
            thrust_rates,
            k,
            cv,
            pv,
            paper,
            quaternion,
            motor_tau,
            dist[6 * i : 6 * i + 6],
            air,
            xdot[i * n : (i + 1) * n],
            out[i],
        )


@law
def batched_vehicle_views(x, count, n, quaternion, states, kinematics):
    """Each vehicle's Euler 12-state into states[12 i : 12 i + 12] (its own for the Euler
    plants, euler_view of the ``quaternion`` plant's) and its kinematics view (18) into
    kinematics[18 i : 18 i + 18], for the stacked state x (count n)."""
    for i in range(count):
        s = x[i * n : (i + 1) * n]
        if quaternion:
            e = euler_view(s)
            kin = kinematics_from_quaternion(s)
            for j in range(12):
                states[12 * i + j] = e[j]
        else:
            kin = kinematics_from_euler(s)
            for j in range(12):
                states[12 * i + j] = s[j]
        for j in range(18):
            kinematics[18 * i + j] = kin[j]
