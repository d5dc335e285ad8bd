"""Closed-loop simulation helpers shared by the controller tests.

The reference quintic is built here from equations.md §4 directly (not with
quad_drake.trajectory), so the controller tests do not depend on the planner.
"""

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.systems.analysis import SimulatorConfig
from pydrake.trajectories import PiecewisePolynomial

from quad_drake.controller import GeometricConfig, GeometricController, LqrConfig, LqrController
from quad_drake.laws import bind
from quad_drake.laws.rotation import kinematics_from_euler
from quad_drake.params import QuadrotorParams
from quad_drake.simulation import constant_reference, simulate_tracking


def controller_view(controller, state):
    """What ``controller``'s state input reads for the Euler 12-state ``state`` (any scalar):
    the state itself, or its kinematics view (laws.rotation) for the geometric controller."""
    if getattr(controller, "reads_kinematics", False):
        return np.array(bind(kinematics_from_euler, "drake")(state))
    return state


def plant_output_for(plant, controller):
    """The plant's output port that ``controller``'s state input connects to."""
    if getattr(controller, "reads_kinematics", False):
        return plant.kinematics_output_port
    return plant.state_output_port


#: The peer controllers' settings the peer tests cover, each built for the OS4 vehicle.
PEER_CONTROLLERS = {
    "lqr": lambda: LqrController(QuadrotorParams()),
    "lqr_acceleration_ff": lambda: LqrController(
        QuadrotorParams(), LqrConfig(feedforward="acceleration")
    ),
    "lqr_no_integral": lambda: LqrController(QuadrotorParams(), LqrConfig(integral_weight=0.0)),
    "geometric": lambda: GeometricController(QuadrotorParams()),
    "geometric_zero_derivatives": lambda: GeometricController(
        QuadrotorParams(), GeometricConfig(attitude_derivatives="zero")
    ),
    "geometric_lee": lambda: GeometricController(QuadrotorParams(), GeometricConfig(ki=0.0)),
    "geometric_model": lambda: GeometricController(
        QuadrotorParams(), GeometricConfig(attitude_derivatives="model")
    ),
}


def quintic_move(p0, p1, tf, hold):
    """r(t) = p0 + (p1-p0)(10 s^3 - 15 s^4 + 6 s^5), s = t/tf, then hold at p1."""
    d = np.asarray(p1, float) - np.asarray(p0, float)
    move = np.empty((3, 1), dtype=object)
    rest = np.empty((3, 1), dtype=object)
    for i in range(3):
        move[i, 0] = Polynomial(
            np.array([p0[i], 0, 0, 10 * d[i] / tf**3, -15 * d[i] / tf**4, 6 * d[i] / tf**5])
        )
        rest[i, 0] = Polynomial(float(p1[i]))
    return PiecewisePolynomial([move, rest], [0.0, tf, tf + hold])


def step_reference(p, duration):
    """A constant reference at p (the vehicle starts elsewhere: a step)."""
    return constant_reference(p, duration)


def fly(traj, *, x0=None, duration=None, accuracy=1e-6, **loop_options):
    """Simulates plant + controller on ``traj``; returns a dict of logged arrays."""
    logs = simulate_tracking(
        traj,
        duration=duration,
        initial_state=x0,
        config=SimulatorConfig(
            integration_scheme="runge_kutta3", accuracy=accuracy, max_step_size=0.01
        ),
        **loop_options,
    )
    return {
        "time": logs.time,
        "state": logs.state,
        "reference": logs.reference,
        "rotor_speeds": logs.rotor_speeds,
        "attitude_reference": logs.attitude_reference,
        "position_error": logs.position_error,
    }
