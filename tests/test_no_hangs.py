"""Inputs that would run for hours are refused before the work, in one line naming the field.

Each case is checked where it is refused (validation, or the planner before
the work that grows with the input) with the work itself replaced by a stub
that fails the test if it is reached; the bounds in the messages are
recomputed here from first principles (grid dimensions, the bang-bang
rest-to-rest time 2 sqrt(D / a), segment lengths over speeds).
"""

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import quad_drake.config as config_module
from quad_drake import cli, limits
from quad_drake.config import MAX_CONFIG_BYTES, ConfigError
from quad_drake.planning import planner as planner_module
from quad_drake.planning import random_forest
from quad_drake.planning.random_forest import ForestConfig, generate_forest
from quad_drake.planning.world import Bounds, Tree, World
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.trajectory import min_snap
from quad_drake.trajectory.min_snap import plan_min_snap_trajectory, trajectory_clearance
from quad_drake.trajectory.quintic import plan_quintic_trajectory, quintic_segment_timing

PAPER = yaml.safe_load(bundled_scenario_path("paper_forest").read_text())
#: m, |goal - start| of the paper forest: (0, 0, 0) -> (25, 18, 10).
PAPER_DISTANCE = math.sqrt(25**2 + 18**2 + 10**2)


def _write(tmp_path: Path, data: dict, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _paper(**blocks) -> dict:
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in PAPER.items()}
    for key, value in blocks.items():
        data[key] = {**data.get(key, {}), **value} if isinstance(value, dict) else value
    return data


def _one_line_error(capsys, path: Path) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert str(path) in lines[0], lines
    return lines[0]


@pytest.fixture
def no_planning(monkeypatch):
    """Every planner and the flight fail the test if they are reached."""

    def reached(*args, **kwargs):
        raise AssertionError("the planner was called: the input was not refused first")

    import quad_drake.mission as mission

    monkeypatch.setattr(mission, "plan_mission", reached)
    monkeypatch.setattr(mission, "fly", reached)
    monkeypatch.setattr(random_forest, "generate_forest", reached)
    monkeypatch.setattr(planner_module, "build_occupancy_grid", reached)


# ---- 200 000 trees ----------------------------------------------------------------------


def test_a_200000_tree_file_is_refused_before_it_is_parsed(
    tmp_path, monkeypatch, capsys, no_planning
):
    """200 000 listed trees are ~10 MB of YAML (minutes for the two pure-Python parsers):
    the size is refused before any parsing."""
    path = tmp_path / "many.yaml"
    path.write_text(
        "world:\n  trees:\n"
        + "".join(
            f"    - {{x: {0.07 * (i % 400):.2f}, y: {0.04 * (i // 400):.2f}, radius: 0.01, "
            f"height: 1.0}}\n"
            for i in range(200_000)
        )
    )
    size = path.stat().st_size
    assert size > MAX_CONFIG_BYTES

    def parsed(*args, **kwargs):
        raise AssertionError("the file was parsed")

    monkeypatch.setattr(config_module.yaml, "compose", parsed)
    monkeypatch.setattr(config_module, "parse_yaml", parsed)
    for command in (["plan", str(path)], ["fly", str(path), "--out", str(tmp_path / "o")]):
        assert cli.main(command) == 2
        line = _one_line_error(capsys, path)
        assert f"{size / 1024:.0f} KiB" in line and f"{MAX_CONFIG_BYTES // 1024} KiB" in line
    assert not (tmp_path / "o").exists()


def test_the_config_size_limit_is_inclusive(tmp_path):
    """A valid scenario padded with a comment to exactly MAX_CONFIG_BYTES loads; one
    byte more is refused."""
    text = bundled_scenario_path("paper_forest").read_text()
    path = tmp_path / "padded.yaml"
    pad = MAX_CONFIG_BYTES - len(text.encode()) - 3  # "# " and the newline
    path.write_text(text + "# " + "x" * pad + "\n")
    assert path.stat().st_size == MAX_CONFIG_BYTES
    assert load_scenario(path).world.trees
    path.write_text(text + "# " + "x" * (pad + 1) + "\n")
    with pytest.raises(ConfigError, match=r"padded\.yaml: 256 KiB: config files are limited"):
        load_scenario(path)


