"""Scenario dataclasses: YAML loading, defaults, validation errors that name the field."""

import pytest

from quad_drake.config import ConfigError
from quad_drake.params import QuadrotorParams
from quad_drake.planning import Tree
from quad_drake.scenario import (
    PlannerConfig,
    Scenario,
    TrajectoryConfig,
    bundled_scenario_names,
    bundled_scenario_path,
    load_scenario,
)


def write(tmp_path, text, name="s.yaml"):
    """A scenario file; an explicit empty world is added when ``text`` has none."""
    path = tmp_path / name
    path.write_text(text if "world" in text else "world: {}\n" + text)
    return path


@pytest.mark.parametrize(
    "text,message",
    [
        ("", "s.yaml: is empty: a Scenario file must give world"),
        ("# only a comment\n", "s.yaml: is empty"),
        ("start: [1, 1, 1]\n", "s.yaml: has no world: a Scenario file must give world"),
    ],
)
def test_empty_or_world_less_file_is_an_error_not_an_empty_map(tmp_path, text, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_scenario(path)


def test_bundled_paper_forest_loads():
    path = bundled_scenario_path("paper_forest")
    assert path.is_file() and path.name == "paper_forest.yaml"
    assert "paper_forest" in bundled_scenario_names()
    s = load_scenario(path)
    assert s.start == [0.0, 0.0, 0.0] and s.goal == [25.0, 18.0, 10.0]
    assert s.start[2] == s.world.bounds.min[2], "the start is on the ground"
    assert len(s.world.trees) >= 20 and len(s.world.boxes) >= 1
    assert all(t.height > s.world.bounds.max[2] for t in s.world.trees), (
        "trunks must be taller than the flight space"
    )
    assert s.planner == PlannerConfig(resolution=0.2, connectivity=6, safety_margin=0.2)
    assert s.trajectory.speed_reduction == 0.8
    assert s.vehicle == QuadrotorParams()
    assert s.vehicle.vehicle_radius == pytest.approx(0.382)


def test_unknown_bundled_scenario():
    with pytest.raises(FileNotFoundError, match="no bundled scenario 'nope'"):
        bundled_scenario_path("nope")


def test_defaults_are_valid_and_not_shared():
    a, b = Scenario().validate(), Scenario()
    a.world.trees.append(Tree())
    a.start[0] = 1.0
    a.planner.resolution = 0.5
    assert b.world.trees == [] and b.start == [0.0, 0.0, 0.0] and b.planner.resolution == 0.2


def test_partial_yaml_keeps_defaults(tmp_path):
    path = write(
        tmp_path,
        """
world:
  trees: [{x: 5, y: 5, radius: 0.4, height: 20}]
planner: {resolution: 0.5}
vehicle: {mass: 0.6}
""",
    )
    s = load_scenario(path)
    assert s.world.trees[0].x == 5.0 and s.world.trees[0].radius == 0.4
    assert s.world.bounds.max == [28.0, 21.0, 12.0]
    assert s.planner.resolution == 0.5 and s.planner.connectivity == 6
    assert s.vehicle.mass == 0.6 and s.vehicle.arm_length == QuadrotorParams().arm_length
    assert s.trajectory == TrajectoryConfig()


@pytest.mark.parametrize(
    "text, message",
    [
        ("planner: {resolutoin: 0.1}", r"s.yaml: unknown field 'planner.resolutoin'"),
        (
            "world: {trees: [{x: 1, y: 2, radius: 0.3, hieght: 4}]}",
            r"unknown field 'world.trees\[0\].hieght'",
        ),
        ("start_point: [0, 0, 0]", r"unknown field 'start_point'"),
        ("planner: {resolution: fine}", r"field 'planner.resolution': expected a number"),
        ("planner: {resolution: -0.1}", r"s.yaml: planner.resolution = -0.1: must be > 0"),
        ("planner: {resolution: 0}", r"planner.resolution = 0.0: must be > 0"),
        ("planner: {connectivity: 8}", r"planner.connectivity = 8: must be 6 or 26"),
        ("trajectory: {average_speed: 0}", r"trajectory.average_speed = 0.0: must be > 0"),
        (
            "world: {trees: [{x: 1, y: 2, radius: -1, height: 4}]}",
            r"world.trees\[0\].radius = -1.0: must be > 0",
        ),
        ("world: {boxes: [{center: [1, 2], size: [1, 1, 1]}]}", r"world.boxes\[0\].center"),
        ("start: [0, 0, -1]", r"start \[0.0, 0.0, -1.0\] is outside world.bounds"),
        ("goal: [25, 18, 30]", r"goal \[25.0, 18.0, 30.0\] is outside world.bounds"),
        ("goal: [0, 0]", r"goal = \[0.0, 0.0\]: must have 3 entries"),
        ("vehicle: {mass: -1}", r"vehicle: QuadrotorParams.mass"),
        ("yaw: .nan", r"yaw"),
        ("controller: {c3: 0}", r"controller: BacksteppingGains.c3 = 0.0: must be > 0"),
        ("controller: {gain: 1}", r"unknown field 'controller.gain'"),
        ("plant_model: rigid", r"plant_model = 'rigid': valid models are newton_euler, paper"),
        ("hold_time: -1", r"hold_time = -1.0: must be >= 0"),
        ("disturbance: {force: [0.3, 0]}", r"disturbance.force = \[0.3, 0.0\]: must have 3"),
        ("simulator: {integration_scheme: rk4}", r"simulator.integration_scheme = 'rk4'"),
        ("simulator: {accuracy: 0}", r"simulator.accuracy = 0.0: must be > 0"),
        ("simulator: {acuracy: 1e-3}", r"unknown field 'simulator.acuracy'"),
        ("output: {log_period: 0}", r"output.log_period = 0.0: must be > 0"),
        ("simulator: {accuracy: 1.0e-300}", r"simulator.accuracy = 1e-300: must be in"),
        # sin(35 deg) g = 5.62 m/s^2 is the most a reference may ask (tilt limit).
        ("trajectory: {max_acceleration: 6.0}", r"trajectory.max_acceleration = 6.0 m/s\^2 cannot"),
        (
            "trajectory: {kind: minsnap}",
            r"trajectory.kind = 'minsnap': valid kinds are quintic, "
            r"min_snap",
        ),
        ("planner: {kind: rrt}", r"planner.kind = 'rrt': valid planners are grid, gcs"),
        (
            "controller_kind: pid",
            r"controller_kind = 'pid': valid controllers are backstepping, "
            r"lqr, geometric",
        ),
        ("lqr: {position_weight: -1}", r"s.yaml: lqr.position_weight = -1.0: must be > 0"),
        (
            "lqr: {feedforward: full}",
            r"lqr.feedforward = 'full': valid values are acceleration, "
            r"flatness",
        ),
        ("geometric: {kx: 0}", r"geometric.kx = 0.0: must be > 0"),
        ("geometric: {k_x: 1}", r"unknown field 'geometric.k_x'"),
        ("gcs: {order: 2}", r"s.yaml: gcs.order = 2"),
        ("min_snap: {degree: 5}", r"s.yaml: min_snap.degree = 5: must be an integer >= 7"),
        ("min_snap: {time_allocation: fast}", r"min_snap.time_allocation = 'fast'"),
        (
            "planner: {kind: gcs}\ngcs: {max_acceleration: 50}",
            r"gcs.max_acceleration = 50.0 m/s\^2 cannot be flown",
        ),
        (
            "planner: {kind: gcs}\ntrajectory: {kind: minsnap}",
            r"trajectory.kind = 'minsnap': valid",
        ),
        (
            "planner: {kind: gcs}\ntrajectory: {kind: min_snap}",
            r"trajectory.kind = 'min_snap' cannot be combined with planner.kind = 'gcs'",
        ),
        ("gcs: {max_speed: -1}", r"gcs.max_speed = -1.0: must be > 0"),
    ],
)
def test_bad_yaml_names_the_file_and_field(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=message):
        load_scenario(path)


def test_peer_controller_sections_load_from_yaml(tmp_path):
    path = write(
        tmp_path,
        "controller_kind: geometric\n"
        "lqr: {position_weight: 100, feedforward: acceleration}\n"
        "geometric: {kx: 5, ki: 0}\n"
        "planner: {kind: gcs}\ngcs: {order: 4, max_speed: 2.5}\n"
        "min_snap: {degree: 9, time_allocation: time}\n",
    )
    s = load_scenario(path)
    assert (s.lqr.position_weight, s.lqr.feedforward, s.lqr.velocity_weight) == (
        100.0,
        "acceleration",
        30.0,
    )
    assert (s.geometric.kx, s.geometric.ki) == (5.0, 0.0)
    choice = s.controller_choice
    assert (choice.kind, choice.geometric, choice.lqr) == ("geometric", s.geometric, s.lqr)
    assert (s.planner.kind, s.trajectory.kind) == ("gcs", "quintic")
    assert (s.gcs.order, s.gcs.max_speed, s.gcs.max_acceleration) == (4, 2.5, None)
    assert (s.min_snap.degree, s.min_snap.time_allocation, s.min_snap.solver) == (
        9,
        "time",
        "clarabel",
    )


def test_run_sections_load_from_yaml(tmp_path):
    path = write(
        tmp_path,
        "controller: {paper_faithful: true, c7: 2.0}\n"
        "simulator: {integration_scheme: runge_kutta5, accuracy: 1e-5}\n"
        "disturbance: {force: [0.3, 0, 0.3]}\nhold_time: 2.5\n"
        "plant_model: paper\n",
    )
    s = load_scenario(path)
    assert (s.controller.paper_faithful, s.controller.c7, s.controller.c1) == (True, 2.0, 25.0)
    assert (s.simulator.integration_scheme, s.simulator.accuracy) == ("runge_kutta5", 1e-5)
    assert s.simulator.max_step_size == Scenario().simulator.max_step_size
    assert s.disturbance.as_vector() == [0.3, 0.0, 0.3, 0.0, 0.0, 0.0]
    assert (s.hold_time, s.plant_model) == (2.5, "paper")


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.yaml"):
        load_scenario(tmp_path / "missing.yaml")
