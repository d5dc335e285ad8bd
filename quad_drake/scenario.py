"""The run's file: a tree of dataclasses loaded from YAML (Drake yaml_load_typed).

A scenario YAML has these top-level keys (all optional; missing ones keep the
defaults below)::

    world:      {bounds: {min, max}, trees: [{x, y, radius, height}], boxes: [{center, size}]}
    forest:     {kind: scenario, seed, tree_count, radius, height, ...}   # or kind: random
    start:      [x, y, z]       # m
    goal:       [x, y, z]       # m
    yaw:        0.0             # rad, constant yaw reference (the paper's pilot-given yaw)
    planner:    {kind, resolution, connectivity, safety_margin, algorithm}   # grid, gcs, online
    sensor:     {horizontal_fov, vertical_fov, max_range, rate, range_std, dropout, ...}  # lidar
    online:     {rate, map_resolution, horizon, timeout, candidates}   # planner.kind: online
    gcs:        {GcsConfig fields}   # regions and GCS settings of planner.kind: gcs
    trajectory: {kind, average_speed, max_acceleration, speed_reduction}   # kind: quintic or min_snap
    min_snap:   {degree, solver, time_allocation, ...}   # MinSnapSettings of trajectory.kind: min_snap
    vehicle:    {QuadrotorParams fields}   # OS4; or an airframe: crazyflie, or
                # {airframe: crazyflie, mass: 0.031} (quad_drake.airframes)
    controller: {BacksteppingGains fields}
    controller_kind: backstepping   # or "lqr" / "geometric" (quad_drake.controller.select)
    lqr:        {LqrConfig fields}         # weights and feed-forward of controller_kind: lqr
    geometric:  {GeometricConfig fields}   # gains of controller_kind: geometric
    plant_model: newton_euler   # or "paper" (the small-angle model) or "quaternion"
    hold_time:  5.0             # s, hover at the goal after the trajectory ends
    disturbance: {force: [Fx, Fy, Fz], torque: [tx, ty, tz]}   # N (world), N m (body)
    wind:       {mean_velocity, drag_coefficient, gusts: {intensity, length_scale, ...}}
    push:       {impulse: [Ix, Iy, Iz], time, duration}   # N s (world), s
    sensor_noise: {seed, period, position_std, ..., rate_bias}   # on what the controller sees
    model_error: {mass, Ixx, Iyy, Izz, Kf, Km, Jr}   # factors: plant = vehicle x factor
    motor:      {time_constant}   # s, first-order rotor-speed lag; 0 = ideal rotors
    aero:       {enabled: false}   # vehicle.aero's rotor and body aerodynamics (§11)
    imu:        {enabled, rate, accel_noise_density, ...}   # an IMU on the plant, logged (§13)
    mocap:      {enabled, rate, latency, position_std, attitude_std, dropout}   # logged (§13)
    estimator:  {enabled, feeds_controller, initial_*_std, ...}   # EKF on imu + mocap (§15)
    backend:    fused           # plant and controller in one compiled system; "modular": the
                                # systems of Fig. 1; "batched": as fused for one mission
    simulator:  {integration_scheme, accuracy, max_step_size, ...}   # Drake SimulatorConfig
    output:     {log_period, replay_period, recording}

Unknown keys and wrong types are errors that name the file and the dotted
field path (quad_drake.config.load_config). ``Scenario.resolved()`` makes
the concrete ResolvedScenario every later step reads (planning, the diagram,
the metrics): validated, with its random forest generated. To extend the
scenario, add a field with a ``default_factory`` and check it in
``Scenario.validate``.
"""

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from quad_drake.config import (
    ConfigError,
    check_finite,
    check_nonnegative,
    check_positive,
    check_types,
    load_validated,
)
from quad_drake.controller.gains import BacksteppingGains
from quad_drake.controller.geometric import GeometricConfig
from quad_drake.controller.lqr import LqrConfig
from quad_drake.controller.select import ControllerChoice
from quad_drake.disturbances.config import (
    ModelErrorConfig,
    MotorConfig,
    PushConfig,
    SensorNoiseConfig,
    WindConfig,
)
from quad_drake.estimation import EstimatorConfig
from quad_drake.kinds import BACKENDS
from quad_drake.limits import (
    MAX_FLIGHT_DURATION_S,
    MAX_LOG_SAMPLES,
    check_clearance_samples,
    check_reference_duration,
    min_reference_duration,
)
from quad_drake.params import AeroConfig, QuadrotorParams
from quad_drake.planning.gcs import GcsConfig
from quad_drake.planning.online_config import OnlinePlannerConfig
from quad_drake.planning.planner import PlannerConfig, check_grid_size
from quad_drake.planning.random_forest import ForestConfig, scenario_forest
from quad_drake.planning.world import World
from quad_drake.plant import PLANT_MODELS
from quad_drake.recording import RECORDINGS
from quad_drake.sensors.config import ImuConfig, MocapConfig, RangeSensorConfig
from quad_drake.trajectory import PEAK_SPEED_FACTOR, TrajectoryConfig
from quad_drake.trajectory.min_snap import MinSnapSettings

