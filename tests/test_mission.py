"""The mission end to end: the paper forest, outputs, metrics, the diagram."""

import json
import os
import shutil

import numpy as np
import pytest
from browser_helpers import requires_browser
from pydrake.geometry import Meshcat

from quad_drake import mission
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import SimulationDiverged

EXPECTED_FILES = [
    "metrics.json",
    "flight.npz",
    "fig3_paths_top.png",
    "fig3_paths_3d.png",
    "fig4_flight_top.png",
    "fig4_flight_3d.png",
    "fig5_position.png",
    "fig6_attitude.png",
    "tracking_error.png",
    "rotor_speeds.png",
    "replay.html",
    "mission_diagram.dot",
]


@pytest.fixture(scope="module")
def paper_flight(tmp_path_factory):
    """The default mission with a Meshcat replay, written to a temporary directory."""
    out = tmp_path_factory.mktemp("paper_forest")
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    result = mission.fly(scenario, meshcat=Meshcat())
    written = mission.write_outputs(result, out)
    return result, out, written


@pytest.mark.slow
def test_paper_forest_flies_without_collision(paper_flight):
    result, _, _ = paper_flight
    m = result.metrics
    assert not m["collision"]
    assert m["min_clearance_m"] >= result.scenario.planner.safety_margin, m["min_clearance_m"]
    # Measured 0.052 cm max and 0.0007 cm final (docs/results.md); the bounds: 2 cm / 1 cm.
    assert m["max_position_error_m"] < 0.002, m["max_position_error_m"]
    assert m["final_position_error_m"] < 1e-4, m["final_position_error_m"]
    assert m["saturated_fraction"] == 0.0
    assert m["simulated_time_s"] == pytest.approx(
        m["flight_time_s"] + result.scenario.hold_time, abs=0.02
    )


@pytest.mark.slow
def test_every_output_exists_and_is_not_empty(paper_flight):
    _, out, written = paper_flight
    names = {p.name for p in written.values()}
    for name in EXPECTED_FILES + (["mission_diagram.svg"] if shutil.which("dot") else []):
        assert name in names, name
        assert (out / name).stat().st_size > 0, name
    assert not [p for p in os.listdir(out) if p.startswith(".")], "temporary files left behind"


@pytest.mark.slow
def test_metrics_json_matches_flight_npz(paper_flight):
    """Recompute the metrics from the saved logs, independently of compute_metrics."""
    result, out, _ = paper_flight
    metrics = json.loads((out / "metrics.json").read_text())
    data = np.load(out / "flight.npz")
    p, ref = data["state"][:3], data["reference"][:3]
    err = np.sqrt(((p - ref) ** 2).sum(axis=0))
    assert metrics["max_position_error_m"] == pytest.approx(err.max(), rel=1e-12)
    assert metrics["rms_position_error_m"] == pytest.approx(np.sqrt((err**2).mean()), rel=1e-12)
    assert metrics["final_position_error_m"] == pytest.approx(
        np.linalg.norm(p[:, -1] - data["goal"]), rel=1e-9
    )
    roll, pitch = data["state"][3], data["state"][4]
    tilt = np.degrees(np.arccos(np.cos(roll) * np.cos(pitch)))
    assert metrics["max_tilt_deg"] == pytest.approx(tilt.max(), rel=1e-9)
    w = data["rotor_speeds"]
    assert metrics["rotor_speed_max_rad_s"] == pytest.approx(w.max())
    # Clearance at the samples, from the trunks (vertical cylinders) and boxes written out here:
    # the continuous-path minimum can only be lower, and by little at 10 ms sampling.
    world = result.scenario.world
    d = []
    for t in world.trees:
        radial = np.hypot(p[0] - t.x, p[1] - t.y) - t.radius
        above = p[2] - t.height
        d.append(np.where(above > 0, np.hypot(np.maximum(radial, 0), above), radial))
    for b in world.boxes:
        q = np.abs(p.T - np.asarray(b.center)) - np.asarray(b.size) / 2
        d.append(np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0))
    sampled = np.min(d) - float(data["vehicle_radius"])
    assert metrics["min_clearance_m"] <= sampled + 1e-12
    assert metrics["min_clearance_m"] > sampled - 1e-3
    assert metrics["raw_path_length_m"] == pytest.approx(
        np.linalg.norm(np.diff(data["raw_path"], axis=0), axis=1).sum(), rel=1e-9
    )


