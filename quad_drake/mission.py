"""The mission: plan offline, build the diagram of Fig. 1, fly it, measure, write outputs.

This is the only module that reads a Scenario and wires the whole diagram:
planning (grid or GCS) -> trajectory (quintic, min-snap or GCS's own) ->
TrajectorySource -> controller (integral backstepping or a peer) -> plant,
with loggers and, on request, SceneGraph + Meshcat.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from quad_drake import provenance
from quad_drake.atomic import atomic_path, output_folder, write_text_atomic
from quad_drake.config import ConfigError
from quad_drake.disturbances import Disturbances, wind
from quad_drake.laws import bind
from quad_drake.laws.rotation import kinematics_from_euler
from quad_drake.limits import MAX_LOG_SAMPLES
from quad_drake.planning import NoPathError, plan_path
from quad_drake.planning.random_forest import describe_forest
from quad_drake.planning.world import CLEARANCE_DEFINITION, clearance_beyond_radius
from quad_drake.progress import Step
from quad_drake.scenario import ResolvedScenario, Scenario
from quad_drake.sensors import Sensors
from quad_drake.simulation import (
    SimulationDiverged,
    SimulationError,
    TrackingLogs,
    TrackingLoop,
    add_tracking_loop,
    sample_times,
    simulate,
    with_hold,
)
from quad_drake.trajectory import QuinticTrajectory, plan_quintic_trajectory

if TYPE_CHECKING:
    from pydrake.geometry import MeshcatVisualizer

    from quad_drake.planning.gcs import GcsPlan
    from quad_drake.planning.online import OccupancyMapper, OnlineFlight, RecedingHorizonPlanner
    from quad_drake.planning.planner import PlanResult
    from quad_drake.sensors.range import RangeSensor
    from quad_drake.trajectory.continuation import PlannedTrajectorySource
    from quad_drake.trajectory.min_snap import MinSnapTrajectory

    # What plan_mission returns: a GcsPlan is its own trajectory. Every
    # trajectory has position, breaks, waypoints, total_duration and to_dict().
    Planned = PlanResult | GcsPlan
    PlannedTrajectory = QuinticTrajectory | MinSnapTrajectory | GcsPlan
    # What a mission flew: an online flight's plan and trajectory are the OnlineFlight
    # read from its planner after it.
    Plan = Planned | OnlineFlight
    Trajectory = PlannedTrajectory | OnlineFlight

__all__ = [
    "MissionDiagram",
    "FlightResult",
    "plan_mission",
    "build_mission_diagram",
    "fly",
    "compute_metrics",
    "reference_length",
    "format_error_length",
    "write_outputs",
    "write_mission_graphs",
    "summary_table",
    "SimulationDiverged",
    "SimulationError",
]


#: Period [s] of the samples the metrics are computed from, whatever the
#: scenario's output.log_period (flights recorded at their steps; see compute_metrics).
METRICS_PERIOD = 0.01

#: How much larger than true size the replay draws the vehicle (illustration only).
REPLAY_VEHICLE_SCALE = 3.0


@dataclass
class MissionDiagram:
    """The built mission diagram and handles to its parts."""

    diagram: object  # pydrake Diagram named "quad_drake_mission"
    loop: TrackingLoop  # plant, controller, trajectory source, loggers
    # planner.kind online: the known-map flight the online one is measured against
    # (plan_mission; None when that map has no path).
    plan: Plan | None
    trajectory: Trajectory | None
    reference: PiecewisePolynomial | None  # the trajectory followed by the hover hold
    duration: float  # s, simulated time: flight time + scenario.hold_time
    scene_graph: object = None
    visualizer: MeshcatVisualizer | None = None
    meshcat: object = None
    online: OnlineSystems | None = None  # planner.kind online: sensor, mapper, planner


@dataclass
class OnlineSystems:
    """The systems of online planning (planner.kind: online), named in the diagram."""

    sensor: RangeSensor  # fed by the plant's kinematics
    mapper: OccupancyMapper
    planner: RecedingHorizonPlanner
    source: PlannedTrajectorySource


@dataclass
class FlightResult:
    """What fly() returns: the plan, the logs and the metrics of one run."""

    scenario: ResolvedScenario  # what flew: its world holds the generated forest
    plan: Plan
    trajectory: Trajectory
    logs: TrackingLogs
    metrics: dict
    stats: dict = field(default_factory=dict)  # wall_time [s], steps, realtime_ratio
    mission: MissionDiagram | None = None

    @property
    def time(self) -> np.ndarray:
        """Sample times [s], (N,)."""
        return self.logs.time

    @property
    def states(self) -> np.ndarray:
        """Plant states, (12, N)."""
        return self.logs.state

    @property
    def references(self) -> np.ndarray:
        """Desired position [m], velocity [m/s], acceleration [m/s^2], (9, N)."""
        return self.logs.reference

    @property
    def inputs(self) -> np.ndarray:
        """Commanded rotor speeds [rad/s], (4, N); logs.thrust_and_torques has U1..U4."""
        return self.logs.rotor_speeds


def plan_mission(scenario: Scenario) -> tuple[Planned | None, PlannedTrajectory | None]:
    """Offline part: the path and the trajectory the trajectory source plays.

    planner.kind grid: the Dijkstra path and its condensed waypoints
    (PlanResult), then trajectory.kind's quintics (QuinticTrajectory) or
    minimum snap (MinSnapTrajectory). planner.kind gcs: the GcsPlan, which is
    its own trajectory (returned twice). planner.kind online: the grid plan on
    the whole map, (None, None) when that map has no path.

    A Scenario is resolved first (Scenario.resolved(): validated, a random
    forest generated); a ResolvedScenario is planned as it is. When a random
    forest has no path the NoPathError names its seed and obstacle counts.
    """
    scenario = scenario.resolved()
    if scenario.planner.kind == "online":
        return _known_map_plan(scenario)
    if scenario.planner.kind == "gcs":
        from quad_drake.planning.gcs import plan_gcs

        plan = plan_gcs(scenario, config=scenario.gcs)
        return plan, plan
    try:
        plan = plan_path(scenario)
    except NoPathError as e:
        if scenario.forest.kind != "random":
            raise
        raise NoPathError(f"{describe_forest(scenario)} has no path: {e}") from None
    settings = scenario.trajectory
    traj: PlannedTrajectory
    if settings.kind == "min_snap":
        from quad_drake.trajectory.min_snap import plan_min_snap_trajectory

        traj = plan_min_snap_trajectory(
            plan,
            scenario.world,
            average_speed=settings.average_speed,
            max_acceleration=settings.max_acceleration,
            **vars(scenario.min_snap),
        )
    else:
        traj = plan_quintic_trajectory(
            plan.waypoints,
            average_speed=settings.average_speed,
            max_acceleration=settings.max_acceleration,
            speed_reduction=settings.speed_reduction,
        )
    return plan, traj


def _known_map_plan(
    scenario: ResolvedScenario,
) -> tuple[Planned | None, PlannedTrajectory | None]:
    """planner.kind online: the grid planner's plan and quintics on the whole map, the
    flight the online one is measured against; (None, None) when that map has no path."""
    known = dataclasses.replace(
        scenario, planner=dataclasses.replace(scenario.planner, kind="grid")
    )
    try:
        return plan_mission(known)
    except NoPathError:
        return None, None


def _add_online_systems(builder: DiagramBuilder, scenario: ResolvedScenario) -> OnlineSystems:
    """The lidar, the mapper, the receding-horizon planner and the trajectory source it
    feeds (add_tracking_loop adds the source; the plant feeds the sensor)."""
    from quad_drake.planning.online import OccupancyMapper, RecedingHorizonPlanner, map_inflation
    from quad_drake.sensors.range import RangeSensor
    from quad_drake.trajectory.continuation import PlannedTrajectorySource

    online, sensor_config = scenario.online, scenario.sensor
    inflation = map_inflation(
        scenario.vehicle.vehicle_radius + scenario.planner.safety_margin, online.map_resolution
    )
    _check_online_start(scenario, inflation)
    sensor = builder.AddNamedSystem("range_sensor", RangeSensor(sensor_config, scenario.world))
    mapper = builder.AddNamedSystem(
        "occupancy_mapper",
        OccupancyMapper(
            scenario.world.bounds,
            online.map_resolution,
            inflation,
            sensor.num_rays,
            1.0 / sensor_config.rate,
            scenario.start,
            min_obstacle_size=online.min_obstacle_size,
            guide_clearance=online.guide_clearance,
        ),
    )
    planner = builder.AddNamedSystem(
        "online_planner",
        RecedingHorizonPlanner(
            online,
            scenario.start,
            scenario.goal,
            average_speed=scenario.trajectory.average_speed,
            max_acceleration=scenario.trajectory.max_acceleration,
            horizon=online.horizon or sensor_config.max_range,
        ),
    )
    source = PlannedTrajectorySource(scenario.start)
    source.duration = online.timeout
    builder.Connect(sensor.scan_output_port, mapper.scan_input_port)
    builder.Connect(mapper.map_output_port, planner.map_input_port)
    return OnlineSystems(sensor=sensor, mapper=mapper, planner=planner, source=source)


def _check_online_start(scenario: ResolvedScenario, inflation: float) -> None:
    """The map starts with the inflation ball round the start known free: the start must
    keep that ball (and its cells, half a diagonal more) clear of every obstacle."""
    needed = inflation + 0.5 * math.sqrt(3.0) * scenario.online.map_resolution
    obstacle, d = scenario.world.nearest_obstacle(scenario.start)
    if d < needed:
        raise ConfigError(
            f"start {list(scenario.start)} is {d:.4g} m from obstacle {obstacle}: "
            f"planner.kind online needs {needed:.4g} m (the map's inflation "
            f"{inflation:.4g} m + half a cell's diagonal at online.map_resolution = "
            f"{scenario.online.map_resolution!r} m), the take-off ball it assumes clear"
        )


def build_mission_diagram(
    scenario: Scenario,
    *,
    plan: Plan | None = None,
    trajectory: Trajectory | None = None,
    meshcat=None,
) -> MissionDiagram:
    """Wires the mission diagram of Fig. 1 for ``scenario``.

    plan, trajectory: reuse an existing plan (default: plan_mission(scenario)).
    meshcat: a pydrake Meshcat; when given, a SceneGraph with the forest and
        the vehicle (primitives only) and a MeshcatVisualizer are added.
    A Scenario is resolved first, as in fly().
    """
    scenario = scenario.resolved()
    builder = DiagramBuilder()
    online = None
    if scenario.planner.kind == "online":
        # The known-map plan is flown by nobody: the metrics compare against it.
        if plan is None:
            plan, trajectory = plan_mission(scenario)
        online = _add_online_systems(builder, scenario)
        reference = None
        duration = scenario.online.timeout + scenario.hold_time
    else:
        if plan is None or trajectory is None:
            plan, trajectory = plan_mission(scenario)
            assert trajectory is not None  # only an online plan_mission has none
        reference = with_hold(trajectory.position, scenario.hold_time)
        duration = reference.end_time()
    disturbance = scenario.disturbance.as_vector()
    loop = add_tracking_loop(
        builder,
        trajectory=reference,
        reference_source=online and online.source,
        yaw=scenario.yaw,
        params=scenario.vehicle,
        gains=scenario.controller,
        model=scenario.plant_model,
        plant_params=scenario.simulated_vehicle,
        aero=scenario.aero.enabled,
        sensors=Sensors(imu=scenario.imu, mocap=scenario.mocap),
        estimator=scenario.estimator,
        disturbance=disturbance if np.any(disturbance) else None,
        disturbances=Disturbances(
            wind=scenario.wind,
            push=scenario.push,
            sensor_noise=scenario.sensor_noise,
            motor=scenario.motor,
        ),
        log_period=scenario.output.log_period,
        backend=scenario.backend,
        # The step recorder replays vector state only: the map and the planner's
        # trajectories are abstract state, so an online flight logs periodically.
        recording="periodic" if online else scenario.output.recording,
        controller=(
            None
            if scenario.controller_choice.is_backstepping
            else scenario.controller_choice.build(scenario.vehicle)
        ),
    )
    scene_graph = visualizer = None
    if meshcat is not None:
        from pydrake.geometry import SceneGraph

        from quad_drake.visualization.replay import (
            add_forest_and_vehicle_geometry,
            add_meshcat_visualizer,
            set_camera_to_bounds,
        )

        scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
        # Drawn 3x true size: at 1x the vehicle is ~15 px in a whole-forest view.
        # The start and goal spheres are as large as the drawn vehicle, which
        # hovers inside the (translucent) goal sphere at the end.
        add_forest_and_vehicle_geometry(
            builder,
            scene_graph,
            world=scenario.world,
            params=scenario.vehicle,
            state_port=loop.plant.state_output_port,
            start=scenario.start,
            goal=scenario.goal,
            vehicle_scale=REPLAY_VEHICLE_SCALE,
            marker_radius=REPLAY_VEHICLE_SCALE * scenario.vehicle.vehicle_radius,
        )
        visualizer = add_meshcat_visualizer(
            builder, scene_graph, meshcat, publish_period=scenario.output.replay_period
        )
        set_camera_to_bounds(meshcat, scenario.world)
    if online is not None:
        builder.Connect(loop.plant.kinematics_output_port, online.sensor.kinematics_input_port)
        builder.Connect(online.planner.trajectory_output_port, online.source.trajectory_input_port)
    diagram = builder.Build()
    diagram.set_name("quad_drake_mission")
    return MissionDiagram(
        diagram=diagram,
        loop=loop,
        plan=plan,
        trajectory=trajectory,
        reference=reference,
        duration=duration,
        scene_graph=scene_graph,
        visualizer=visualizer,
        meshcat=meshcat,
        online=online,
    )


def _initial_state(scenario: Scenario) -> np.ndarray:
    x0 = np.zeros(12)
    x0[:3] = scenario.start
    x0[5] = scenario.yaw
    return x0


def fly(
    scenario: Scenario,
    *,
    meshcat=None,
    progress=None,
    plan: Plan | None = None,
    trajectory: Trajectory | None = None,
    sources: provenance.Sources | None = None,
) -> FlightResult:
    """Plans, builds and simulates the mission; returns logs and metrics.

    plan, trajectory: an earlier plan_mission(scenario) result to fly again
    (e.g. under another disturbance: none of them changes the plan).
    sources: where the scenario and the gains came from, for the metrics'
    ``provenance`` (quad_drake.provenance.flight_provenance).

    The vehicle starts at rest at scenario.start, level, with the reference
    yaw; with scenario.motor the rotors start at the plant's hover speed (the
    motor's default state), and with scenario.push the integrator stops at
    the pulse's edges. Simulation uses scenario.simulator (a Drake
    SimulatorConfig; default RK3 with error control). With ``meshcat``, the
    flight is recorded for a replay (see write_outputs). A diverging run
    (non-finite state, pitch at the Euler singularity, or the vehicle more
    than 5 m outside the map) raises SimulationDiverged naming the time and
    the reason, with the logs recorded so far. A Scenario is resolved first
    (Scenario.resolved(): validated, a random forest generated) and every
    step reads that ResolvedScenario, which the result keeps; pass one to
    fly its world again without generating it. A forest without a path
    raises NoPathError (a ValueError) before anything is built.
    """
    scenario = scenario.resolved()
    mission = build_mission_diagram(scenario, meshcat=meshcat, plan=plan, trajectory=trajectory)
    samples = mission.duration / scenario.output.log_period
    if samples > MAX_LOG_SAMPLES:
        # An online flight lasts up to online.timeout: its known-map trajectory (None
        # when that map has no path) is not what flies.
        known = mission.trajectory
        flight = (
            f"online.timeout = {scenario.online.timeout!r} s"
            if mission.online is not None or known is None
            else f"{known.total_duration:.4g} s of flight (trajectory.average_speed = "
            f"{scenario.trajectory.average_speed!r} m/s)"
        )
        raise ConfigError(
            f"the run would log {samples:.3g} samples (> {MAX_LOG_SAMPLES:.0e}): "
            f"{flight} + hold_time = {scenario.hold_time!r} s "
            f"at output.log_period = {scenario.output.log_period!r} s"
        )
    if mission.visualizer is not None:
        mission.visualizer.StartRecording()
    # Leaving the map by more than this counts as divergence.
    slack = 5.0  # m
    bounds = (
        np.asarray(scenario.world.bounds.min) - slack,
        np.asarray(scenario.world.bounds.max) + slack,
    )
    finished = (
        None
        if mission.online is None
        else _arrived_and_held(mission.online.planner, scenario.hold_time)
    )
    logs, stats = simulate(
        mission.diagram,
        mission.loop,
        duration=mission.duration,
        config=scenario.simulator,
        initial_state=_initial_state(scenario),
        progress=progress,
        bounds=bounds,
        breakpoints=mission.loop.breakpoints,
        finished=finished,
    )
    if mission.online is not None:
        plan = trajectory = _online_flight(mission, logs, stats)
    else:
        plan, trajectory = mission.plan, mission.trajectory
        # build_mission_diagram plans every offline mission (plan_mission raises otherwise).
        assert plan is not None and trajectory is not None
    metrics = compute_metrics(scenario, plan, trajectory, logs, stats)
    metrics["provenance"] = provenance.flight_provenance(scenario, sources)
    return FlightResult(
        scenario=scenario,
        plan=plan,
        trajectory=trajectory,
        logs=logs,
        metrics=metrics,
        stats=stats,
        mission=mission,
    )


def _arrived_and_held(planner, hold_time: float):
    """simulate()'s ``finished`` for an online mission: the planner found its trajectory
    in effect ends at the goal, and the vehicle has held there for hold_time [s]."""

    def finished(root_context) -> bool:
        state = planner.planner_state(planner.GetMyContextFromRoot(root_context))
        return (
            bool(state.replans)
            and state.replans[-1].outcome == "arrived"
            and root_context.get_time() >= state.active.end_time + hold_time
        )

    return finished


def _online_flight(mission: MissionDiagram, logs: TrackingLogs, stats: dict) -> OnlineFlight:
    """The OnlineFlight read from the planner and the mapper at the flight's end."""
    from quad_drake.planning.online import OnlineFlight, executed_reference

    assert mission.online is not None  # fly() asks only for an online mission's
    context = stats["context"]
    planner, mapper = mission.online.planner, mission.online.mapper
    state = planner.planner_state(planner.GetMyContextFromRoot(context))
    occupancy = mapper.occupancy(mapper.GetMyContextFromRoot(context))
    end = float(logs.time[-1])
    arrived = bool(state.replans) and state.replans[-1].outcome == "arrived"
    known = mission.trajectory
    return OnlineFlight(
        replans=state.replans,
        history=state.history,
        arrived=arrived,
        total_duration=state.active.end_time if arrived else end,
        position=executed_reference(state.history, end),
        known_map_flight_time_s=None if known is None else float(known.total_duration),
        scans=occupancy.scans,
        occupied_cells=int(occupancy.occupied.sum()),
        known_cells=int(occupancy.known.sum()),
        occupied_points=occupancy.occupied_points(),
    )