def test_a_200000_tree_random_forest_is_refused_by_validation(tmp_path, capsys, no_planning):
    path = _write(tmp_path, _paper(forest={"kind": "random", "tree_count": 200_000}))
    assert cli.main(["plan", str(path)]) == 2
    line = _one_line_error(capsys, path)
    assert (
        "forest.tree_count = 200000: 200000 trees and 0 boxes = 200000 obstacles, above "
        f"the limit of {limits.MAX_OBSTACLES}"
    ) in line
    # tree_density: 300 per m^2 over the paper map's 30 x 23 m = 207 000 trees.
    path = _write(tmp_path, _paper(forest={"kind": "random", "tree_density": 300.0}))
    assert cli.main(["fly", str(path), "--out", str(tmp_path / "o")]) == 2
    line = _one_line_error(capsys, path)
    assert "forest.tree_density = 300.0 per m^2 (207000 trees)" in line


def test_obstacle_limit_is_inclusive_for_worlds_and_forests():
    bounds = Bounds(min=[0.0, 0.0, 0.0], max=[100.0, 100.0, 5.0])
    n = limits.MAX_OBSTACLES
    World(bounds=bounds, trees=[Tree(x=1.0, y=1.0)] * n).validate()
    with pytest.raises(ConfigError, match=rf"^world: {n + 1} trees and 0 boxes"):
        World(bounds=bounds, trees=[Tree(x=1.0, y=1.0)] * (n + 1)).validate()
    ForestConfig(tree_count=n - 1, box_count=1).check_obstacle_count(bounds)
    with pytest.raises(ConfigError, match=rf"^forest.tree_count = {n}: {n} trees and 1 boxes"):
        ForestConfig(tree_count=n, box_count=1).check_obstacle_count(bounds)
    # The library entry point checks too, before drawing a single tree.
    with pytest.raises(ConfigError, match=r"^forest.tree_count = 200000"):
        generate_forest(
            ForestConfig(kind="random", tree_count=200_000),
            bounds=bounds,
            start=[0.5, 0.5, 1.0],
            goal=[99.0, 99.0, 1.0],
            inflation=0.5,
        )


# ---- max_acceleration: 1e-9 -------------------------------------------------------------


@pytest.mark.parametrize("kind", ["min_snap", "quintic"])
def test_a_tiny_acceleration_limit_is_refused_by_validation(tmp_path, capsys, no_planning, kind):
    path = _write(tmp_path, _paper(trajectory={"kind": kind, "max_acceleration": 1e-9}))
    # Rest to rest over D with |a| <= a takes at least 2 sqrt(D / a); + the 5 s hold.
    shortest = 2.0 * math.sqrt(PAPER_DISTANCE / 1e-9) + 5.0
    assert shortest > 3.5e5
    for command in (["plan", str(path)], ["fly", str(path), "--out", str(tmp_path / "o")]):
        assert cli.main(command) == 2
        line = _one_line_error(capsys, path)
        assert "trajectory.max_acceleration = 1e-09 m/s^2" in line
        assert f"would last {shortest:.4g} s, above the limit of 3600 s of flight" in line


def test_the_duration_bound_names_the_speed_or_the_hold_when_they_bind(tmp_path):
    # D / v = 32.39 m / 0.005 m/s = 6478 s > 2 sqrt(D / 1 m/s^2) = 11.4 s: the speed binds.
    path = _write(tmp_path, _paper(trajectory={"average_speed": 0.005}))
    with pytest.raises(
        ConfigError,
        match=r"trajectory.average_speed = 0.005 m/s: .* would "
        rf"last {PAPER_DISTANCE / 0.005 + 5.0:.4g} s",
    ):
        load_scenario(path)
    path = _write(tmp_path, _paper(hold_time=4000.0))
    with pytest.raises(ConfigError, match=r"hold_time = 4000.0 s"):
        load_scenario(path)
    # min-snap's peak speed may reach 15/8 of average_speed: D / (15/8 v) is its bound.
    v = PAPER_DISTANCE / (3590.0 * 15.0 / 8.0)
    assert load_scenario(
        _write(tmp_path, _paper(trajectory={"kind": "min_snap", "average_speed": v}))
    )
    with pytest.raises(ConfigError, match="trajectory.average_speed"):
        load_scenario(_write(tmp_path, _paper(trajectory={"kind": "quintic", "average_speed": v})))


