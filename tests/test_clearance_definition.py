"""``quad-drake plan`` and ``fly`` report clearance by one definition: beyond the vehicle radius.

The world: one trunk of radius 0.3 m at (3, 1), the path the straight line
from (1, 2, 1) to (5, 2, 1), 1 m from the trunk's axis (below its 3 m top).
Its centre keeps 1 - 0.3 = 0.7 m from the trunk's surface; OS4's bounding
sphere has the radius arm_length + propeller_radius = 0.232 + 0.15 = 0.382 m,
so the clearance beyond the vehicle radius is 0.7 - 0.382 = 0.318 m.
"""

import json

import numpy as np
import pytest
from scenario_texts import ONE_TRUNK

from quad_drake import mission
from quad_drake.cli import main
from quad_drake.scenario import load_scenario
from quad_drake.simulation import TrackingLogs

TINY = ONE_TRUNK
BEYOND_RADIUS = 1.0 - 0.3 - (0.232 + 0.15)  # m, by hand (module docstring)


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


def _plan_json(path, capsys, *options) -> dict:
    assert main(["plan", str(path), "--json", *options]) == 0
    return json.loads(capsys.readouterr().out)


def _straight_line_logs(scenario, n=1001) -> TrackingLogs:
    """A flight exactly along the straight line, 10 ms between samples."""
    state = np.zeros((12, n))
    state[:3] = np.linspace(scenario.start, scenario.goal, n).T
    reference = np.zeros((9, n))
    reference[:3] = state[:3]
    return TrackingLogs(
        time=np.linspace(0.0, 10.0, n),
        state=state,
        reference=reference,
        rotor_speeds=np.full((4, n), scenario.vehicle.hover_rotor_speed()),
        thrust_and_torques=np.zeros((4, n)),
        attitude_reference=np.zeros((3, n)),
    )


def test_plan_and_fly_report_the_same_clearance_of_the_same_straight_line(tiny, capsys):
    report = _plan_json(tiny, capsys)
    assert report["straight_line_clearance_m"] == pytest.approx(BEYOND_RADIUS, abs=1e-12)
    # The line is free, so the condensed path is that line.
    assert report["waypoints"] == [[1.0, 2.0, 1.0], [5.0, 2.0, 1.0]]
    assert report["condensed_clearance_m"] == pytest.approx(BEYOND_RADIUS, abs=1e-12)

    scenario = load_scenario(tiny)
    plan, trajectory = mission.plan_mission(scenario)
    metrics = mission.compute_metrics(scenario, plan, trajectory, _straight_line_logs(scenario))
    # fly's clearance of the flown path is a lower bound: the same distance less the most
    # the path can leave the chords between samples.
    assert metrics["min_clearance_m"] + metrics["clearance_chord_bound_m"] == pytest.approx(
        BEYOND_RADIUS, abs=1e-12
    )
    assert 0 < metrics["clearance_chord_bound_m"] < 0.01
    assert metrics["clearance_definition"] == report["clearance_definition"]
    assert report["clearance_definition"].startswith("beyond the vehicle radius")


def test_the_printed_reports_say_which_clearance_they_give(tiny, capsys):
    assert main(["plan", str(tiny)]) == 0
    text = capsys.readouterr().out
    assert f"free (clearance {BEYOND_RADIUS:.3f} m beyond the vehicle radius)" in text
    assert f"min clearance {BEYOND_RADIUS:.3f} m beyond the vehicle radius (to trees[0])" in text
    scenario = load_scenario(tiny)
    plan, trajectory = mission.plan_mission(scenario)
    metrics = mission.compute_metrics(scenario, plan, trajectory, _straight_line_logs(scenario))
    table = mission.summary_table(metrics)
    line = next(row for row in table.splitlines() if "min clearance" in row)
    assert f"{metrics['min_clearance_m']:.3f} m beyond the vehicle radius" in line


def test_a_checked_min_snap_clearance_is_beyond_the_radius_in_both_reports(tiny, capsys):
    """Through two waypoints the minimum-snap curve is the straight line: its checked bound
    (exact chord clearances less a dt^2/8 bound) is at most the line's, and close to it."""
    report = _plan_json(tiny, capsys, "--trajectory", "min_snap")
    planned = report["trajectory"]["clearance_m"]
    assert BEYOND_RADIUS - 1e-3 < planned <= BEYOND_RADIUS + 1e-12
    scenario = load_scenario(tiny)
    scenario.trajectory.kind = "min_snap"
    plan, trajectory = mission.plan_mission(scenario.validate())
    metrics = mission.compute_metrics(scenario, plan, trajectory, _straight_line_logs(scenario))
    assert metrics["trajectory_clearance_m"] == pytest.approx(planned, abs=1e-12)