def _max_body_rate(logs: TrackingLogs) -> float:
    """max |Omega| [rad/s] over the logged samples (Omega = W(eta)^-1 eta_dot)."""
    view = bind(kinematics_from_euler, "numba")
    return max(float(np.linalg.norm(view(x)[15:18])) for x in np.ascontiguousarray(logs.state.T))


def _aero_force_bound(
    vehicle, air_speed: float, speed: float, rate: float, other_acceleration: float, dt: float
) -> float:
    """An upper bound on |aerodynamic force| [N] (docs/equations.md §11) between samples.

    Each hub moves through the air at |u_i| <= U = |v_air| + |v| + |Omega| l, so the
    rotor drag is at most w_max max(k_d, k_z) U, the lift k_h U^2 and the parasitic drag
    max(c_D) (|v_air| + |v|)^2. Between samples dt [s] apart |v| grows by at most A dt / 2
    (A: every force's bound, this one's included: three fixed-point passes), and |Omega|
    is taken as twice the sampled maximum plus 1 rad/s (an assumption, not a bound: the
    rates enter only through the hubs' |Omega| l, a small part of U).
    """
    a = vehicle.aero
    k_rotor = vehicle.max_rotor_speed * max(a.rotor_drag_inplane, a.rotor_drag_axial)
    c_body = max(a.drag_x, a.drag_y, a.drag_z)
    force = 0.0
    for _ in range(3):
        v = air_speed + speed + (other_acceleration + force / vehicle.mass) * dt / 2
        u = v + (2 * rate + 1.0) * vehicle.arm_length
        force = 4 * (k_rotor * u + a.translational_lift * u * u) + c_body * v * v
    return force