def test_min_reference_duration_is_the_bang_bang_time():
    """Accelerating at a for T/2 and braking for T/2 covers a T^2 / 4 and ends at rest."""
    a, distance = 0.5, 8.0
    t = limits.min_reference_duration(distance, speed=1e9, acceleration=a)
    half = t / 2
    assert 2 * (0.5 * a * half**2) == pytest.approx(distance, rel=1e-12)
    assert limits.min_reference_duration(distance, speed=0.1, acceleration=a) == 80.0


def test_a_long_quintic_path_is_refused_before_the_polynomials(monkeypatch):
    """Validation only bounds the straight line; a path of two 2000 m legs at 1 m/s
    (no speed reduction: peak 5.77 * 2000 / 2000^2 m/s^2 < 1) lasts 4000 s."""
    import quad_drake.trajectory.quintic as quintic

    def built(*args, **kwargs):
        raise AssertionError("the polynomials were built")

    monkeypatch.setattr(quintic, "PiecewisePolynomial", built)
    waypoints = [[0.0, 0.0, 0.0], [2000.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    legs = 2000.0 + math.hypot(2000.0, 1.0)
    with pytest.raises(
        ConfigError,
        match=(
            rf"^trajectory.average_speed = 1.0 m/s and max_acceleration = 1.0 m/s\^2 over "
            rf"{legs:.4g} m of path: the quintic reference through 3 waypoints would last "
            rf"{legs:.4g} s, above the limit of 3600 s"
        ),
    ):
        plan_quintic_trajectory(waypoints, average_speed=1.0, max_acceleration=1.0)


def test_a_long_min_snap_reference_is_refused_before_its_clearance_check(monkeypatch):
    """Four 100 m legs back and forth (a path validation cannot see) at a peak speed of at
    most 15/8 * 0.05 m/s last at least 400 / 0.09375 = 4267 s: refused after the scaling,
    before the clearance is sampled."""

    def sampled(*args, **kwargs):
        raise AssertionError("the clearance was sampled")

    monkeypatch.setattr(min_snap, "trajectory_clearance", sampled)
    plan = SimpleNamespace(
        waypoints=np.array([[0.0, 0, 0], [100.0, 0, 0], [0.0, 0, 0], [100.0, 0, 0], [0.0, 0, 1.0]]),
        inflation=0.5,
    )
    assert 400.0 / (15.0 / 8.0 * 0.05) > 3600.0
    with pytest.raises(
        ConfigError,
        match=r"^trajectory.average_speed = 0.05 m/s .* the min-snap "
        r"reference through 5 waypoints would last .* above "
        r"the limit of 3600 s",
    ):
        plan_min_snap_trajectory(
            plan, World(), average_speed=0.05, max_acceleration=1.0, time_allocation="proportional"
        )


def test_a_tiny_clearance_period_is_refused(tmp_path, monkeypatch):
    path = _write(
        tmp_path, _paper(trajectory={"kind": "min_snap"}, min_snap={"clearance_period": 1e-7})
    )
    with pytest.raises(
        ConfigError,
        match=r"min_snap.clearance_period = 1e-07 s: checking the "
        r"clearance of .* above the limit of 1e\+06",
    ):
        load_scenario(path)
    # The planner's own check counts the chords before sampling one: 2 segments of 1 s
    # at 1e-6 s are 2e6 chords.
    with pytest.raises(ConfigError, match=r"takes 2e\+06 samples, above the limit of 1e\+06"):
        trajectory_clearance(np.zeros((2, 3, 8)), np.array([1.0, 1.0]), World(), period=1e-6)


def test_a_tiny_log_period_is_refused_by_validation(tmp_path):
    path = _write(tmp_path, _paper(output={"log_period": 1e-6}))
    # Quintic: D / 3 m/s = 10.8 s < 2 sqrt(D / 1) = 11.38 s, + 5 s hold, / 1e-6 s.
    samples = (2.0 * math.sqrt(PAPER_DISTANCE) + 5.0) / 1e-6
    with pytest.raises(
        ConfigError,
        match=re.escape(
            f"output.log_period = 1e-06 s: the run would log at least {samples:.3g} samples"
        ),
    ):
        load_scenario(path)


def test_a_speed_reduction_near_one_is_an_error_not_a_traceback():
    """10 m at 3 m/s peaks at (10 / sqrt 3) 9 / 10 = 5.2 m/s^2; reaching 0.01 m/s^2 takes
    log(0.01 / 5.2) / (2 log 0.9999999) = 3.1e7 reductions, beyond the loop's 10 000."""
    needed = math.log(0.01 / (10 / math.sqrt(3) * 9 / 10)) / (2 * math.log(0.9999999))
    assert needed > 1e4
    with pytest.raises(
        ConfigError,
        match=r"^trajectory.speed_reduction = 0.9999999: 10000 "
        r"reductions",
    ):
        quintic_segment_timing(
            10.0, average_speed=3.0, max_acceleration=0.01, speed_reduction=0.9999999
        )


# ---- tiny resolution ------------------------------------------------------------------


def test_a_tiny_resolution_is_refused_by_validation(tmp_path, capsys, no_planning):
    """0.01 m over the paper map (30 x 23 x 12 m): 3001 x 2301 x 1201 cells."""
    path = _write(tmp_path, _paper(planner={"resolution": 0.01}))
    cells = 3001 * 2301 * 1201
    for command in (["plan", str(path)], ["fly", str(path), "--out", str(tmp_path / "o")]):
        assert cli.main(command) == 2
        line = _one_line_error(capsys, path)
        assert (
            f"planner.resolution = 0.01 m gives a 3001 x 2301 x 1201 grid ({cells:.3g} cells"
        ) in line
    # GCS seeds its regions from the same grid.
    path = _write(tmp_path, _paper(planner={"resolution": 0.01, "kind": "gcs"}))
    assert cli.main(["plan", str(path)]) == 2
    assert "3001 x 2301 x 1201 grid" in _one_line_error(capsys, path)
    # A command-line resolution is checked the same way.
    assert cli.main(["plan", str(bundled_scenario_path()), "--resolution", "0.01"]) == 2
    assert "3001 x 2301 x 1201 grid" in capsys.readouterr().err


# ---- settings whose work grows without bound ---------------------------------------------


def test_a_huge_polygon_or_degree_is_refused_by_validation(tmp_path):
    """20 000-sided trunk prisms made one Iris call of the paper forest run > 90 s; a
    degree-13 min-snap QP fails in Clarabel (numerical error)."""
    from quad_drake.planning.gcs import MAX_POLYGON_SIDES
    from quad_drake.trajectory.min_snap import MAX_DEGREE

    ok = _paper(planner={"kind": "gcs"}, gcs={"polygon_sides": MAX_POLYGON_SIDES})
    assert load_scenario(_write(tmp_path, ok)).gcs.polygon_sides == MAX_POLYGON_SIDES
    with pytest.raises(
        ConfigError,
        match=rf"gcs.polygon_sides = 20000: at most "
        rf"{MAX_POLYGON_SIDES}",
    ):
        load_scenario(
            _write(tmp_path, _paper(planner={"kind": "gcs"}, gcs={"polygon_sides": 20000}))
        )
    ok = _paper(trajectory={"kind": "min_snap"}, min_snap={"degree": MAX_DEGREE})
    assert load_scenario(_write(tmp_path, ok)).min_snap.degree == MAX_DEGREE
    with pytest.raises(ConfigError, match=rf"min_snap.degree = 13: at most {MAX_DEGREE}"):
        load_scenario(_write(tmp_path, _paper(min_snap={"degree": 13})))
