"""Plant and controller as one derivative: the composition of the laws.

The modular diagram wires the same laws through ports; here they are called
in the diagram's order on one state vector, which is what the fused and
batched systems integrate.
"""

import numpy as np

from quad_drake.laws.backstepping import backstepping, backstepping_states
from quad_drake.laws.binding import law
from quad_drake.laws.geometric import N_GEOMETRIC, geometric_controller
from quad_drake.laws.layout import N_GAINS, N_SWITCHES, N_VEHICLE, S_ROTOR_LOOP
from quad_drake.laws.lqr import lqr_controller
from quad_drake.laws.motor import motor_lag
from quad_drake.laws.quaternion_body import quaternion_body_derivatives
from quad_drake.laws.rigid_body import rigid_body_derivatives
from quad_drake.laws.rotation import (
    N_KINEMATICS,
    N_QUATERNION_STATE,
    euler_view,
    kinematics_from_euler,
    kinematics_from_quaternion,
)
from quad_drake.laws.rotor_loop import motor_aware_speeds
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = [
    "closed_loop",
    "packed_closed_loop",
    "closed_loop_outputs",
    "pack_parameters",
    "plant_size",
    "N_OUTPUTS",
    "CONTROLLER_BACKSTEPPING",
    "CONTROLLER_LQR",
    "CONTROLLER_GEOMETRIC",
]

N_OUTPUTS = 11  # rotor_speeds (4), thrust_and_torques (4), attitude_reference (3)
CONTROLLER_BACKSTEPPING, CONTROLLER_LQR, CONTROLLER_GEOMETRIC = 0, 1, 2


@law
def plant_size(quaternion):
    """The plant's states at the front of the loop state: 13 (quaternion) or 12 (Euler)."""
    return N_QUATERNION_STATE if quaternion else 12


@law
def rotors_and_body(x, w0, w1, w2, w3, motor_at, motor_tau, quaternion, dist, air, pv, paper, xdot):
    """The vehicle's derivative under the commanded rotor speeds w0..w3 [rad/s], into xdot.

    With motor_tau > 0 [s] the actual speeds are the motor states x[motor_at : motor_at + 4],
    which lag the commands (laws.motor); otherwise the commands act at once. The plant
    state x[:12] (13 for the ``quaternion`` plant) then moves under the actual speeds, the
    disturbance dist (6) [N, N m] and the air's velocity air (3) [m/s]; pv: the simulated
    vehicle; paper: the §1.5 plant model.
    """
    a0, a1, a2, a3 = w0, w1, w2, w3
    if motor_tau > 0:
        a0, a1, a2, a3 = x[motor_at], x[motor_at + 1], x[motor_at + 2], x[motor_at + 3]
        xdot[motor_at] = motor_lag(w0, a0, motor_tau)
        xdot[motor_at + 1] = motor_lag(w1, a1, motor_tau)
        xdot[motor_at + 2] = motor_lag(w2, a2, motor_tau)
        xdot[motor_at + 3] = motor_lag(w3, a3, motor_tau)
    if quaternion:
        body = quaternion_body_derivatives(x, a0, a1, a2, a3, dist, air, pv)
        for i in range(N_QUATERNION_STATE):
            xdot[i] = body[i]
    else:
        plant = rigid_body_derivatives(x, a0, a1, a2, a3, dist, air, pv, paper)
        for i in range(12):
            xdot[i] = plant[i]


@law
def _peer(x, xm, xk, ref, js, yaw_ref, cv, kind, K, k, switch, states, base, xdot, out):
    """A peer controller's (LQR on the Euler view xm, geometric on the kinematics view xk)
    integrals' derivatives into xdot[base:base + states], its logged outputs into
    out[4:11]; returns the commanded rotor speeds and where its states end."""
    xi = x[base : base + 3] if states > 0 else np.zeros(3)
    if kind == CONTROLLER_LQR:
        r = lqr_controller(xm, ref, yaw_ref, js, xi, K, cv, switch)
    else:
        r = geometric_controller(xk, ref, yaw_ref, js, xi, cv, k, switch)
    for j in range(states):
        xdot[base + j] = r[12 + j]
    for j in range(7):
        out[4 + j] = r[4 + j]
    return r[0], r[1], r[2], r[3], base + states


@law
def _copy(values, out, count):
    for i in range(count):
        out[i] = values[i]


@law
def _views(x, xm, quaternion, kinematics):
    """The controller's view of the loop state x: the Euler 12-state, or, when
    ``kinematics`` (the geometric law), the kinematics view (18), the other left unset;
    from the measured Euler state xm, or (xm empty) the plant's own state."""
    xe, xk = np.empty(12), np.empty(N_KINEMATICS)
    if kinematics:
        if xm.shape[0] > 0:
            _copy(kinematics_from_euler(xm), xk, N_KINEMATICS)
        elif quaternion:
            _copy(kinematics_from_quaternion(x), xk, N_KINEMATICS)
        else:
            _copy(kinematics_from_euler(x), xk, N_KINEMATICS)
    elif xm.shape[0] > 0:
        _copy(xm, xe, 12)
    elif quaternion:
        _copy(euler_view(x), xe, 12)
    else:
        _copy(x, xe, 12)
    return xe, xk


