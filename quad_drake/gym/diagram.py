"""The environments' Drake diagram and Simulator.

::

    action (4, in [-1, 1]) -> action_scaling -> command -> vehicle -> state -> observation
                                                                  |-> NavigationTask's monitor

``action_scaling`` is a stateless AffineSystem, u = offset + scale a (ActionScaling); the
vehicle is quad_drake.gym.vehicle's (fused or modular); ``observation`` is a
NavigationObservation. The diagram exports the input port "action" and the output port
"observation", which DrakeGymEnv reads.

Integration: by default Drake's RK3 without error control, one step per control period
(or the fewest equal steps of at most DEFAULT_MAX_INTEGRATOR_STEP each). The action is
held constant over the period (a zero-order hold) and the vehicle's dynamics are smooth
within it, so fixed steps are accurate (docs/guide/gym.md gives the error) and, unlike
error control, take the same steps in every episode: the same seed and actions give the
same observations to the bit, however the Simulator was used before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import AffineSystem

from quad_drake.gym.actions import ActionScaling
from quad_drake.gym.observation import NavigationObservation
from quad_drake.gym.task import NavigationTask, RewardConfig
from quad_drake.gym.vehicle import VehicleBuild, VehicleSystems, add_vehicle

__all__ = [
    "EnvSimulation",
    "build_simulation",
    "default_simulator_config",
    "DEFAULT_MAX_INTEGRATOR_STEP",
]

#: The longest step [s] of the default integration: a longer control period is split.
DEFAULT_MAX_INTEGRATOR_STEP = 0.01


def default_simulator_config(time_step: float) -> SimulatorConfig:
    """Fixed-step RK3 taking ceil(time_step / DEFAULT_MAX_INTEGRATOR_STEP) equal steps per
    control period ``time_step`` [s].

    The step is a hair (1e-9 relative) longer than the period's share, so that rounding in
    the period's end time never leaves a sliver of a step over.
    """
    steps = max(1, math.ceil(time_step / DEFAULT_MAX_INTEGRATOR_STEP - 1e-9))
    return SimulatorConfig(
        integration_scheme="runge_kutta3",
        max_step_size=time_step / steps * (1.0 + 1e-9),
        use_error_control=False,
    )


@dataclass
class EnvSimulation:
    """A built diagram with its Simulator, and the systems the environment reaches into."""

    build: VehicleBuild
    diagram: Any
    simulator: Simulator
    vehicle: VehicleSystems
    observation: NavigationObservation
    task: NavigationTask
    action_port: Any


def _scaling_system(scaling: ActionScaling) -> AffineSystem:
    """u = offset + diag(scale) a, without state."""
    return AffineSystem(
        A=np.zeros((0, 0)),
        B=np.zeros((0, 4)),
        f0=np.zeros(0),
        C=np.zeros((4, 0)),
        D=np.diag(scaling.scale),
        y0=np.asarray(scaling.offset, float),
    )


def build_simulation(
    build: VehicleBuild,
    scaling: ActionScaling,
    *,
    observation_low,
    observation_high,
    goal_in_observation: bool,
    range_rays: int,
    max_range: float,
    goal_radius: float,
    reward: RewardConfig,
    simulator_config: SimulatorConfig,
) -> EnvSimulation:
    """The diagram of the module docstring for ``build``, and its Simulator (monitored by
    the NavigationTask, configured by ``simulator_config``)."""
    builder = DiagramBuilder()
    scaler = builder.AddNamedSystem("action_scaling", _scaling_system(scaling))
    vehicle = add_vehicle(builder, build)
    observation = builder.AddNamedSystem(
        "observation",
        NavigationObservation(
            observation_low,
            observation_high,
            goal_in_observation=goal_in_observation,
            range_rays=range_rays,
            max_range=max_range,
        ),
    )
    builder.Connect(scaler.get_output_port(), vehicle.command_input_port)
    builder.Connect(vehicle.state_output_port, observation.state_input_port)
    builder.ExportInput(scaler.get_input_port(), "action")
    builder.ExportOutput(observation.observation_output_port, "observation")
    diagram = builder.Build()
    diagram.set_name(f"quad_drake_gym_{build.level}_{build.backend}")
    simulator = Simulator(diagram)
    ApplySimulatorConfig(simulator_config, simulator)
    hover = scaling.to_action(
        [build.params.mass * build.params.gravity, 0.0, 0.0, 0.0]
        if build.level == "thrust_rates"
        else [build.params.hover_rotor_speed()] * 4
    )
    task = NavigationTask(vehicle, goal_radius=goal_radius, reward=reward, hover_action=hover)
    simulator.set_monitor(task.monitor)
    return EnvSimulation(
        build=build,
        diagram=diagram,
        simulator=simulator,
        vehicle=vehicle,
        observation=observation,
        task=task,
        action_port=diagram.GetInputPort("action"),
    )