def compute_metrics(
    scenario: Scenario,
    plan: Plan,
    trajectory: Trajectory,
    logs: TrackingLogs,
    stats: dict | None = None,
) -> dict:
    """Tracking, safety and effort figures of a flight (lengths m, angles deg, times s).

    min_clearance_m is the clearance beyond the vehicle radius, as plan's
    (quad_drake.planning.world.CLEARANCE_DEFINITION): the distance from the
    vehicle's bounding sphere (radius arm_length + propeller_radius) to the
    nearest obstacle along the continuous flown path: the exact distance
    from every obstacle to the polyline through the logged positions, less a
    bound on how far the true path can leave that polyline between two
    samples, |a|_max dt^2 / 8 with |a|_max = (max thrust + |disturbance
    force| + |push force| + |drag|max) / m + g for the simulated vehicle
    (scenario.model_error applied); |drag|max is wind.drag_force_bound from
    the largest wind speed of the flight's gust history and the logged
    speeds. A collision is a negative clearance; with
    no obstacles the clearance is None.

    The figures come from the flight sampled every METRICS_PERIOD (10 ms),
    whatever output.log_period is: logs recorded at the integrator's steps
    (the default) are resampled when their period differs; logs from
    periodic loggers are used as they are. ``scenario`` is the one that
    flew (FlightResult.scenario); a Scenario is resolved first, as in fly().
    """
    scenario = scenario.resolved()
    if logs.sampler is not None and not np.array_equal(
        logs.time, sample_times(float(logs.time[-1]), METRICS_PERIOD)
    ):
        logs = logs.resampled(METRICS_PERIOD)
    p = logs.state[:3]
    err = logs.position_error
    dt = float(np.max(np.diff(logs.time))) if len(logs.time) > 1 else 0.0
    v = scenario.vehicle
    plant = scenario.simulated_vehicle
    # |acceleration| <= (max thrust + every force's bound) / m + g for any state.
    push = np.linalg.norm(scenario.push.force) if scenario.push.is_active else 0.0
    a_bound = (
        plant.max_thrust() + np.linalg.norm(scenario.disturbance.force) + push
    ) / plant.mass + plant.gravity
    speed = float(np.max(np.linalg.norm(logs.state[6:9], axis=0)))
    air_speed = (
        wind.max_air_speed(scenario.wind, logs.time[-1]) if scenario.wind.acts_on(plant) else 0.0
    )
    if plant.has_aero:
        a_bound += (
            _aero_force_bound(plant, air_speed, speed, _max_body_rate(logs), a_bound, dt)
            / plant.mass
        )
    elif scenario.wind.is_active:
        drag = wind.drag_force_bound(
            scenario.wind.drag_coefficient, air_speed, speed, a_bound, plant.mass, dt
        )
        a_bound += drag / plant.mass
    chord_bound = a_bound * dt**2 / 8.0
    with Step(
        f"flight clearance check ({p.shape[1]} samples, "
        f"{len(scenario.world.obstacle_names)} obstacles)"
    ):
        clearance = scenario.world.path_clearance(p.T)
    vehicle_radius = v.vehicle_radius
    min_clearance = clearance_beyond_radius(clearance.clearance, vehicle_radius)
    if min_clearance is not None:
        min_clearance -= chord_bound
        clearance_time = float(logs.time[clearance.segment_index])
    else:  # a world without obstacles
        clearance_time = None
    tilt = logs.tilt_deg
    w = logs.rotor_speeds
    limits = (scenario.vehicle.min_rotor_speed, scenario.vehicle.max_rotor_speed)
    at_limit = np.any((w <= limits[0] + 1e-9) | (w >= limits[1] - 1e-9), axis=0)
    metrics = {
        **_plan_metrics(scenario, plan, trajectory),
        "flight_time_s": trajectory.total_duration,
        "reference_length_m": reference_length(trajectory.position),
        "simulated_time_s": float(logs.time[-1]),
        "max_position_error_m": float(err.max()),
        "rms_position_error_m": float(np.sqrt(np.mean(err**2))),
        "final_position_error_m": float(np.linalg.norm(p[:, -1] - np.asarray(scenario.goal))),
        "min_clearance_m": min_clearance,
        "clearance_definition": CLEARANCE_DEFINITION,
        "min_clearance_obstacle": clearance.obstacle,
        "min_clearance_time_s": clearance_time,
        "clearance_chord_bound_m": chord_bound,
        "safety_margin_m": scenario.planner.safety_margin,
        "vehicle_radius_m": vehicle_radius,
        "collision": bool(min_clearance is not None and min_clearance < 0),
        "max_tilt_deg": float(tilt.max()),
        "rotor_speed_min_rad_s": float(w.min()),
        "rotor_speed_max_rad_s": float(w.max()),
        "saturated_fraction": float(np.mean(at_limit)),
        # Control effort: RMS over samples and rotors of the commanded speed's
        # departure from the controller model's hover speed.
        "rms_rotor_speed_deviation_rad_s": float(
            np.sqrt(np.mean((w - scenario.vehicle.hover_rotor_speed()) ** 2))
        ),
        "controller": (
            {
                "kind": "backstepping",
                "paper_faithful": scenario.controller.paper_faithful,
                "attitude_derivatives": scenario.controller.effective_attitude_derivatives,
            }
            if scenario.controller_choice.is_backstepping
            else {"kind": scenario.controller_kind}
        ),
        "integrator": scenario.simulator.integration_scheme,
        "accuracy": scenario.simulator.accuracy,
    }
    if stats:
        metrics.update(
            {
                "wall_time_s": stats["wall_time"],
                "integrator_steps": stats["steps"],
                "sim_to_wall_ratio": stats["realtime_ratio"],
            }
        )
    return metrics


