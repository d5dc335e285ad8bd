"""Every backend flies the same flight: fused and batched against the modular diagram.

The cases are the product of every controller setting (integral backstepping in
each mode, LQR, geometric), every disturbance (alone, and all at once) and
both plant models. Each is a short mission (a 3 m hop in an empty map and a
0.5 s hold) flown at a fixed step, so that the three backends take the same
steps: the modular systems of Fig. 1, the fused loop (one compiled system)
and a batch of one (BatchedQuadrotorLoops). They evaluate the same laws
(quad_drake.laws) through different wiring (ports against one composed
function; Drake's TrajectorySource against the batch's own polynomial
evaluation), so the states agree to rounding: 1e-9 in SI units.
"""

import dataclasses
import itertools

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig
from scenario_texts import HOP

from quad_drake import mission
from quad_drake.batched import fly_batch
from quad_drake.controller import BacksteppingGains
from quad_drake.controller.geometric import GeometricConfig
from quad_drake.controller.lqr import LqrConfig
from quad_drake.disturbances import (
    GustConfig,
    MotorConfig,
    PushConfig,
    SensorNoiseConfig,
    WindConfig,
)
from quad_drake.disturbances.config import ModelErrorConfig
from quad_drake.scenario import DisturbanceConfig, load_scenario

FIXED_STEP = SimulatorConfig(
    integration_scheme="runge_kutta3", use_error_control=False, max_step_size=0.005
)

CONTROLLERS = {
    "backstepping": {},
    "backstepping_filter": {"controller": BacksteppingGains(attitude_derivatives="filter")},
    "backstepping_zero_clip": {
        "controller": BacksteppingGains(
            attitude_derivatives="zero", mixer="clip", heading="reference"
        )
    },
    "backstepping_paper": {"controller": BacksteppingGains(paper_faithful=True)},
    "lqr": {"controller_kind": "lqr"},
    "lqr_no_integral_acceleration": {
        "controller_kind": "lqr",
        "lqr": LqrConfig(integral_weight=0.0, feedforward="acceleration"),
    },
    "geometric": {"controller_kind": "geometric"},
    "geometric_lee_model": {
        "controller_kind": "geometric",
        "geometric": GeometricConfig(ki=0.0, attitude_derivatives="model"),
    },
}
# Flown with the disturbances that have a motor lag only (the last test).
WITH_MOTORS = {"backstepping_rotor_loop": {"controller": BacksteppingGains(rotor_speed_loop=True)}}
DISTURBANCES = {
    "none": {},
    "constant": {
        "disturbance": DisturbanceConfig(force=[0.3, -0.2, 0.1], torque=[1e-3, 0.0, -1e-3])
    },
    "wind": {
        "wind": WindConfig(
            mean_velocity=[1.5, -0.5, 0.0],
            drag_coefficient=0.05,
            gusts=GustConfig(intensity=[0.8, 0.8, 0.4], seed=3),
        )
    },
    "push": {"push": PushConfig(impulse=[0.2, 0.1, -0.05], time=1.0, duration=0.1)},
    "sensor_noise": {
        "sensor_noise": SensorNoiseConfig(position_std=0.002, rate_std=0.01, period=0.01, seed=5)
    },
    "motor_lag": {"motor": MotorConfig(time_constant=0.03)},
    "model_error": {"model_error": ModelErrorConfig(mass=1.05, Ixx=0.95, Kf=1.02)},
}
DISTURBANCES["all"] = {k: v for case in DISTURBANCES.values() for k, v in case.items()}
PLANTS = ("newton_euler", "paper")
CASES = list(itertools.product(CONTROLLERS, DISTURBANCES, PLANTS))
# The fast tier: every controller with every disturbance at once, every disturbance
# with the default controller, and the paper plant once.
FAST = (
    {(c, "all", "newton_euler") for c in CONTROLLERS}
    | {("backstepping", d, "newton_euler") for d in DISTURBANCES}
    | {("lqr", "all", "paper")}
)


def _scenario(tmp_path, controller, disturbance, plant, backend):
    path = tmp_path / "hop.yaml"
    path.write_text(HOP)
    s = load_scenario(path)
    settings = {**CONTROLLERS, **WITH_MOTORS}[controller]
    for key, value in {**settings, **DISTURBANCES[disturbance]}.items():
        setattr(s, key, dataclasses.replace(value) if dataclasses.is_dataclass(value) else value)
    s.plant_model, s.backend = plant, backend
    s.simulator = FIXED_STEP
    return s.validate()


def _check(logs, reference, what):
    assert logs.state.shape == reference.state.shape, what
    np.testing.assert_allclose(logs.state, reference.state, rtol=0, atol=1e-9, err_msg=what)
    for name in (
        "rotor_speeds",
        "thrust_and_torques",
        "attitude_reference",
        "actual_rotor_speeds",
        "measured_state",
    ):
        if getattr(reference, name) is not None:
            np.testing.assert_allclose(
                getattr(logs, name),
                getattr(reference, name),
                rtol=1e-9,
                atol=1e-9,
                err_msg=f"{what}: {name}",
            )


@pytest.mark.parametrize(
    "controller, disturbance, plant",
    [pytest.param(*case, marks=() if case in FAST else pytest.mark.slow) for case in CASES],
)
def test_fused_and_batched_fly_the_modular_flight(tmp_path, controller, disturbance, plant):
    modular = mission.fly(_scenario(tmp_path, controller, disturbance, plant, "modular"))
    fused = mission.fly(_scenario(tmp_path, controller, disturbance, plant, "fused"))
    [batched] = fly_batch([_scenario(tmp_path, controller, disturbance, plant, "batched")])
    assert batched.error is None, batched.error
    # The flight moved: the comparison is not of two vehicles at rest.
    assert np.ptp(modular.logs.state[0]) > 2.0
    _check(fused.logs, modular.logs, "fused")
    _check(batched.result.logs, modular.logs, "batched")


@pytest.mark.parametrize("disturbance", ["all", pytest.param("motor_lag", marks=pytest.mark.slow)])
def test_the_rotor_speed_loop_flies_alike_on_every_backend(tmp_path, disturbance):
    # Only the cases with a lag: the rotor-speed loop reads the motors. The controller
    # models OS4's 0.1196 s lag, the plant's is 0.03 s (a model error).
    test_fused_and_batched_fly_the_modular_flight(
        tmp_path, "backstepping_rotor_loop", disturbance, "newton_euler"
    )