@pytest.mark.slow
def test_paper_faithful_mission_succeeds():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.controller.paper_faithful = True
    m = mission.fly(scenario).metrics
    assert not m["collision"]
    # Measured 4.09 cm max, 0.32 cm final (docs/results.md).
    assert m["max_position_error_m"] < 0.06, m["max_position_error_m"]
    assert m["final_position_error_m"] < 0.01, m["final_position_error_m"]


def test_mission_diagram_has_the_blocks_and_wires_of_fig1():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.backend = "modular"
    built = mission.build_mission_diagram(scenario)
    diagram = built.diagram
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {
        "trajectory_source",
        "controller",
        "plant",
        "yaw_reference",
        "jerk_snap_source",
    } <= names, names
    wires = {
        (dst.get_name(), dst.get_input_port(i).get_name()): (
            src.get_name(),
            src.get_output_port(j).get_name(),
        )
        for (dst, i), (src, j) in ((k, (v[0], v[1])) for k, v in diagram.connection_map().items())
    }
    assert wires[("controller", "reference")] == ("trajectory_source", "y0")
    assert wires[("controller", "state")] == ("plant", "state")
    assert wires[("plant", "rotor_speeds")] == ("controller", "rotor_speeds")
    assert wires[("controller", "yaw_reference")][0] == "yaw_reference"
    inner = {s.get_name() for s in built.loop.controller.GetSystems()}
    assert {
        "position_loop",
        "attitude_reference_solver",
        "attitude_loop",
        "rotor_mixer",
    } <= inner, inner
    dot = diagram.GetGraphvizString(max_depth=2)
    for name in ("trajectory_source", "controller", "plant", "position_loop", "rotor_mixer"):
        assert name in dot


def test_diverging_run_stops_with_a_clear_error():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    # An attitude loop 1000 times too slow cannot hold the vehicle level.
    for k in ("c1", "c2", "c3", "c4"):
        setattr(scenario.controller, k, 0.02)
    with pytest.raises(
        SimulationDiverged, match=r"diverged at t = [0-9.]+ s: the vehicle left"
    ) as info:
        mission.fly(scenario)
    logs = info.value.logs
    assert len(logs.time) > 10 and logs.time[-1] < 30
    assert np.all(np.isfinite(logs.state))


@pytest.mark.slow
@requires_browser
def test_replay_renders_in_headless_chromium(paper_flight, tmp_path):
    """The mission's replay.html opens in Chromium and shows the forest (not a blank page)."""
    from quad_drake.visualization.browser import image_is_rendered, screenshot_html

    _, out, _ = paper_flight
    png = screenshot_html(out / "replay.html", tmp_path / "replay.png")
    rendered, stats = image_is_rendered(png)
    assert rendered, stats
    # The flown-path trail (magenta, a colour nothing else in the scene has) is drawn.
    import matplotlib.image

    rgb = matplotlib.image.imread(png)[..., :3]
    magenta = (rgb[..., 0] > 0.6) & (rgb[..., 1] < 0.3) & (rgb[..., 2] > 0.4)
    assert magenta.sum() > 200, f"{magenta.sum()} trail pixels"


@pytest.mark.slow
def test_replay_has_the_trail_and_a_visible_vehicle(paper_flight):
    """The replay holds the whole flown path as a line and draws the vehicle 3x true size."""
    result, out, _ = paper_flight
    from quad_drake.visualization.replay import replay_commands

    commands = replay_commands((out / "replay.html").read_text())
    assert any(b"flown_path" in command for command in commands)
    scene_graph = result.mission.scene_graph
    inspector = scene_graph.model_inspector()
    arms = [g for g in inspector.GetAllGeometryIds() if inspector.GetName(g) == "arm_1"]
    assert len(arms) == 1
    length = inspector.GetShape(arms[0]).width()
    assert length == pytest.approx(
        mission.REPLAY_VEHICLE_SCALE * result.scenario.vehicle.arm_length
    )


