"""The receding-horizon planner: its trajectories continue the reference up to jerk, end
at rest in known-free space, keep clear of the real trunks (the world's exact geometry,
which the planner never sees), stop and hover when no safe way exists; the mission, the
campaign and the outputs with planner.kind online."""

import dataclasses
import math

import numpy as np
import pytest

from quad_drake import mission
from quad_drake.config import ConfigError
from quad_drake.planning.world import Bounds, Box, Tree, World
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.trajectory.continuation import RestSegment, allocate_rest_segment

STATE = np.array([[1.0, 2.0, 1.5], [1.2, -0.4, 0.1], [0.3, 0.2, -0.1], [0.5, 0.0, 0.2]])


def test_a_rest_segment_starts_at_the_state_and_ends_at_rest():
    seg = RestSegment.to_rest(3.0, STATE, [6.0, 1.0, 2.0], 4.0)
    start = seg.derivatives(3.0)
    assert np.allclose(start[:4], STATE, atol=1e-12)
    end = seg.derivatives(7.0)
    assert np.allclose(end[0], [6.0, 1.0, 2.0], atol=1e-12)
    assert np.allclose(end[1:4], 0.0, atol=1e-9)
    assert np.array_equal(seg.derivatives(9.0)[1:], np.zeros((5, 3)))
    # Its derivatives are the position's, by central differences.
    h, t = 1e-4, 4.3
    d = seg.derivatives(t)
    for k in range(1, 4):
        fd = (seg.derivatives(t + h)[k - 1] - seg.derivatives(t - h)[k - 1]) / (2 * h)
        assert np.allclose(fd, d[k], rtol=1e-6, atol=1e-6)


def test_the_allocated_duration_keeps_the_acceleration_limit():
    seg = allocate_rest_segment(
        0.0, STATE, [9.0, 6.0, 1.5], average_speed=2.0, max_acceleration=1.0
    )
    t = np.linspace(0.0, seg.duration, 2001)
    p = seg.sample(t)
    a = np.diff(p, 2, axis=0) / (t[1] - t[0]) ** 2  # independent of the coefficients
    assert np.max(np.linalg.norm(a, axis=1)) <= 1.0 * 1.02
    # No longer than needed: 10 % shorter breaks the limit or the average speed.
    length = np.linalg.norm(np.subtract([9.0, 6.0, 1.5], STATE[0]))
    shorter = RestSegment.to_rest(0.0, STATE, [9.0, 6.0, 1.5], seg.duration / 1.1)
    assert shorter.max_norms(256)[1] > 1.0 or seg.duration / 1.1 < length / 2.0


def _small_online(**changes):
    s = load_scenario(bundled_scenario_path("random_forest_online"))
    s.forest.kind = "scenario"
    s.world = World(
        bounds=Bounds(min=[0.0, 0.0, 0.0], max=[10.0, 6.0, 3.0]),
        trees=[
            Tree(x=5.0, y=3.0, radius=0.4, height=10.0),
            Tree(x=7.0, y=1.6, radius=0.3, height=10.0),
        ],
    )
    s.start, s.goal = [1.5, 3.0, 1.0], [8.8, 3.2, 1.2]
    s.hold_time = 1.0
    s.online.timeout = 20.0
    for key, value in changes.items():
        setattr(s, key, value)
    return s


@pytest.fixture(scope="module")
def small_flight():
    return mission.fly(_small_online())


def test_an_online_flight_reaches_the_goal_round_an_unseen_trunk(small_flight):
    m = small_flight.metrics
    assert m["planner"] == "online" and m["reached_goal"]
    assert not m["collision"] and m["final_position_error_m"] < 0.02
    assert m["replans"] > 5 and m["trajectories_handed_over"] > 5
    assert m["known_map_flight_time_s"] > 0
    assert m["flight_time_ratio"] == pytest.approx(
        m["flight_time_s"] / m["known_map_flight_time_s"]
    )
    times = m["replan_time_s"]
    assert 0 < times["p50"] <= times["p99"] <= times["max"]
    # The straight line runs through the trunk at (5, 3): the flight went round it.
    p = small_flight.logs.state[:3]
    assert np.max(np.abs(p[1] - 3.0)) > 0.5


def test_every_handed_over_trajectory_keeps_clear_of_the_real_trunks(small_flight):
    s = small_flight.scenario
    inflation = s.vehicle.vehicle_radius + s.planner.safety_margin
    res = s.online.map_resolution
    for t0, seg in small_flight.plan.history:
        pts = seg.sample(np.linspace(t0, max(seg.end_time, t0), 200))
        clearance = s.world.path_clearance(pts).clearance
        # The map's cells may hide a surface by a cell's diagonal at most.
        assert clearance >= inflation - math.sqrt(3.0) * res, (t0, clearance)
        assert np.array_equal(seg.derivatives(seg.end_time + 1.0)[1:], np.zeros((5, 3)))