__all__ = [
    "Scenario",
    "ResolvedScenario",
    "ForestConfig",
    "PlannerConfig",
    "TrajectoryConfig",
    "DisturbanceConfig",
    "OutputConfig",
    "default_simulator_config",
    "load_scenario",
    "bundled_scenario_path",
    "bundled_scenario_names",
]

_SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"


@dataclass
class DisturbanceConfig:
    """A constant disturbance on the vehicle for the whole flight."""

    force: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # N, world frame
    torque: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # N m, body frame

    def validate(self, *, name: str = "disturbance") -> "DisturbanceConfig":
        for key in ("force", "torque"):
            v = getattr(self, key)
            if len(v) != 3:
                raise ConfigError(f"{name}.{key} = {v!r}: must have 3 entries")
            for i, x in enumerate(v):
                check_finite(f"{name}.{key}", f"[{i}]", x)
        return self

    def as_vector(self) -> list[float]:
        """The plant's 6-vector disturbance input: force [N], then torque [N m]."""
        return [float(x) for x in (*self.force, *self.torque)]


@dataclass
class OutputConfig:
    """What a run records."""

    log_period: float = 0.01  # s, sampling period of every logged signal
    replay_period: float = 1.0 / 30.0  # s, frame period of the Meshcat replay
    # "steps": every integrator step is recorded and the logs sampled afterwards
    # (nothing cuts the steps); "periodic": Drake LogVectorOutput loggers
    # publishing every log_period, each publish ending a step.
    recording: str = "steps"

    def validate(self, *, name: str = "output") -> "OutputConfig":
        check_positive(name, "log_period", self.log_period)
        check_positive(name, "replay_period", self.replay_period)
        if self.recording not in RECORDINGS:
            raise ConfigError(
                f"{name}.recording = {self.recording!r}: valid recordings are "
                f"{', '.join(RECORDINGS)}"
            )
        return self


#: Drake's schemes without an error estimate: they take fixed max_step_size steps.
FIXED_STEP_SCHEMES = ("explicit_euler", "runge_kutta2", "semi_explicit_euler")
#: Drake's schemes that need a MultibodyPlant named "plant" (this diagram has none).
_MULTIBODY_SCHEMES = ("cenic",)


def integration_schemes() -> list[str]:
    """Drake's integration schemes that can fly this diagram."""
    return [s for s in GetIntegrationSchemes() if s not in _MULTIBODY_SCHEMES]


def default_simulator_config() -> SimulatorConfig:
    """RK3 with error control at accuracy 1e-4, max step 50 ms.

    On the paper forest this gave the same metrics as accuracy 1e-6 / 10 ms
    (to 1e-6 m) at 2.5 times the speed; docs/benchmarks.md's integrator table
    has the measurements.
    """
    return SimulatorConfig(
        integration_scheme="runge_kutta3", accuracy=1e-4, max_step_size=0.05, use_error_control=True
    )


