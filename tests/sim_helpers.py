"""Closed-loop simulation helpers shared by the controller tests.

The reference quintic is built here from equations.md §4 directly (not with
quad_drake.trajectory), so the controller tests do not depend on the planner.
"""

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from quad_drake import QuadrotorParams, QuadrotorPlant
from quad_drake.controller import BacksteppingGains, IntegralBacksteppingController


def quintic_move(p0, p1, tf, hold):
    """r(t) = p0 + (p1-p0)(10 s^3 - 15 s^4 + 6 s^5), s = t/tf, then hold at p1."""
    d = np.asarray(p1, float) - np.asarray(p0, float)
    move = np.empty((3, 1), dtype=object)
    rest = np.empty((3, 1), dtype=object)
    for i in range(3):
        move[i, 0] = Polynomial(np.array([p0[i], 0, 0, 10 * d[i] / tf ** 3,
                                          -15 * d[i] / tf ** 4, 6 * d[i] / tf ** 5]))
        rest[i, 0] = Polynomial(float(p1[i]))
    return PiecewisePolynomial([move, rest], [0.0, tf, tf + hold])


def step_reference(p, duration):
    """A constant reference at p (the vehicle starts elsewhere: a step)."""
    return PiecewisePolynomial.ZeroOrderHold([0.0, duration],
                                             np.column_stack([p, p]).astype(float))


def fly(traj, *, gains=None, params=None, plant_params=None, yaw=0.0, x0=None,
        disturbance=None, duration=None, accuracy=1e-6, period=0.01):
    """Simulates plant + controller on ``traj``; returns a dict of logged arrays."""
    params = params or QuadrotorParams()
    gains = gains or BacksteppingGains()
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(plant_params or params))
    ctrl = b.AddSystem(IntegralBacksteppingController(params, gains))
    src = b.AddSystem(TrajectorySource(traj, output_derivative_order=2))
    yaw_src = b.AddSystem(ConstantVectorSource([yaw]))
    b.Connect(plant.state_output_port, ctrl.state_input_port)
    b.Connect(src.get_output_port(), ctrl.reference_input_port)
    b.Connect(yaw_src.get_output_port(), ctrl.yaw_reference_input_port)
    if ctrl.needs_jerk_snap:
        js = b.AddSystem(TrajectorySource(traj.derivative(3), output_derivative_order=1))
        b.Connect(js.get_output_port(), ctrl.reference_jerk_snap_input_port)
    if disturbance is not None:
        dist = b.AddSystem(ConstantVectorSource(np.asarray(disturbance, float)))
        b.Connect(dist.get_output_port(), plant.disturbance_input_port)
    b.Connect(ctrl.rotor_speeds_output_port, plant.rotor_speeds_input_port)
    logs = {
        "state": LogVectorOutput(plant.state_output_port, b, publish_period=period),
        "reference": LogVectorOutput(src.get_output_port(), b, publish_period=period),
        "rotor_speeds": LogVectorOutput(ctrl.rotor_speeds_output_port, b, publish_period=period),
        "attitude_reference": LogVectorOutput(ctrl.attitude_reference_output_port, b,
                                              publish_period=period),
    }
    diagram = b.Build()
    sim = Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta3",
                                         accuracy=accuracy, max_step_size=0.01), sim)
    ctx = sim.get_mutable_context()
    if x0 is not None:
        plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(np.asarray(x0, float))
    sim.AdvanceTo(duration if duration is not None else traj.end_time())
    out = {k: v.FindLog(ctx).data() for k, v in logs.items()}
    out["time"] = logs["state"].FindLog(ctx).sample_times()
    out["position_error"] = np.linalg.norm(out["state"][:3] - out["reference"][:3], axis=0)
    return out