def _plan_metrics(scenario: Scenario, plan, trajectory) -> dict:
    """The path's figures: the grid's raw and condensed paths, or the GCS plan's.

    planning_time_s is the path's; trajectory_time_s what the trajectory
    added (min-snap QPs; 0 for the closed-form quintics and for GCS, whose
    trajectory is its plan). trajectory_clearance_m is the checked bound of
    a min-snap or GCS trajectory's clearance beyond the vehicle radius (the
    quintics run on the checked segments; None for them).
    """
    checked = getattr(trajectory, "clearance", None)
    kind = scenario.planner.kind
    common = {
        "planner": kind,
        "trajectory": kind if kind in ("gcs", "online") else scenario.trajectory.kind,
        "waypoints": plan.waypoints.tolist(),
        "planning_time_s": plan.planning_time_s,
        # GCS's solve is part of its planning time already.
        "trajectory_time_s": (
            0.0 if trajectory is plan else float(getattr(trajectory, "solve_time_s", 0.0))
        ),
        "trajectory_clearance_m": (
            None
            if checked is None
            else clearance_beyond_radius(checked, scenario.vehicle.vehicle_radius)
        ),
    }
    if kind == "gcs":
        return {**common, "path_length_m": plan.path_length, "gcs_regions": len(plan.regions)}
    if kind == "online":
        return {**common, "path_length_m": reference_length(plan.position), **plan.to_dict()}
    return {
        **common,
        "path_length_m": plan.condensed_length,
        "raw_path_length_m": plan.raw_length,
        "condensed_path_length_m": plan.condensed_length,
        "path_reduction_percent": plan.reduction_percent,
    }