@dataclass
class Scenario:
    """A flight: the world, start/goal, reference yaw, planner, trajectory and vehicle."""

    world: World = field(default_factory=World)  # map bounds and obstacles [m]
    forest: ForestConfig = field(default_factory=ForestConfig)  # world as given, or seeded random
    start: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, start position
    goal: list[float] = field(default_factory=lambda: [25.0, 18.0, 10.0])  # m, goal position
    yaw: float = 0.0  # rad, constant yaw reference for the whole flight
    planner: PlannerConfig = field(default_factory=PlannerConfig)  # grid Dijkstra settings
    gcs: GcsConfig = field(default_factory=GcsConfig)  # planner.kind: gcs settings
    # planner.kind: online: the lidar that maps the forest in flight
    sensor: RangeSensorConfig = field(default_factory=RangeSensorConfig)
    # planner.kind: online: the receding-horizon replanner on the lidar's map
    online: OnlinePlannerConfig = field(default_factory=OnlinePlannerConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)  # kind and limits
    min_snap: MinSnapSettings = field(default_factory=MinSnapSettings)  # trajectory.kind: min_snap
    # OS4 by default; ``vehicle: NAME`` is an identified airframe (quad_drake.airframes)
    vehicle: QuadrotorParams = field(default_factory=QuadrotorParams)
    controller: BacksteppingGains = field(default_factory=BacksteppingGains)  # gains, switches
    # Which controller flies: "backstepping" (the paper's, with ``controller``'s
    # gains), "lqr" or "geometric" (peers with the same ports).
    controller_kind: str = "backstepping"
    lqr: LqrConfig = field(default_factory=LqrConfig)  # LQR weights (controller_kind: lqr)
    geometric: GeometricConfig = field(default_factory=GeometricConfig)  # SO(3) gains
    plant_model: str = "newton_euler"  # plant equations: "newton_euler" or "paper"
    hold_time: float = 5.0  # s, hover at the goal after the trajectory ends
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)  # constant
    simulator: SimulatorConfig = field(default_factory=default_simulator_config)  # Drake
    output: OutputConfig = field(default_factory=OutputConfig)  # logging and replay
    wind: WindConfig = field(default_factory=WindConfig)  # mean wind + Dryden gusts, drag
    push: PushConfig = field(default_factory=PushConfig)  # a force pulse [N s]
    sensor_noise: SensorNoiseConfig = field(default_factory=SensorNoiseConfig)  # controller input
    model_error: ModelErrorConfig = field(default_factory=ModelErrorConfig)  # plant / model factors
    motor: MotorConfig = field(default_factory=MotorConfig)  # rotor-speed lag [s]
    aero: AeroConfig = field(default_factory=AeroConfig)  # vehicle.aero's aerodynamics on/off
    imu: ImuConfig = field(default_factory=ImuConfig)  # an accelerometer + gyroscope, logged
    mocap: MocapConfig = field(default_factory=MocapConfig)  # a pose source, logged
    # The error-state EKF on the IMU and mocap; the controller flies on its estimate.
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    # "fused" (plant and controller in one compiled LeafSystem, quad_drake.fused),
    # "modular" (the systems of Fig. 1; the same laws, quad_drake.laws) or "batched"
    # (a campaign's missions integrated together; one mission alone flies as fused).
    backend: str = "fused"

    def validate(self) -> "Scenario":
        """Raises ConfigError naming the first invalid field; returns self.

        Checks every sub-config, that start and goal are 3 finite coordinates
        inside world.bounds and that they differ, and that the run's work stays
        within quad_drake.limits (_check_bounded_work). Whether they are clear of
        the inflated obstacles is checked by plan_path (it needs the margin).
        """
        check_types(self)  # a scenario built or changed in code: the loader's type checks
        self.world.validate(name="world")
        self.forest.validate(name="forest")
        self.planner.validate(name="planner")
        self.gcs.validate(name="gcs")
        self.trajectory.validate(name="trajectory")
        self.min_snap.validate(name="min_snap")
        if self.planner.kind == "gcs" and self.trajectory.kind != "quintic":
            raise ConfigError(
                f"trajectory.kind = {self.trajectory.kind!r} cannot be combined "
                f"with planner.kind = 'gcs': GCS plans the trajectory itself"
            )
        self.sensor.validate(name="sensor")
        self.online.validate(name="online")
        if self.planner.kind == "online" and self.trajectory.kind != "quintic":
            raise ConfigError(
                f"trajectory.kind = {self.trajectory.kind!r} cannot be combined "
                f"with planner.kind = 'online': the online planner makes its own "
                f"trajectories (at trajectory.average_speed and "
                f"max_acceleration)"
            )
        try:
            self.vehicle.validate()
        except ConfigError as e:
            raise ConfigError(f"vehicle: {e}") from None
        try:
            self.controller.validate()
        except ConfigError as e:
            raise ConfigError(f"controller: {e}") from None
        if self.plant_model not in PLANT_MODELS:
            raise ConfigError(
                f"plant_model = {self.plant_model!r}: valid models are {', '.join(PLANT_MODELS)}"
            )
        check_nonnegative("scenario", "hold_time", self.hold_time)
        self.disturbance.validate()
        self.wind.validate()
        self.push.validate()
        self.sensor_noise.validate()
        self.model_error.apply(self.vehicle)
        self.motor.validate()
        self.aero.validate(self.vehicle)
        self.imu.validate()
        self.mocap.validate()
        self.estimator.validate()
        self.estimator.check_inputs(
            self.imu.enabled, self.mocap.enabled, self.sensor_noise.is_active
        )
        if self.backend not in BACKENDS:
            raise ConfigError(
                f"backend = {self.backend!r}: valid backends are {', '.join(BACKENDS)}"
            )
        self.lqr.validate(name="lqr")
        self.geometric.validate(name="geometric")
        self.controller_choice.validate()

        self.output.validate()
        sim = self.simulator
        if sim.integration_scheme not in integration_schemes():
            raise ConfigError(
                f"simulator.integration_scheme = {sim.integration_scheme!r}: "
                f"valid schemes are {', '.join(integration_schemes())}"
            )
        check_positive("simulator", "accuracy", sim.accuracy)
        if not 1e-12 <= sim.accuracy <= 1.0:
            raise ConfigError(
                f"simulator.accuracy = {sim.accuracy!r}: must be in "
                "[1e-12, 1] (relative error per step)"
            )
        check_positive("simulator", "max_step_size", sim.max_step_size)
        self._check_reference_feasible()
        check_finite("scenario", "yaw", self.yaw)
        for name in ("start", "goal"):
            p = getattr(self, name)
            if len(p) != 3:
                raise ConfigError(f"{name} = {p!r}: must have 3 entries (x, y, z) in m")
            for i, v in enumerate(p):
                if not math.isfinite(v):
                    raise ConfigError(f"{name}[{i}] = {v!r}: must be a finite number (m)")
            if not self.world.bounds.contains(p):
                raise ConfigError(
                    f"{name} {list(p)} is outside world.bounds "
                    f"(min {list(self.world.bounds.min)}, max {list(self.world.bounds.max)})"
                )
        if math.dist(self.start, self.goal) < 1e-9:
            raise ConfigError(f"goal {list(self.goal)} coincides with start {list(self.start)}")
        self._check_bounded_work()
        return self

    def resolved(self) -> "ResolvedScenario":
        """The concrete scenario that flies: validated, with ``forest`` applied to ``world``.

        With ``forest.kind == "random"`` the world is generated
        (quad_drake.planning.random_forest.scenario_forest: ``world.bounds``
        kept, trees and boxes drawn from ``forest.seed``); otherwise it is
        ``world`` as given. The other blocks are shared with this scenario,
        which is not changed. Raises ConfigError naming the first invalid
        field, or saying how much of the forest fits.
        """
        self.validate()
        blocks = {f.name: getattr(self, f.name) for f in dataclasses.fields(Scenario)}
        if self.forest.kind == "random":
            blocks["world"] = scenario_forest(self)
        return ResolvedScenario(**blocks)

    @property
    def error_controlled(self) -> bool:
        """Whether the integrator adapts its steps to simulator.accuracy (else: fixed steps)."""
        return (
            self.simulator.use_error_control
            and self.simulator.integration_scheme not in FIXED_STEP_SCHEMES
        )

    @property
    def simulated_vehicle(self) -> QuadrotorParams:
        """The vehicle the plant flies: ``vehicle`` with model_error's factors, and its
        aerodynamic coefficients only when aero.enabled (the controller keeps ``vehicle``)."""
        plant = self.model_error.apply(self.vehicle) if self.model_error.is_active else self.vehicle
        return plant if self.aero.enabled else plant.without_aero()

    @property
    def controller_choice(self) -> ControllerChoice:
        """The controller that flies (kind and its settings)."""
        return ControllerChoice(
            kind=self.controller_kind, gains=self.controller, lqr=self.lqr, geometric=self.geometric
        )

    def _check_reference_feasible(self) -> None:
        """The reference's peak acceleration limit must be flyable within the solver's limits.

        The limit is trajectory.max_acceleration (quintics, min-snap and, by
        default, GCS) or gcs.max_acceleration when GCS plans with its own.

        A reference acceleration a with |a| <= a_max needs, in the worst
        direction: a tilt of asin(a_max / g) (<= tilt_limit), a vertical
        specific thrust of g - a_max (>= min_vertical_acceleration) and a
        thrust of m (g + a_max) (<= the rotors' maximum).
        """
        g, v, c = self.vehicle.gravity, self.vehicle, self.controller
        bound = min(
            g * math.sin(c.tilt_limit), g - c.min_vertical_acceleration, v.max_thrust() / v.mass - g
        )
        # GCS plans with its own limit when it has one.
        name, limit = (
            ("gcs.max_acceleration", self.gcs.max_acceleration)
            if (self.planner.kind == "gcs" and self.gcs.max_acceleration is not None)
            else ("trajectory.max_acceleration", self.trajectory.max_acceleration)
        )
        if limit > bound:
            raise ConfigError(
                f"{name} = {limit!r} m/s^2 "
                f"cannot be flown: at most {bound:.4g} m/s^2 keeps the reference within "
                f"controller.tilt_limit_deg ({c.tilt_limit_deg:g} deg), "
                f"controller.min_vertical_acceleration ({c.min_vertical_acceleration:g} "
                f"m/s^2, of vehicle.gravity {g:g}) and the rotors' maximum thrust "
                f"(vehicle.max_rotor_speed {v.max_rotor_speed:g} rad/s)"
            )

    def _check_online_work(self) -> None:
        """planner.kind online: the map's cells, its inflation balls and the flight's
        longest duration stay within quad_drake.limits."""
        from quad_drake.planning.occupancy import MAX_BALL_CELLS
        from quad_drake.planning.online import map_inflation

        online = self.online
        check_grid_size(self.world, online.map_resolution, field="online.map_resolution")
        inflation = map_inflation(
            self.vehicle.vehicle_radius + self.planner.safety_margin, online.map_resolution
        )
        for what, radius in (
            ("the map's inflation", inflation),
            ("the guide's clearance", inflation + online.guide_clearance),
        ):
            cells = 4.19 * (radius / online.map_resolution + 1) ** 3  # a ball's cells, at most
            if cells > MAX_BALL_CELLS:
                raise ConfigError(
                    f"online.map_resolution = {online.map_resolution!r} m: {what} "
                    f"({radius:.4g} m) spans up to {cells:.3g} cells (> {MAX_BALL_CELLS}): use "
                    f"a coarser map resolution"
                    + (" or a smaller online.guide_clearance" if "guide" in what else "")
                )
        if online.timeout + self.hold_time > MAX_FLIGHT_DURATION_S:
            raise ConfigError(
                f"online.timeout = {online.timeout!r} s: with hold_time = {self.hold_time!r} s "
                f"the flight may last more than {MAX_FLIGHT_DURATION_S:g} s"
            )
        samples = (online.timeout + self.hold_time) / self.output.log_period
        if samples > MAX_LOG_SAMPLES:
            raise ConfigError(
                f"output.log_period = {self.output.log_period!r} s: an online flight of up to "
                f"online.timeout = {online.timeout!r} s + hold_time = {self.hold_time!r} s "
                f"would log {samples:.3g} samples, above the limit of {MAX_LOG_SAMPLES:.0e}"
            )

    def _check_bounded_work(self) -> None:
        """The run's unavoidable work must stay within quad_drake.limits (before any of it).

        Checks the grid's cell count (the grid planner, and GCS's seed path),
        the random forest's obstacle count (a listed world's is checked by
        World.validate), and lower bounds of the flight's duration (the
        fastest rest-to-rest reference from start to goal within the speed and
        acceleration limits, plus hold_time), of a min-snap clearance check's
        samples and of the logged samples.
        """
        check_grid_size(self.world, self.planner.resolution)
        if self.forest.kind == "random":
            self.forest.check_obstacle_count(self.world.bounds)
        traj, gcs = self.trajectory, self.planner.kind == "gcs"
        accel = (
            ("gcs.max_acceleration", self.gcs.max_acceleration, "m/s^2")
            if (gcs and self.gcs.max_acceleration is not None)
            else ("trajectory.max_acceleration", traj.max_acceleration, "m/s^2")
        )
        speed = (
            ("gcs.max_speed", self.gcs.max_speed, "m/s")
            if (gcs and self.gcs.max_speed is not None)
            else ("trajectory.average_speed", traj.average_speed, "m/s")
        )
        # Quintics average at most average_speed; min-snap peaks at 15/8 of it.
        peak = speed[1] * (PEAK_SPEED_FACTOR if traj.kind == "min_snap" and not gcs else 1.0)
        distance = math.dist(self.start, self.goal)
        shortest = min_reference_duration(distance, peak, accel[1])
        blamed = accel if shortest > distance / peak else speed
        if self.hold_time > MAX_FLIGHT_DURATION_S:
            blamed = ("hold_time", self.hold_time, "s")
        check_reference_duration(
            shortest + self.hold_time,
            cause=f"{blamed[0]} = {blamed[1]!r} {blamed[2]}",
            what=(
                f"the fastest rest-to-rest reference over the {distance:.4g} m from start "
                f"to goal, with hold_time = {self.hold_time!r} s,"
            ),
        )
        if traj.kind == "min_snap" and not gcs:
            check_clearance_samples(
                shortest / self.min_snap.clearance_period,
                period=self.min_snap.clearance_period,
                duration=shortest,
            )
        if self.planner.kind == "online":
            self._check_online_work()
        samples = (shortest + self.hold_time) / self.output.log_period
        if samples > MAX_LOG_SAMPLES:
            raise ConfigError(
                f"output.log_period = {self.output.log_period!r} s: the run would log at least "
                f"{samples:.3g} samples ({shortest:.4g} s of flight + hold_time = "
                f"{self.hold_time!r} s), above the limit of {MAX_LOG_SAMPLES:.0e}"
            )


