"""The peer controllers' composed laws: one source on every target, and what the systems output.

The LQR and geometric LeafSystems on float run their law compiled with
numba; their AutoDiffXd/Expression copies run it on pydrake.math. The
compiled law must give the pydrake.math law's numbers on floats, and the
system's ports must carry exactly the law's result (speeds, requested
thrust and torques, attitude reference, integral derivatives), with the
jerk/snap and integrals read as zero where the system has no such input or
state.
"""

import numpy as np
import pytest
from sim_helpers import PEER_CONTROLLERS, controller_view

from quad_drake.controller import GeometricController, LqrController
from quad_drake.laws import bind
from quad_drake.laws.geometric import geometric_controller
from quad_drake.laws.lqr import lqr_controller

CONTROLLERS = PEER_CONTROLLERS
LAWS = {LqrController: lqr_controller, GeometricController: geometric_controller}


def _draws(seed, count):
    """(state, reference, yaw_ref, jerk_snap, integrals): near hover, then far from it
    (rotors at their limits, large tilts and rates, headings past +-pi)."""
    rng = np.random.default_rng(seed)
    for i in range(count):
        s = 0.1 if i < count // 2 else 3.0
        state = np.r_[
            rng.uniform(-1, 1, 3) * s,
            rng.uniform(-0.4, 0.4, 2) * s,
            rng.uniform(-4, 4),
            rng.uniform(-1, 1, 6) * s,
        ]
        yaw_ref = state[5] + 2 * np.pi * rng.integers(-1, 2) + rng.uniform(-1, 1) * s
        yield (
            state,
            rng.uniform(-1, 1, 9) * s,
            yaw_ref,
            rng.uniform(-1, 1, 6) * s,
            rng.uniform(-0.5, 0.5, 3) * s,
        )


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_compiled_law_equals_the_pydrake_math_law_on_floats(name):
    controller = CONTROLLERS[name]()
    law = LAWS[type(controller)]
    compiled, drake = bind(law, "numba"), bind(law, "drake")
    assert hasattr(compiled, "py_func") and not hasattr(drake, "py_func")
    clipped = 0
    for state, ref, yaw_ref, js, xi in _draws(5, 60):
        args = (
            np.array(controller_view(controller, state), float),
            ref,
            yaw_ref,
            js,
            xi,
            *controller.law_parameters,
        )
        got, expected = np.array(compiled(*args)), np.array(drake(*args))
        assert got.shape == (15,) and np.all(np.isfinite(got))
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
        clipped += expected[11] > 0
    # The mixer's limiting branches ran in both, and so did its no-limit branch.
    assert 0 < clipped < 60


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_system_outputs_are_the_laws_result(name):
    controller = CONTROLLERS[name]()
    law = bind(LAWS[type(controller)], "drake")
    has_integrals = controller.num_continuous_states() == 3
    assert has_integrals == (name not in ("lqr_no_integral", "geometric_lee"))
    for state, ref, yaw_ref, js, xi in _draws(9, 10):
        context = controller.CreateDefaultContext()
        controller.state_input_port.FixValue(context, controller_view(controller, state))
        controller.reference_input_port.FixValue(context, ref)
        controller.yaw_reference_input_port.FixValue(context, [yaw_ref])
        if controller.needs_jerk_snap:
            controller.reference_jerk_snap_input_port.FixValue(context, js)
        else:
            js = np.zeros(6)
        if has_integrals:
            context.SetContinuousState(xi)
        else:
            xi = np.zeros(3)
        expected = np.array(
            law(
                controller_view(controller, state), ref, yaw_ref, js, xi, *controller.law_parameters
            )
        )
        np.testing.assert_allclose(
            controller.rotor_speeds_output_port.Eval(context), expected[0:4], rtol=1e-12, atol=1e-12
        )
        np.testing.assert_allclose(
            controller.thrust_and_torques_output_port.Eval(context),
            expected[4:8],
            rtol=1e-12,
            atol=1e-12,
        )
        np.testing.assert_allclose(
            controller.attitude_reference_output_port.Eval(context),
            expected[8:11],
            rtol=1e-12,
            atol=1e-12,
        )
        if has_integrals:
            xi_dot = controller.EvalTimeDerivatives(context).CopyToVector()
            np.testing.assert_allclose(xi_dot, expected[12:15], rtol=1e-12, atol=1e-12)
            if expected[11] == 0:  # no clipping: the integrand is the position error
                np.testing.assert_array_equal(xi_dot, state[:3] - ref[:3])