def reference_length(position: PiecewisePolynomial, *, step: float = 1e-3) -> float:
    """Arc length [m] of a position trajectory, from its velocity every ``step`` [s].

    Simpson's rule on |v| per segment (the speed is smooth inside a segment),
    with at least 8 intervals per segment.
    """
    velocity = position.derivative(1)
    total = 0.0
    breaks = position.get_segment_times()
    for t0, t1 in zip(breaks[:-1], breaks[1:]):
        n = max(8, 2 * math.ceil((t1 - t0) / (2 * step)))
        t = np.linspace(t0, t1, n + 1)
        # Evaluate inside the segment: at a break, value() takes the next one.
        t[-1] = np.nextafter(t1, t0)
        speed = np.linalg.norm(velocity.vector_values(t), axis=0)
        weights = np.ones(n + 1)
        weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
        total += (t1 - t0) / (3 * n) * float(weights @ speed)
    return total


def write_outputs(
    result: FlightResult, out_dir, *, replay: bool = True, diagram_graph: bool = True
) -> dict[str, Path]:
    """Writes metrics.json, flight.npz, the figures, replay.html and the diagram graph.

    The files form one set (quad_drake.atomic.output_folder): they are written
    into a temporary folder beside ``out_dir`` that then replaces it, with a
    manifest.json listing them, so no file of an earlier run is left beside
    them and an interrupted write leaves the earlier set as it was.
    ``out_dir`` must be absent, empty or an earlier run's folder. replay.html
    needs the flight to have been flown with a Meshcat (fly(..., meshcat=...)).
    Returns name -> path (in ``out_dir``).
    """
    final = Path(out_dir)
    with output_folder(final) as tmp:
        written = _write_outputs(result, tmp, replay=replay, diagram_graph=diagram_graph)
    return {name: final / path.relative_to(tmp) for name, path in written.items()}