class ResolvedScenario(Scenario):
    """A Scenario made concrete by Scenario.resolved(): valid, its world the one that flies.

    Planning, the mission diagram and the metrics read it as it is, and its
    resolved() is itself: the forest is generated once, whatever reads it
    after. Its YAML (yaml_dump_typed) is the scenario's with the world's
    trees and boxes listed; loaded again it is a Scenario that resolves to
    the same world. A field changed after resolving is not checked again,
    and the forest is not drawn again: change the Scenario and resolve that.
    """

    def resolved(self) -> "ResolvedScenario":
        """This scenario: it is resolved already."""
        return self


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Loads and validates a scenario YAML; errors name the file and the field.

    The file must give ``world`` (an empty or world-less file is an error,
    not an empty map); every other field has a default.
    """
    return load_validated(Scenario, path, required=("world",))


def bundled_scenario_names() -> list[str]:
    """Names of the scenarios shipped in quad_drake/scenarios (without .yaml)."""
    return sorted(p.stem for p in _SCENARIO_DIR.glob("*.yaml"))


def bundled_scenario_path(name: str = "paper_forest") -> Path:
    """Path of a bundled scenario, e.g. ``bundled_scenario_path("paper_forest")``."""
    path = _SCENARIO_DIR / f"{name}.yaml"
    if not path.is_file():
        raise FileNotFoundError(
            f"no bundled scenario {name!r} (have: {', '.join(bundled_scenario_names()) or 'none'})"
        )
    return path