def test_the_reference_is_continuous_up_to_jerk_at_every_replan(small_flight):
    history = small_flight.plan.history
    for (_, old), (t, new) in zip(history[:-1], history[1:]):
        a, b = old.derivatives(t, order=3), new.derivatives(t, order=3)
        assert np.allclose(a, b, atol=1e-9), t
    # The executed reference (the metrics' and replay's) is the segments in their windows.
    position = small_flight.plan.position
    for (t0, seg), (t1, _) in zip(history[:-1], history[1:]):
        for t in np.linspace(t0, t1, 5)[1:-1]:
            assert np.allclose(position.value(t).ravel(), seg.derivatives(t, 0)[0], atol=1e-9)


def test_the_controller_tracks_what_the_planner_hands_over(small_flight):
    logs = small_flight.logs
    # The logged reference is the planner's, and the ideal closed loop follows it closely.
    ref = np.array([small_flight.plan.position.value(t).ravel() for t in logs.time[::50]])
    assert np.allclose(ref.T, logs.reference[:3, ::50], atol=1e-9)
    assert small_flight.metrics["max_position_error_m"] < 0.01


def test_with_no_safe_way_on_it_stops_and_hovers_in_known_free_space():
    wall = Box(center=[5.0, 3.0, 1.5], size=[0.4, 6.0, 3.0])  # closes the map at x = 5
    s = _small_online()
    s.world = dataclasses.replace(s.world, trees=[], boxes=[wall])
    s.online.timeout = 8.0
    result = mission.fly(s)
    m = result.metrics
    assert not m["reached_goal"] and not m["collision"]
    assert m["known_map_flight_time_s"] is None  # the known map has no path either
    p = result.logs.state[:3]
    assert np.max(p[0]) < 5.0 - 0.2 - s.vehicle.vehicle_radius
    # It came to rest: the last second of the flight barely moves.
    last = result.logs.time > result.logs.time[-1] - 1.0
    assert np.max(np.linalg.norm(result.logs.state[6:9, last], axis=0)) < 0.05
    assert m["replans_without_safe_trajectory"] > 0


def test_online_planning_input_errors_name_the_field():
    s = _small_online()
    s.trajectory.kind = "min_snap"
    with pytest.raises(ConfigError, match="trajectory.kind"):
        s.validate()
    s = _small_online()
    s.start = [4.2, 3.0, 1.0]  # 0.4 m from the trunk's surface
    with pytest.raises(ConfigError, match="start"):
        mission.fly(s)
    for field, value, name in (
        ("timeout", 1e6, "online.timeout"),
        ("map_resolution", 1e-3, "online.map_resolution"),
        ("rate", 0.0, "online.rate"),
        ("vertical_weight", 0.5, "online.vertical_weight"),
    ):
        s = _small_online()
        setattr(s.online, field, value)
        with pytest.raises(ConfigError, match=name):
            s.validate()


def test_an_online_campaign_reports_replans_and_the_flight_time_ratio(tmp_path):
    from quad_drake.campaign import load_campaign
    from quad_drake.campaign.runner import run_campaign

    path = tmp_path / "c.yaml"
    path.write_text(
        "scenario: random_forest_online\nruns: 2\nseed: 3\nbackend: batched\n"
        "variations:\n  - {field: forest.tree_count, value: 12}\n"
        "  - {field: hold_time, value: 1.0}\n"
        "success:\n  max_final_error_m: 0.05\n"
    )
    result = run_campaign(load_campaign(path), tmp_path / "out")
    rows = result.rows
    assert len(rows) == 2
    for row in rows:
        assert row["outcome"] == "ok", row["failure_reason"]
        assert row["replans"] > 0 and row["flight_time_ratio"] > 0
        assert 0 < row["replan_time_p99_s"] < math.inf  # measured; its figures: bench_online.py


def test_an_online_flight_writes_its_map_and_plans(small_flight, tmp_path):
    from pydrake.geometry import Meshcat

    meshcat = Meshcat()
    result = mission.fly(_small_online(), meshcat=meshcat)
    written = mission.write_outputs(result, tmp_path / "out", diagram_graph=False)
    data = np.load(written["flight"])
    points = data["map_occupied_points"]
    assert len(points) > 50
    # What the map calls occupied lies on the real trunks' surfaces (within a cell).
    sdf = result.scenario.world.point_clearance(points)
    assert np.all(np.abs(sdf) <= 0.5 * math.sqrt(3.0) * 0.1 + 1e-9)
    assert len(data["replan_times"]) == result.metrics["replans"] + sum(
        r.outcome == "arrived" for r in result.plan.replans
    )
    from quad_drake.visualization.replay import replay_commands

    commands = replay_commands(written["replay"].read_text())
    assert any(b"/online/map" in c for c in commands)
    assert sum(b"/online/trajectories/" in c for c in commands) == len(result.plan.history) - 1
    assert written["fig3_top"].stat().st_size > 0
