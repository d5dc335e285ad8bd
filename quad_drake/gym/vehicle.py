"""The vehicle the environments fly, wired into a DiagramBuilder for either backend.

``add_vehicle`` adds what turns a physical command (quad_drake.gym.actions) into motion:

* backend "modular": the project's systems, one job each::

      thrust_rates:  command -> BodyRateController -> RotorMixer -> [MotorDynamics] -> QuadrotorPlant
                                      ^-- kinematics ----------------------------------------'
      rotor_speeds:  command -> [MotorDynamics] -> QuadrotorPlant

* backend "fused": the same laws composed in one FusedVehicle (one compiled derivative).

MotorDynamics (the scenario's ``motor`` lag) is there only when the scenario has one. Both
give the same ports: a 4-vector command input, the plant's 12-state and kinematics
outputs and the commanded rotor speeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, PassThrough

from quad_drake.controller.mixer import RotorMixer
from quad_drake.disturbances import MotorDynamics
from quad_drake.gym.fused_vehicle import FusedVehicle
from quad_drake.gym.rate_controller import BodyRateController, BodyRateGains
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant

__all__ = ["VEHICLE_BACKENDS", "VehicleSystems", "VehicleBuild", "add_vehicle"]

#: The environments' backends (QuadrotorNavigationEnv's ``backend``).
VEHICLE_BACKENDS = ("fused", "modular")


@dataclass(frozen=True)
class VehicleBuild:
    """What the vehicle's systems are built from (equal builds give equal systems).

    level: the action level; backend: VEHICLE_BACKENDS; params: the controller-side vehicle
    (rate loop, mixer, action scaling); plant_params: the simulated vehicle; model: the
    plant model; motor_time_constant [s] (0: ideal rotors); rate_gains: the body-rate
    loop's; disturbance: the constant world force [N] and body torque [N m] (6).
    """

    level: str
    backend: str
    params: QuadrotorParams
    plant_params: QuadrotorParams
    model: str
    motor_time_constant: float
    rate_gains: BodyRateGains
    disturbance: tuple[float, ...]


@dataclass
class VehicleSystems:
    """The vehicle's systems in a diagram and the ports the environment uses.

    plant: the system holding the plant state (QuadrotorPlant or FusedVehicle); motor: the
    modular MotorDynamics or None; command_input_port (4); state_output_port (12);
    kinematics_output_port (18); rotor_speeds_output_port (4) [rad/s], the commanded speeds.
    """

    build: VehicleBuild
    plant: Any  # QuadrotorPlant or FusedVehicle
    motor: Any  # MotorDynamics or None
    command_input_port: Any
    state_output_port: Any
    kinematics_output_port: Any
    rotor_speeds_output_port: Any

    def set_initial_state(self, root_context, euler_state) -> None:
        """Sets the vehicle's state in ``root_context``: the plant at the Euler 12-state
        ``euler_state`` and lagged rotors, if any, at the hover speed."""
        context = self.plant.GetMyMutableContextFromRoot(root_context)
        if isinstance(self.plant, FusedVehicle):
            context.SetContinuousState(self.plant.initial_state(euler_state))
            return
        self.plant.SetFromEuler(context, np.asarray(euler_state, float))
        if self.motor is not None:
            self.motor.GetMyMutableContextFromRoot(root_context).SetContinuousState(
                self.plant.hover_rotor_speeds()
            )


def add_vehicle(builder: DiagramBuilder, build: VehicleBuild) -> VehicleSystems:
    """Adds the vehicle of ``build`` to ``builder`` (see the module docstring)."""
    disturbance = None
    if any(build.disturbance):
        disturbance = builder.AddNamedSystem(
            "constant_disturbance", ConstantVectorSource(np.asarray(build.disturbance, float))
        )
    if build.backend == "fused":
        vehicle = builder.AddNamedSystem(
            "fused_vehicle",
            FusedVehicle(
                build.level,
                build.params,
                plant_params=build.plant_params,
                model=build.model,
                motor_time_constant=build.motor_time_constant,
                rate_gains=build.rate_gains,
            ),
        )
        if disturbance is not None:
            builder.Connect(disturbance.get_output_port(), vehicle.disturbance_input_port)
        return VehicleSystems(
            build=build,
            plant=vehicle,
            motor=None,
            command_input_port=vehicle.command_input_port,
            state_output_port=vehicle.state_output_port,
            kinematics_output_port=vehicle.kinematics_output_port,
            rotor_speeds_output_port=vehicle.rotor_speeds_output_port,
        )
    if build.backend != "modular":
        raise ValueError(
            f"QuadrotorNavigationEnv.backend = {build.backend!r}: valid backends are "
            f"{', '.join(VEHICLE_BACKENDS)}"
        )
    plant = builder.AddNamedSystem("plant", QuadrotorPlant(build.plant_params, model=build.model))
    if disturbance is not None:
        builder.Connect(disturbance.get_output_port(), plant.disturbance_input_port)
    if build.level == "thrust_rates":
        rates = builder.AddNamedSystem(
            "body_rate_controller", BodyRateController(build.params, build.rate_gains)
        )
        mixer = builder.AddNamedSystem("rotor_mixer", RotorMixer(build.params, mode="desaturating"))
        builder.Connect(plant.kinematics_output_port, rates.kinematics_input_port)
        builder.Connect(rates.thrust_and_torques_output_port, mixer.thrust_and_torques_input_port)
        command, speeds = rates.command_input_port, mixer.rotor_speeds_output_port
    else:
        # The command goes to the rotors as it is: a pass-through so that the command port
        # belongs to a system of the vehicle whatever the rest is.
        passthrough = builder.AddNamedSystem("rotor_speed_commands", PassThrough(4))
        command, speeds = passthrough.get_input_port(), passthrough.get_output_port()
    motor = None
    commanded = speeds
    if build.motor_time_constant > 0:
        motor = builder.AddNamedSystem(
            "motor_dynamics", MotorDynamics(build.motor_time_constant, plant.hover_rotor_speeds())
        )
        builder.Connect(speeds, motor.rotor_speed_commands_input_port)
        speeds = motor.rotor_speeds_output_port
    builder.Connect(speeds, plant.rotor_speeds_input_port)
    return VehicleSystems(
        build=build,
        plant=plant,
        motor=motor,
        command_input_port=command,
        state_output_port=plant.state_output_port,
        kinematics_output_port=plant.kinematics_output_port,
        rotor_speeds_output_port=commanded,
    )