def _write_outputs(
    result: FlightResult, out: Path, *, replay: bool, diagram_graph: bool
) -> dict[str, Path]:
    from quad_drake.visualization.figures import save_figure
    from quad_drake.visualization.flight_figures import FILES, flight_figures
    from quad_drake.visualization.graph import write_diagram_graph

    logs, scenario, plan = result.logs, result.scenario, result.plan
    gcs = scenario.planner.kind == "gcs"  # no grid path: the sampled trajectory stands for it
    written: dict[str, Path] = {}
    written["metrics"] = out / "metrics.json"
    write_text_atomic(
        written["metrics"], json.dumps(result.metrics, indent=2, allow_nan=False) + "\n"
    )
    written["flight"] = out / "flight.npz"
    with atomic_path(written["flight"]) as tmp:
        path_arrays = (
            {"gcs_path": cast("GcsPlan", plan).sampled_path()}
            if gcs
            else {"raw_path": cast("PlanResult | OnlineFlight", plan).raw_path}
        )
        # One dict of every array: a ** of array-valued dicts could also fill allow_pickle.
        arrays: dict[str, Any] = dict(
            time=logs.time,
            state=logs.state,
            reference=logs.reference,
            rotor_speeds=logs.rotor_speeds,
            thrust_and_torques=logs.thrust_and_torques,
            attitude_reference=logs.attitude_reference,
            waypoints=plan.waypoints,
            goal=np.asarray(scenario.goal, float),
            vehicle_radius=scenario.vehicle.vehicle_radius,
            **path_arrays,
            **_online_arrays(plan),
        )
        np.savez_compressed(tmp, **arrays)
    for name, fig in flight_figures(result).items():
        written[name] = save_figure(fig, out / FILES[name])
    mission = result.mission
    if replay and mission is not None and mission.visualizer is not None:
        from quad_drake.visualization.replay import draw_online_plan, write_replay_html

        if scenario.planner.kind == "online":
            draw_online_plan(mission.meshcat, plan)
        written["replay"] = write_replay_html(
            mission.meshcat, mission.visualizer, out / "replay.html", trail=logs.state[:3]
        )
    if diagram_graph and mission is not None:
        # The systems of Fig. 1, whatever backend flew.
        diagram = (
            mission.diagram
            if scenario.backend == "modular"
            else build_mission_diagram(
                dataclasses.replace(scenario, backend="modular"),
                plan=result.plan,
                trajectory=result.trajectory,
            ).diagram
        )
        for key, path in write_diagram_graph(diagram, out, "mission_diagram").items():
            written[f"diagram_{key}"] = path
    return written


