"""The LQR's yaw error is the short angle between heading and reference.

A yaw reference just across +-pi from the heading is a small turn. The hover
dynamics do not depend on the heading, so with no other error the command
must be that of the same small turn made from yaw 0, and its yaw torque U4
must turn the vehicle the short way (the plant's psi'' has the sign of U4).
"""

import math

import numpy as np
import pytest

from quad_drake.controller import LqrController
from quad_drake.params import QuadrotorParams

P = QuadrotorParams()
CONTROLLER = LqrController(P)


def hover_command(yaw, yaw_ref):
    """(requested U1..U4, rotor speeds [rad/s]) of the LQR hovering at 1 m with heading ``yaw``."""
    context = CONTROLLER.CreateDefaultContext()
    state = np.zeros(12)
    state[2], state[5] = 1.0, yaw
    CONTROLLER.state_input_port.FixValue(context, state)
    CONTROLLER.reference_input_port.FixValue(context, [0.0, 0.0, 1.0] + [0.0] * 6)
    CONTROLLER.yaw_reference_input_port.FixValue(context, [yaw_ref])
    if CONTROLLER.needs_jerk_snap:
        CONTROLLER.reference_jerk_snap_input_port.FixValue(context, np.zeros(6))
    return (
        CONTROLLER.thrust_and_torques_output_port.Eval(context),
        CONTROLLER.rotor_speeds_output_port.Eval(context),
    )


@pytest.mark.parametrize(
    "yaw, yaw_ref, turn",
    [
        (math.pi - 0.05, -math.pi + 0.05, 0.1),  # across +pi: turn left by 0.1 rad
        (-math.pi + 0.05, math.pi - 0.05, -0.1),  # across -pi: turn right by 0.1 rad
        (math.pi - 0.05, 3 * math.pi + 0.05, 0.1),  # the same reference two turns on
    ],
)
def test_yaw_reference_across_pi_commands_the_short_turn(yaw, yaw_ref, turn):
    request, speeds = hover_command(yaw, yaw_ref)
    same_turn_from_zero, speeds_from_zero = hover_command(0.0, turn)
    assert math.copysign(1.0, request[3]) == math.copysign(1.0, turn)
    np.testing.assert_allclose(request, same_turn_from_zero, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(speeds, speeds_from_zero, rtol=1e-12)
    # A 0.1 rad turn asks for a small change: every rotor within 10 % of hover.
    np.testing.assert_allclose(speeds, P.hover_rotor_speed(), rtol=0.1)
