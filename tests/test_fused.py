"""The fused fast path (quad_drake.fused) against the modular diagram, its source of truth.

Three levels: the time derivative and outputs at seeded random states for
every switch of the law (including rotor saturation, the solver's limits and
the flatness gate, counted so the comparison cannot pass on unsaturated
samples only); fixed-step trajectories over the paper mission for the
default law, paper_faithful and each disturbance the fused loop supports;
and mission.fly's metrics.
"""

import copy
import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from sim_helpers import plant_output_for

from quad_drake import mission
from quad_drake.config import ConfigError
from quad_drake.controller import BacksteppingGains, IntegralBacksteppingController
from quad_drake.disturbances import MotorDynamics
from quad_drake.fused import FusedQuadrotorLoop
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import simulate

FIXED_STEP = SimulatorConfig(
    integration_scheme="runge_kutta3", use_error_control=False, max_step_size=0.01
)


def _modular(params, gains, plant_params, model, tau):
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(plant_params, model=model))
    ctrl = b.AddSystem(IntegralBacksteppingController(params, gains))
    b.Connect(plant_output_for(plant, ctrl), ctrl.state_input_port)
    speeds, motor = ctrl.rotor_speeds_output_port, None
    if tau > 0:
        motor = b.AddSystem(MotorDynamics(tau))
        b.Connect(speeds, motor.rotor_speed_commands_input_port)
        speeds = motor.rotor_speeds_output_port
    b.Connect(speeds, plant.rotor_speeds_input_port)
    b.ExportInput(ctrl.reference_input_port, "reference")
    b.ExportInput(ctrl.yaw_reference_input_port, "yaw_reference")
    if ctrl.needs_jerk_snap:
        b.ExportInput(ctrl.reference_jerk_snap_input_port, "reference_jerk_snap")
    b.ExportInput(plant.disturbance_input_port, "disturbance")
    return b.Build(), plant, ctrl, motor


LAWS = {
    "default": {},
    "paper_faithful": {"paper_faithful": True},
    "zero": {"attitude_derivatives": "zero"},
    "filter": {"attitude_derivatives": "filter"},
    "clip_reference_heading": {"mixer": "clip", "heading": "reference"},
    "no_gyro_no_anti_windup": {"gyro_compensation": False, "anti_windup": False},
}


@pytest.mark.parametrize(
    "model, tau, mismatch", [("newton_euler", 0.0, False), ("paper", 0.05, True)]
)
@pytest.mark.parametrize("law", sorted(LAWS))
def test_derivative_and_outputs_match_the_modular_systems(law, model, tau, mismatch):
    rng = np.random.default_rng(7)
    params = QuadrotorParams()
    plant_params = params.replace(mass=0.6, Ixx=7e-3, Kf=3e-5, Jr=8e-5) if mismatch else params
    gains = BacksteppingGains(**LAWS[law]).validate()
    diagram, plant, ctrl, motor = _modular(params, gains, plant_params, model, tau)
    fused = FusedQuadrotorLoop(
        params, gains, plant_params=plant_params, model=model, motor_time_constant=tau
    )
    root = diagram.CreateDefaultContext()
    fctx = fused.CreateDefaultContext()
    filt = (
        ctrl.GetSubsystemByName("command_filter")
        if gains.effective_attitude_derivatives == "filter"
        else None
    )
    leaves = [plant, ctrl.position_loop, ctrl.attitude_loop] + [s for s in (filt, motor) if s]
    mixer, solver = ctrl.rotor_mixer, ctrl.attitude_reference_solver
    saturated = limited = 0
    n = 150
    for _ in range(n):
        # Half the samples near hover (within every limit), half far from it.
        k = 0.01 if rng.random() < 0.5 else 1.0
        yaw = rng.uniform(-3, 3)
        x = np.concatenate(
            [
                k * rng.uniform(-2, 2, 3),
                k * rng.uniform(-0.6, 0.6, 2),
                [yaw],
                k * rng.uniform(-3, 3, 6),
                k * rng.uniform(-0.5, 0.5, 6),
            ]
        )
        if filt:
            x = np.concatenate([x, k * rng.uniform(-0.3, 0.3, 2), k * rng.uniform(-2, 2, 2)])
        if motor:
            x = np.concatenate([x, rng.uniform(100, 260, 4)])
        inputs = {
            "reference": k
            * np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-3, 3, 3), rng.uniform(-6, 6, 3)]),
            "yaw_reference": [yaw + k * rng.uniform(-3, 3)],
            "reference_jerk_snap": k
            * np.concatenate([rng.uniform(-10, 10, 3), rng.uniform(-50, 50, 3)]),
            "disturbance": k * np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-0.01, 0.01, 3)]),
        }
        at = 0
        for leaf in leaves:
            size = leaf.num_continuous_states()
            leaf.GetMyMutableContextFromRoot(root).SetContinuousState(x[at : at + size])
            at += size
        fctx.SetContinuousState(x)
        for name, value in inputs.items():
            if diagram.HasInputPort(name):
                diagram.GetInputPort(name).FixValue(root, value)
                fused.GetInputPort(name).FixValue(fctx, value)
        expected = np.concatenate(
            [
                leaf.EvalTimeDerivatives(leaf.GetMyContextFromRoot(root)).CopyToVector()
                for leaf in leaves
            ]
        )
        np.testing.assert_allclose(
            fused.EvalTimeDerivatives(fctx).CopyToVector(), expected, rtol=1e-12, atol=1e-9
        )
        for port in ("rotor_speeds", "thrust_and_torques", "attitude_reference"):
            np.testing.assert_allclose(
                fused.GetOutputPort(port).Eval(fctx),
                ctrl.GetOutputPort(port).Eval(ctrl.GetMyContextFromRoot(root)),
                rtol=1e-12,
                atol=1e-9,
                err_msg=port,
            )
        saturated += (
            mixer.rotor_saturation_output_port.Eval(mixer.GetMyContextFromRoot(root))[0] > 0
        )
        limited += (
            solver.acceleration_shortfall_output_port.Eval(solver.GetMyContextFromRoot(root))[0] > 0
        )
    # Both sides of the rotor limits and of the solver's limits were compared.
    assert 0.1 * n < saturated < 0.9 * n
    assert 0.1 * n < limited < 0.9 * n