@pytest.mark.slow
def test_replay_marks_the_goal(paper_flight):
    """The replay's goal sphere sits at the scenario's goal, as large as the drawn vehicle."""
    result, out, _ = paper_flight
    inspector = result.mission.scene_graph.model_inspector()
    goal = next(g for g in inspector.GetAllGeometryIds() if inspector.GetName(g) == "goal")
    np.testing.assert_allclose(
        inspector.GetPoseInFrame(goal).translation(), [25.0, 18.0, 10.0]
    )  # paper_forest.yaml's goal
    drawn_vehicle_radius = mission.REPLAY_VEHICLE_SCALE * (
        result.scenario.vehicle.arm_length + result.scenario.vehicle.propeller_radius
    )
    assert inspector.GetShape(goal).radius() == pytest.approx(drawn_vehicle_radius)
    assert result.mission.meshcat.HasPath("/drake/visualizer/goal")
    from quad_drake.visualization.replay import replay_commands

    commands = replay_commands((out / "replay.html").read_text())
    assert any(b"set_object" in c and b"/drake/visualizer/goal\xa6" in c for c in commands)


@pytest.mark.slow
def test_world_without_obstacles_gives_valid_json(tmp_path):
    path = tmp_path / "open_field.yaml"
    path.write_text(
        "world: {bounds: {min: [-1, -1, 0], max: [6, 6, 4]}}\n"
        "start: [0, 0, 0]\ngoal: [5, 4, 2]\nhold_time: 0.5\n"
    )
    result = mission.fly(load_scenario(path))
    assert result.metrics["min_clearance_m"] is None and not result.metrics["collision"]
    mission.write_outputs(result, tmp_path / "out", replay=False)

    def reject(constant):
        raise ValueError(f"metrics.json holds {constant}, which is not JSON")

    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text(), parse_constant=reject)
    assert metrics["min_clearance_m"] is None
    assert metrics["max_position_error_m"] < 0.01


def test_a_run_too_long_to_log_is_refused_before_simulating():
    scenario = load_scenario(bundled_scenario_path("paper_forest"))
    scenario.trajectory.average_speed = 1e-4  # a 30 000 s flight at 100 samples/s
    with pytest.raises(mission.ConfigError, match=r"trajectory.average_speed = 0.0001"):
        mission.fly(scenario)