def _online_arrays(plan) -> dict[str, np.ndarray]:
    """flight.npz's online-planning arrays: the final map's occupied cells [m], every
    replan's time and computation [s], each handed-over trajectory's rest point [m]."""
    if not hasattr(plan, "replans"):
        return {}
    return {
        "map_occupied_points": plan.occupied_points,
        "replan_times": np.array([r.time for r in plan.replans]),
        "replan_wall_times": np.array([r.wall_time for r in plan.replans]),
        "trajectory_ends": plan.waypoints,
    }


def write_mission_graphs(scenario: Scenario, out_dir) -> dict[str, Path]:
    """Renders the modular mission diagram (the paper's Fig. 1) and the controller subdiagram
    (DOT, and SVG with Graphviz).

    Files: mission_diagram.{dot,svg} and controller_diagram.{dot,svg}, written
    as one set like write_outputs'.
    """
    from quad_drake.visualization.graph import write_diagram_graph

    # The systems of Fig. 1, whatever backend the scenario flies with.
    built = build_mission_diagram(dataclasses.replace(scenario.resolved(), backend="modular"))
    final = Path(out_dir)
    with output_folder(final) as tmp:
        written = {
            f"mission_{k}": v
            for k, v in write_diagram_graph(
                built.diagram, tmp, "mission_diagram", max_depth=1
            ).items()
        }
        written.update(
            {
                f"controller_{k}": v
                for k, v in write_diagram_graph(
                    built.loop.controller, tmp, "controller_diagram", max_depth=1
                ).items()
            }
        )
    return {name: final / path.relative_to(tmp) for name, path in written.items()}