@pytest.fixture(scope="module")
def paper():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    plan, trajectory = mission.plan_mission(scenario)
    return scenario, plan, trajectory


def _fixed_step_logs(paper, backend, duration, **changes):
    scenario, plan, trajectory = paper
    scenario = copy.deepcopy(scenario)
    scenario.backend = backend
    for key, value in changes.items():
        block, _, field = key.partition("__")
        if field:
            setattr(
                scenario, block, dataclasses.replace(getattr(scenario, block), **{field: value})
            )
        else:
            setattr(scenario, key, value)
    built = mission.build_mission_diagram(scenario, plan=plan, trajectory=trajectory)
    logs, _ = simulate(
        built.diagram,
        built.loop,
        duration=duration or built.duration,
        config=FIXED_STEP,
        initial_state=mission._initial_state(scenario),
        breakpoints=built.loop.breakpoints,
    )
    return logs


# (duration [s] or None for the whole 37.5 s mission, scenario changes). The
# variants fly the first 8 s (climb and first turns) to keep the file fast.
TRAJECTORY_CASES = {
    "default": (None, {}),
    "paper_faithful": (8.0, {"controller": BacksteppingGains(paper_faithful=True)}),
    "filter": (8.0, {"controller": BacksteppingGains(attitude_derivatives="filter")}),
    "paper_plant": (8.0, {"plant_model": "paper"}),
    "constant_disturbance": (
        8.0,
        {"disturbance__force": [0.5, -0.3, 0.2], "disturbance__torque": [1e-3, 0.0, -2e-3]},
    ),
    "model_error": (
        8.0,
        {
            "model_error__mass": 1.1,
            "model_error__Ixx": 0.9,
            "model_error__Kf": 0.95,
            "model_error__Jr": 1.3,
        },
    ),
    "wind_and_gusts": (
        8.0,
        {
            "wind__mean_velocity": [2.0, 1.0, 0.0],
            "wind__gusts": dataclasses.replace(
                load_scenario(bundled_scenario_path("paper_forest")).wind.gusts,
                intensity=[0.5, 0.5, 0.2],
            ),
        },
    ),
    "push": (8.0, {"push__impulse": [1.0, 0.5, -0.3], "push__time": 2.0}),
    "motor_lag": (8.0, {"motor__time_constant": 0.1196}),
    "sensor_noise": (
        8.0,
        {
            "sensor_noise__position_std": 0.002,
            "sensor_noise__rate_std": 0.01,
            "sensor_noise__period": 0.01,
        },
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(TRAJECTORY_CASES))
def test_fused_and_modular_trajectories_agree_at_a_fixed_step(paper, case):
    duration, changes = TRAJECTORY_CASES[case]
    modular = _fixed_step_logs(paper, "modular", duration, **changes)
    fused = _fixed_step_logs(paper, "fused", duration, **changes)
    assert modular.state.shape == fused.state.shape and modular.state.shape[1] > 700
    np.testing.assert_allclose(fused.state, modular.state, rtol=0, atol=1e-9)
    for name in (
        "rotor_speeds",
        "thrust_and_torques",
        "attitude_reference",
        "actual_rotor_speeds",
        "measured_state",
    ):
        if getattr(modular, name) is not None:
            np.testing.assert_allclose(
                getattr(fused, name), getattr(modular, name), rtol=1e-9, atol=1e-9, err_msg=name
            )
    # The run moved: the comparison is not of two vehicles at rest.
    assert np.ptp(modular.state[2]) > 1.0


@pytest.mark.slow
def test_fly_gives_the_same_metrics_with_the_fused_backend(paper):
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.backend = "modular"
    modular = mission.fly(scenario)
    scenario.backend = "fused"
    fused = mission.fly(scenario)
    assert fused.mission.loop.plant is fused.mission.loop.controller
    assert isinstance(fused.mission.loop.plant, FusedQuadrotorLoop)
    skip = {"wall_time_s", "sim_to_wall_ratio", "planning_time_s", "provenance"}
    assert {k: v for k, v in fused.metrics["provenance"].items() if k != "backend"} == {
        k: v for k, v in modular.metrics["provenance"].items() if k != "backend"
    }
    assert (fused.metrics["provenance"]["backend"], modular.metrics["provenance"]["backend"]) == (
        "fused",
        "modular",
    )
    for key, value in modular.metrics.items():
        if key in skip:
            continue
        if isinstance(value, float):
            assert fused.metrics[key] == pytest.approx(value, rel=1e-6, abs=1e-6), key
        else:
            assert fused.metrics[key] == value, key
    assert modular.metrics["max_position_error_m"] > 0


def test_backend_is_validated():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.backend = "compiled"
    with pytest.raises(ConfigError, match="backend = 'compiled'"):
        scenario.validate()


def test_backend_loads_from_yaml(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("world: {}\nbackend: modular\n")
    assert load_scenario(path).backend == "modular"
    assert load_scenario(bundled_scenario_path("paper_forest")).backend == "fused"