def test_metrics_from_hand_made_logs():
    """compute_metrics on logs whose answers are known: a straight line through a trunk,
    rotors at their limit for a fifth of the samples, one tilted sample."""
    from quad_drake.planning import Bounds, Tree, World
    from quad_drake.scenario import Scenario
    from quad_drake.simulation import TrackingLogs

    scenario = Scenario(
        world=World(
            bounds=Bounds([0, 0, 0], [10, 6, 4]),
            trees=[Tree(x=5.0, y=3.0, radius=0.5, height=10.0)],
        ),
        start=[1.0, 1.0, 1.0],
        goal=[9.0, 5.0, 1.0],
    ).validate()
    plan, trajectory = mission.plan_mission(scenario)
    n = 101
    time = np.linspace(0.0, 10.0, n)
    state = np.zeros((12, n))
    state[:3] = np.linspace(scenario.start, scenario.goal, n).T  # through the trunk's axis
    state[3, 40] = 0.1  # one sample rolled by 0.1 rad
    reference = np.zeros((9, n))
    reference[:3] = state[:3]
    reference[0, 70] += 0.03  # 3 cm of tracking error at one sample
    hover = scenario.vehicle.hover_rotor_speed()
    rotors = np.full((4, n), hover)
    rotors[2, :20] = scenario.vehicle.max_rotor_speed
    logs = TrackingLogs(
        time=time,
        state=state,
        reference=reference,
        rotor_speeds=rotors,
        thrust_and_torques=np.zeros((4, n)),
        attitude_reference=np.zeros((3, n)),
    )
    from quad_drake.disturbances import PushConfig

    scenario.push = PushConfig(impulse=[0.6, 0.0, 0.8], time=1.0, duration=0.5)  # 2 N pulse
    scenario.disturbance.force = [0.3, 0.0, -0.4]  # 0.5 N
    m = mission.compute_metrics(
        scenario, plan, trajectory, logs, {"wall_time": 2.0, "steps": 77, "realtime_ratio": 5.0}
    )
    assert set(m) == {
        "raw_path_length_m",
        "condensed_path_length_m",
        "path_reduction_percent",
        "waypoints",
        "planning_time_s",
        "flight_time_s",
        "simulated_time_s",
        "max_position_error_m",
        "rms_position_error_m",
        "final_position_error_m",
        "min_clearance_m",
        "min_clearance_obstacle",
        "min_clearance_time_s",
        "clearance_chord_bound_m",
        "clearance_definition",
        "safety_margin_m",
        "vehicle_radius_m",
        "collision",
        "max_tilt_deg",
        "rotor_speed_min_rad_s",
        "rotor_speed_max_rad_s",
        "saturated_fraction",
        "controller",
        "integrator",
        "accuracy",
        "wall_time_s",
        "integrator_steps",
        "sim_to_wall_ratio",
        "reference_length_m",
        "rms_rotor_speed_deviation_rad_s",
        "planner",
        "trajectory",
        "path_length_m",
        "trajectory_time_s",
        "trajectory_clearance_m",
    }
    assert (m["planner"], m["trajectory"], m["trajectory_time_s"]) == ("grid", "quintic", 0.0)
    assert m["path_length_m"] == plan.condensed_length and m["trajectory_clearance_m"] is None
    assert (m["wall_time_s"], m["integrator_steps"], m["sim_to_wall_ratio"]) == (2.0, 77, 5.0)
    assert m["controller"] == {
        "kind": "backstepping",
        "paper_faithful": False,
        "attitude_derivatives": "flatness",
    }
    assert m["simulated_time_s"] == 10.0 and m["min_clearance_obstacle"] == "trees[0]"
    assert m["rms_position_error_m"] == pytest.approx(0.03 / np.sqrt(n))
    # Between samples 0.1 s apart the path leaves the polyline by at most a dt^2 / 8, with
    # a the largest acceleration any state allows: (max thrust + forces) / m + g.
    v = scenario.vehicle
    a_max = (v.max_thrust() + 0.5 + 2.0) / v.mass + v.gravity
    assert m["clearance_chord_bound_m"] == pytest.approx(a_max * 0.1**2 / 8)
    assert m["saturated_fraction"] == pytest.approx(20 / n)
    # One rotor of four at its limit for 20 of n samples, the rest at hover.
    assert m["rms_rotor_speed_deviation_rad_s"] == pytest.approx(
        (v.max_rotor_speed - hover) * np.sqrt(20 / (4 * n))
    )
    # The quintics run along the straight segments: the reference's arc length is the
    # condensed path's.
    assert m["reference_length_m"] == pytest.approx(plan.condensed_length, rel=1e-9)
    assert m["collision"] is True
    # Through the axis: 0.5 m deep, less the vehicle radius and the chord bound.
    assert m["min_clearance_m"] == pytest.approx(
        -0.5 - scenario.vehicle.vehicle_radius - m["clearance_chord_bound_m"], abs=1e-9
    )
    assert m["max_tilt_deg"] == pytest.approx(np.degrees(0.1))
    assert m["max_position_error_m"] == pytest.approx(0.03)
    assert m["final_position_error_m"] == pytest.approx(0.0, abs=1e-12)
    assert m["rotor_speed_max_rad_s"] == scenario.vehicle.max_rotor_speed
    # 0.3 m beside the vehicle's reach of the trunk: a clearance of 0.3 m, no collision.
    state[:3] = np.linspace(scenario.start, scenario.goal, n).T
    offset = 0.5 + v.vehicle_radius + m["clearance_chord_bound_m"] + 0.3
    direction = np.array([-4.0, 8.0, 0.0]) / np.hypot(4.0, 8.0)  # normal to the line in x-y
    state[:3] += offset * direction[:, None]
    near = mission.compute_metrics(scenario, plan, trajectory, logs)
    assert near["collision"] is False
    assert near["min_clearance_m"] == pytest.approx(0.3, abs=1e-9)


def test_plan_mission_passes_the_min_snap_block():
    """trajectory.kind min_snap with a min_snap: block: the planned trajectory has the
    block's degree, and its checked clearance is the inflation or more."""
    from quad_drake.planning import Bounds, Tree, World
    from quad_drake.scenario import Scenario
    from quad_drake.trajectory.min_snap import MinSnapTrajectory

    scenario = Scenario(
        world=World(
            bounds=Bounds([0, 0, 0], [10, 6, 4]),
            trees=[Tree(x=5.0, y=3.0, radius=0.5, height=10.0)],
        ),
        start=[1.0, 1.0, 1.0],
        goal=[9.0, 5.0, 1.0],
    )
    scenario.trajectory.kind = "min_snap"
    scenario.min_snap.degree = 9
    plan, trajectory = mission.plan_mission(scenario.validate())
    assert isinstance(trajectory, MinSnapTrajectory) and trajectory.config.degree == 9
    assert trajectory.position.getPolynomial(0, 0, 0).GetDegree() == 9
    assert trajectory.clearance >= plan.inflation
