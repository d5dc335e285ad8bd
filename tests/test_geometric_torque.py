"""The geometric controller's torque against Lee et al. (CDC 2010) Eq. 16, written out here.

At a tilted state spinning fast about no principal axis, with
attitude_derivatives = "zero" (Omega_d = Omega_d_dot = 0), Lee's law is

    M = -kR e_R - kOmega Omega + Omega x J Omega,

so that Euler's equation J Omega_dot = M - Omega x J Omega leaves
-kR e_R - kOmega Omega: the gyroscopic coupling cancelled. The rotation comes
from scipy (intrinsic ZYX) and the body rates from R^T R_dot by central
differences, not from the controller's helpers. With Z up the thrust is
+f R e3 and gravity -m g e3.
"""

import numpy as np
from scipy.spatial.transform import Rotation
from sim_helpers import controller_view

from quad_drake.controller import GeometricConfig, GeometricController
from quad_drake.params import QuadrotorParams

P = QuadrotorParams()
CONFIG = GeometricConfig(attitude_derivatives="zero")


def rotation(euler):
    roll, pitch, yaw = euler
    return Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()


def vee(S):
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def lee_thrust_and_torque(p, v, euler, euler_rates, p_d, yaw_d):
    """(f [N], M [N m], Omega [rad/s]) of Lee's law with Omega_d = 0 and a_d = 0."""
    m, g = P.mass, P.gravity
    J = np.diag([P.Ixx, P.Iyy, P.Izz])
    R = rotation(euler)
    h = 1e-6
    R_dot = (rotation(euler + h * euler_rates) - rotation(euler - h * euler_rates)) / (2 * h)
    omega = vee(R.T @ R_dot)
    F = -CONFIG.kx * (p - p_d) - CONFIG.kv * v + m * g * np.array([0.0, 0.0, 1.0])
    b3d = F / np.linalg.norm(F)
    b1c = np.array([np.cos(yaw_d), np.sin(yaw_d), 0.0])
    b2d = np.cross(b3d, b1c) / np.linalg.norm(np.cross(b3d, b1c))
    R_d = np.column_stack([np.cross(b2d, b3d), b2d, b3d])
    e_R = 0.5 * vee(R_d.T @ R - R.T @ R_d)
    f = F @ R[:, 2]
    M = -CONFIG.kR * e_R - CONFIG.kOmega * omega + np.cross(omega, J @ omega)
    return f, M, omega, e_R


def test_torque_is_lees_law_with_the_gyroscopic_term_cancelled():
    p, v = np.array([0.3, -0.2, 2.1]), np.array([0.4, 0.1, -0.2])
    euler, euler_rates = np.array([0.2, -0.15, 0.4]), np.array([2.5, -1.8, 1.2])
    p_d, yaw_d = np.array([0.0, 0.0, 2.0]), 0.5
    controller = GeometricController(P, CONFIG)
    context = controller.CreateDefaultContext()
    controller.state_input_port.FixValue(
        context, controller_view(controller, np.concatenate([p, euler, v, euler_rates]))
    )
    controller.reference_input_port.FixValue(context, np.concatenate([p_d, np.zeros(6)]))
    controller.yaw_reference_input_port.FixValue(context, [yaw_d])
    f, M, omega, e_R = lee_thrust_and_torque(p, v, euler, euler_rates, p_d, yaw_d)
    U = controller.thrust_and_torques_output_port.Eval(context)
    l = P.arm_length
    got = np.array([U[1] * l, U[2] * l, U[3]])
    J = np.diag([P.Ixx, P.Iyy, P.Izz])
    gyro = np.cross(omega, J @ omega)
    # The state spins about no principal axis: the gyroscopic term is far from zero
    # (0.023 N m here) and the check resolves it 1e5 times over.
    assert np.min(np.abs(omega)) > 1.0 and np.linalg.norm(gyro) > 5e-3
    assert abs(U[0] - f) < 1e-9 * f
    np.testing.assert_allclose(got, M, rtol=0, atol=1e-7)
    # Euler's equation with this torque: no gyroscopic coupling left.
    np.testing.assert_allclose(
        got - gyro, -CONFIG.kR * e_R - CONFIG.kOmega * omega, rtol=0, atol=1e-7
    )