@law
def closed_loop(
    x,
    xm,
    ref,
    js,
    yaw_ref,
    dist,
    air,
    cv,
    g,
    s,
    pv,
    paper_plant,
    quaternion,
    motor_tau,
    kind,
    K,
    k,
    switch,
    states,
    xdot,
    out,
):
    """Time derivative of the closed loop into xdot, its logged outputs into out.

    x: plant state (12; 13 for the ``quaternion`` plant, laws.quaternion_body),
    then the controller's states and, when motor_tau > 0
    [s], the 4 actual rotor speeds [rad/s]. The controller (``kind``:
    CONTROLLER_BACKSTEPPING, _LQR or _GEOMETRIC) is the integral backstepping
    one (states: position and attitude integrals (3 + 3), then the command
    filter's [roll_f, pitch_f, roll_f', pitch_f'] in filter mode; cv, g, s:
    its vehicle, gain and switch vectors) or a peer (``states`` = 0 or 3
    position-error integrals; K: the LQR gain (4, 12 or 15); k: the geometric
    gains; switch: LQR's use of the jerk and snap, or the geometric law's
    source of desired rates). xm: a sensor's measurement of the Euler 12-state,
    or an empty array: the controller sees the plant's true state (through
    laws.rotation's views); ref (9), js (9: jerk, snap, crackle) [m/s^3, m/s^4,
    m/s^5; the crackle is read by the rotor-speed loop only], yaw_ref
    [rad], dist (6) [N, N m], air (3) [m/s] (the wind's velocity, which the
    vehicle's aerodynamics see): the modular systems' inputs; pv: the simulated
    vehicle; paper_plant: the §1.5 plant model. out: commanded rotor speeds
    (4), U1..U4 (4), attitude reference (3).
    """
    base = plant_size(quaternion)
    xe, xk = _views(x, xm, quaternion, kind == CONTROLLER_GEOMETRIC)
    if kind == CONTROLLER_BACKSTEPPING and s[S_ROTOR_LOOP] != 0:
        # The rotor-speed loop reads the motors' speeds: the motor states after the
        # controller's (the loop is built only with a lag, motor_tau > 0).
        at = base + backstepping_states(s)
        w0, w1, w2, w3, motor_at = motor_aware_speeds(
            x, xe, ref, js, yaw_ref, x[at : at + 4], cv, g, s, base, xdot, out
        )
    elif kind == CONTROLLER_BACKSTEPPING:
        w0, w1, w2, w3, motor_at = backstepping(x, xe, ref, js, yaw_ref, cv, g, s, base, xdot, out)
    else:
        w0, w1, w2, w3, motor_at = _peer(
            x, xe, xk, ref, js, yaw_ref, cv, kind, K, k, switch, states, base, xdot, out
        )
    rotors_and_body(
        x, w0, w1, w2, w3, motor_at, motor_tau, quaternion, dist, air, pv, paper_plant, xdot
    )
    out[0], out[1], out[2], out[3] = w0, w1, w2, w3


# One float vector with every parameter of closed_loop (pack_parameters), so that the
# fused system's call into the compiled law passes a few arrays rather than 19 arguments.
P_CV = 0
P_GV = P_CV + N_VEHICLE
P_S = P_GV + N_GAINS
P_PV = P_S + N_SWITCHES
P_PAPER, P_QUATERNION, P_TAU, P_KIND, P_SWITCH, P_STATES = (P_PV + N_VEHICLE + i for i in range(6))
P_K = P_STATES + 1
P_PEER = P_K + 60
N_PARAMETERS = P_PEER + N_GEOMETRIC


def pack_parameters(cv, g, s, pv, paper_plant, quaternion, motor_tau, kind, K, k, switch, states):
    """closed_loop's parameters (everything but the state and the inputs) as one vector."""
    p = np.zeros(N_PARAMETERS)
    p[P_CV:P_GV], p[P_GV:P_S], p[P_S:P_PV], p[P_PV : P_PV + N_VEHICLE] = cv, g, s, pv
    p[P_PAPER], p[P_QUATERNION], p[P_TAU], p[P_KIND], p[P_SWITCH], p[P_STATES] = (
        float(paper_plant),
        float(quaternion),
        motor_tau,
        kind,
        switch,
        states,
    )
    p[P_K:P_PEER] = np.asarray(K, float).reshape(60)
    p[P_PEER:N_PARAMETERS] = k
    return p


@law
def packed_closed_loop(x, xm, ref, js, yaw_ref, dist, air, p, xdot, out):
    """closed_loop with its parameters packed by pack_parameters into p."""
    closed_loop(
        x,
        xm,
        ref,
        js,
        yaw_ref,
        dist,
        air,
        p[P_CV:P_GV],
        p[P_GV:P_S],
        p[P_S:P_PV],
        p[P_PV : P_PV + N_VEHICLE],
        p[P_PAPER] != 0,
        p[P_QUATERNION] != 0,
        p[P_TAU],
        int(p[P_KIND]),
        p[P_K:P_PEER].reshape((4, 15)),
        p[P_PEER:N_PARAMETERS],
        int(p[P_SWITCH]),
        int(p[P_STATES]),
        xdot,
        out,
    )


@law
def closed_loop_outputs(states, measured, refs, jss, yaw_ref, dists, airs, p, xdot, outputs):
    """closed_loop's logged outputs at N points: rows of states, measured (a sensor's
    measurements, or N empty rows: the true state), refs, jss, dists, airs into outputs; p:
    pack_parameters'."""
    for j in range(states.shape[0]):
        packed_closed_loop(
            states[j], measured[j], refs[j], jss[j], yaw_ref, dists[j], airs[j], p, xdot, outputs[j]
        )