def format_error_length(meters: float, decimals: int = 3) -> str:
    """An error in cm; below 0.01 cm in µm with 3 significant digits, so it never reads 0.000."""
    if meters < 1e-4 and meters != 0:
        return f"{1e6 * meters:.3g} µm"
    return f"{100 * meters:.{decimals}f} cm"


def _online_rows(metrics: dict) -> list[tuple[str, str]]:
    times = metrics["replan_time_s"]
    known = metrics["known_map_flight_time_s"]
    return [
        (
            "online planning",
            f"{'reached the goal' if metrics['reached_goal'] else 'did NOT reach the goal'}"
            f" after {metrics['replans']} replans ("
            f"{metrics['trajectories_handed_over']} trajectories handed over)",
        ),
        (
            "replan time",
            "none"
            if times["p50"] is None
            else f"p50 {1e3 * times['p50']:.2f} ms, p99 {1e3 * times['p99']:.2f} ms, "
            f"max {1e3 * times['max']:.2f} ms",
        ),
        (
            "known-map flight",
            "no path on the known map"
            if known is None
            else f"{known:.2f} s"
            + (
                f" (online / known {metrics['flight_time_ratio']:.3f})"
                if metrics["flight_time_ratio"] is not None
                else ""
            ),
        ),
        ("flown reference", f"{metrics['path_length_m']:.2f} m"),
    ]


def summary_table(metrics: dict) -> str:
    """A plain-text table of what flew (metrics' provenance, when given) and the headline
    metrics."""
    rows = [
        *(provenance.provenance_rows(metrics["provenance"]) if "provenance" in metrics else []),
        *(
            [
                (
                    "GCS path",
                    f"{metrics['path_length_m']:.2f} m ({metrics['gcs_regions']} "
                    f"convex regions, {len(metrics['waypoints']) - 1} segments)",
                )
            ]
            if metrics.get("planner") == "gcs"
            else _online_rows(metrics)
            if metrics.get("planner") == "online"
            else [
                ("raw Dijkstra path", f"{metrics['raw_path_length_m']:.2f} m"),
                (
                    "condensed path",
                    f"{metrics['condensed_path_length_m']:.2f} m "
                    f"({metrics['path_reduction_percent']:.1f} % shorter)",
                ),
                ("waypoints", str(len(metrics["waypoints"]))),
            ]
        ),
        ("flight time", f"{metrics['flight_time_s']:.2f} s ({metrics['trajectory']})"),
        ("max position error", format_error_length(metrics["max_position_error_m"])),
        ("RMS position error", format_error_length(metrics["rms_position_error_m"])),
        ("final position error", format_error_length(metrics["final_position_error_m"], 4)),
        (
            "min clearance",
            "no obstacles"
            if metrics["min_clearance_m"] is None
            else f"{metrics['min_clearance_m']:.3f} m beyond the vehicle radius (planned margin "
            f"{metrics['safety_margin_m']:.2f} m, {metrics['min_clearance_obstacle']})",
        ),
        ("collision", "yes" if metrics["collision"] else "no"),
        ("max tilt", f"{metrics['max_tilt_deg']:.2f} deg"),
        (
            "rotor speeds",
            f"{metrics['rotor_speed_min_rad_s']:.1f}-"
            f"{metrics['rotor_speed_max_rad_s']:.1f} rad/s "
            f"(saturated {100 * metrics['saturated_fraction']:.1f} % of the time)",
        ),
    ]
    if "sim_to_wall_ratio" in metrics:
        rows.append(("simulated / wall time", f"{metrics['sim_to_wall_ratio']:.2f}"))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"  {name:<{width}}  {value}" for name, value in rows)
