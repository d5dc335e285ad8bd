"""Seeded random forests (quad_drake.planning.random_forest): geometry, planning, CLI."""

import copy
import json
import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed

from quad_drake import cli, mission
from quad_drake.config import ConfigError, load_config
from quad_drake.planning import Bounds, NoPathError, plan_path, random_forest
from quad_drake.planning.random_forest import ForestConfig, generate_forest
from quad_drake.scenario import ResolvedScenario, Scenario, bundled_scenario_path, load_scenario
from quad_drake.simulation import SimulationError

BOUNDS = Bounds(min=[0.0, 0.0, 0.0], max=[12.0, 10.0, 4.0])
START, GOAL = [1.0, 1.0, 1.0], [11.0, 9.0, 2.0]

SMALL = """
world:
  bounds: {min: [0, 0, 0], max: [12, 10, 4]}
forest: {kind: random, seed: 0, tree_count: 12, radius: [0.2, 0.4], height: [6, 8]}
start: [1, 1, 1]
goal: [11, 9, 2]
planner: {resolution: 0.5, connectivity: 26, safety_margin: 0.2}
trajectory: {average_speed: 2.0, max_acceleration: 1.0}
hold_time: 0.5
"""

# A box as wide as the map and higher than it: wherever it stands (it keeps
# clear of start and goal, so between them) it cuts the goal off.
WALL = SMALL.replace(
    "tree_count: 12,",
    "tree_count: 2, box_count: 1, box_size_min: [0.5, 10, 5], box_size_max: [0.5, 10, 5],",
)


def small(tmp_path=None, text=SMALL):
    scenario = load_config(Scenario, data=text).validate()
    if tmp_path is not None:
        path = tmp_path / "forest.yaml"
        path.write_text(text)
        return scenario, path
    return scenario


def forest(seed=0, **changes):
    config = ForestConfig(kind="random", seed=seed, **changes)
    return generate_forest(config, bounds=BOUNDS, start=START, goal=GOAL, inflation=0.582)


# ---- independent geometry (closest points, not the SDFs of world.py) --------


def point_to_tree(p, t):
    radial = max(math.hypot(p[0] - t.x, p[1] - t.y) - t.radius, 0.0)
    vertical = max(p[2] - t.height, -p[2], 0.0)
    return math.hypot(radial, vertical)


def point_to_box(p, b):
    c, h = np.asarray(b.center), 0.5 * np.asarray(b.size)
    return float(np.linalg.norm(np.asarray(p) - np.clip(p, c - h, c + h)))


def footprint_gaps(world):
    """Horizontal distances between every pair of footprints (0 where they overlap)."""
    gaps = []
    trees, boxes = world.trees, world.boxes
    for i, a in enumerate(trees):
        for b in trees[i + 1 :]:
            gaps.append(math.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius)
        for b in boxes:
            c, h = np.asarray(b.center[:2]), 0.5 * np.asarray(b.size[:2])
            nearest = np.clip([a.x, a.y], c - h, c + h)
            gaps.append(float(np.linalg.norm(nearest - [a.x, a.y])) - a.radius)
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            sep = np.abs(np.subtract(a.center[:2], b.center[:2])) - 0.5 * (
                np.asarray(a.size[:2]) + np.asarray(b.size[:2])
            )
            gaps.append(float(np.linalg.norm(np.maximum(sep, 0.0))))
    return np.array(gaps)


# ---- generation --------------------------------------------------------------


def test_same_seed_same_forest_other_seeds_differ():
    a, b = forest(7, box_count=2), forest(7, box_count=2)
    assert a.trees == b.trees and a.boxes == b.boxes and len(a.trees) == 30
    others = [forest(s) for s in range(5)]
    positions = {tuple((t.x, t.y) for t in w.trees) for w in others}
    assert len(positions) == 5
    # Boxes are drawn after the trees: adding boxes keeps the trees.
    assert forest(7).trees == a.trees


def test_counts_ranges_bounds_and_spacing():
    config = dict(
        tree_count=30,
        radius=[0.15, 0.35],
        height=[5.0, 9.0],
        min_spacing=0.7,
        box_count=3,
        box_size_min=[0.5, 0.8, 1.0],
        box_size_max=[1.5, 2.0, 3.0],
    )
    for seed in range(5):
        w = forest(seed, **config)
        assert len(w.trees) == 30 and len(w.boxes) == 3
        for t in w.trees:
            assert 0.15 <= t.radius <= 0.35 and 5.0 <= t.height <= 9.0
            assert 0.0 <= t.x - t.radius and t.x + t.radius <= 12.0
            assert 0.0 <= t.y - t.radius and t.y + t.radius <= 10.0
        for b in w.boxes:
            assert np.all(np.asarray(b.size) >= [0.5, 0.8, 1.0] - np.array(1e-12))
            assert np.all(np.asarray(b.size) <= [1.5, 2.0, 3.0])
            assert b.center[2] == pytest.approx(0.5 * b.size[2]), "boxes rest on the ground"
            lo = np.asarray(b.center[:2]) - 0.5 * np.asarray(b.size[:2])
            hi = np.asarray(b.center[:2]) + 0.5 * np.asarray(b.size[:2])
            assert np.all(lo >= -1e-12) and np.all(hi <= [12.0 + 1e-12, 10.0 + 1e-12])
        gaps = footprint_gaps(w)
        assert gaps.min() >= 0.7 - 1e-9
        assert gaps.min() < 1.5, "the forest is dense enough for the spacing to matter"


def test_density_overrides_the_count():
    w = forest(1, tree_count=3, tree_density=0.05)  # 0.05 / m^2 * 120 m^2
    assert len(w.trees) == 6
    assert ForestConfig(tree_density=0.0, tree_count=4).tree_number(BOUNDS) == 4


def test_start_and_goal_are_free_for_many_seeds():
    inflation, extra = 0.582, 0.8
    for seed in range(50):
        w = generate_forest(
            ForestConfig(
                kind="random",
                seed=seed,
                tree_count=45,
                min_spacing=0.2,
                box_count=4,
                endpoint_clearance=extra,
            ),
            bounds=BOUNDS,
            start=START,
            goal=GOAL,
            inflation=inflation,
        )
        for p in (START, GOAL):
            d = min([point_to_tree(p, t) for t in w.trees] + [point_to_box(p, b) for b in w.boxes])
            assert d >= inflation + extra - 1e-9, (seed, p, d)


def test_every_seed_plans_or_has_no_path_never_a_bad_endpoint():
    """A resolved random forest keeps enough room to join start and goal to a coarse grid."""
    base = small()
    base.forest = ForestConfig(
        kind="random", tree_count=25, min_spacing=0.1, endpoint_clearance=0.0
    )
    inflation = base.vehicle.vehicle_radius + base.planner.safety_margin
    attach = math.sqrt(3) * 0.5 + 0.5 * math.sqrt(3) * 0.5  # 26-connected at 0.5 m
    outcomes = []
    for seed in range(50):
        base.forest.seed = seed
        s = base.resolved()
        d = min(point_to_tree(p, t) for p in (s.start, s.goal) for t in s.world.trees)
        assert d >= inflation + attach - 1e-9
        try:
            plan = plan_path(s)
        except NoPathError:
            outcomes.append("no_path")
            continue
        outcomes.append("path")
        assert plan.condensed_clearance >= inflation - 1e-9
    assert "path" in outcomes and "no_path" in outcomes, "both outcomes are exercised"


def test_too_many_trees_say_how_many_fit():
    with pytest.raises(ConfigError, match=r"forest: only (\d+) of 400 trees fit") as info:
        forest(0, tree_count=400, min_spacing=0.5)
    fitted = int(info.value.args[0].split("only ")[1].split(" of")[0])
    assert 20 < fitted < 400
    with pytest.raises(ConfigError, match="forest.radius"):
        forest(0, radius=[6.0, 7.0])
    with pytest.raises(ConfigError, match="forest.box_size_max"):
        forest(0, box_count=1, box_size_max=[13.0, 1.0, 1.0])


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"kind": "dense"}, "forest.kind = 'dense': valid kinds are scenario, random"),
        ({"seed": -1}, "forest.seed = -1: must be an integer >= 0"),
        # A wrong type is caught by the loader's type check (quad_drake.config.check_types).
        ({"tree_count": 2.5}, "field 'forest.tree_count': expected an integer, got 2.5"),
        ({"box_count": True}, "field 'forest.box_count': expected an integer, got True"),
        ({"tree_density": -0.1}, "forest.tree_density = -0.1: must be >= 0"),
        ({"min_spacing": math.nan}, "forest.min_spacing = nan: must be a finite number"),
        ({"endpoint_clearance": -1.0}, "forest.endpoint_clearance = -1.0: must be >= 0"),
        ({"radius": [0.5, 0.2]}, "forest.radius = [0.5, 0.2]: must be [min, max]"),
        ({"radius": [0.5]}, "forest.radius = [0.5]: must have 2 entries"),
        ({"height": [0.0, 3.0]}, "forest.height[0] = 0.0: must be > 0"),
        (
            {"box_size_min": [1.0, 3.0, 1.0]},
            "forest.box_size_min[1] = 3.0 must be <= box_size_max[1] = 2.0",
        ),
    ],
)
def test_validation_names_the_field(changes, message):
    s = small()
    for key, value in changes.items():
        setattr(s.forest, key, value)
    with pytest.raises(ConfigError) as info:
        s.validate()
    assert message in str(info.value)


def test_yaml_errors_name_the_forest_field():
    with pytest.raises(ConfigError, match=r"field 'forest.seed': expected an integer"):
        load_config(Scenario, data=SMALL.replace("seed: 0", "seed: 1.5"))
    with pytest.raises(ConfigError, match=r"unknown field 'forest.trees'"):
        load_config(Scenario, data=SMALL.replace("seed: 0,", "seed: 0, trees: 3,"))


# ---- scenario integration ----------------------------------------------------


def test_scenario_forest_is_left_alone_and_resolving_is_idempotent():
    paper = load_scenario(bundled_scenario_path("paper_forest"))
    resolved_paper = paper.resolved()
    assert paper.forest == ForestConfig() and resolved_paper.world is paper.world
    assert type(paper) is Scenario and isinstance(resolved_paper, ResolvedScenario)
    s = small()
    assert s.world.trees == []
    r = s.resolved()
    assert r is not s and len(r.world.trees) == 12 and s.world.trees == []
    assert r.world.bounds == s.world.bounds
    assert r.resolved() is r, "a resolved scenario is not generated again"
    s.forest.seed = 1  # another forest: resolve the changed scenario
    assert s.resolved().world.trees != r.world.trees


def _count_generations(monkeypatch) -> list:
    calls = []
    generate = random_forest.generate_forest

    def counted(*args, **kwargs):
        calls.append(kwargs)
        return generate(*args, **kwargs)

    monkeypatch.setattr(random_forest, "generate_forest", counted)
    return calls


def test_a_scenario_is_resolved_once_per_fly(monkeypatch):
    """fly generates the forest once, and every step reads that one world."""
    calls = _count_generations(monkeypatch)
    s = small(
        text=SMALL.replace("goal: [11, 9, 2]", "goal: [4, 3, 1.5]").replace(
            "tree_count: 12", "tree_count: 4"
        )
    )
    result = mission.fly(s)
    assert len(calls) == 1
    flown = result.scenario
    assert isinstance(flown, ResolvedScenario) and len(flown.world.trees) == 4
    again = mission.fly(flown)
    plan, trajectory = mission.plan_mission(flown)
    mission.build_mission_diagram(flown, plan=plan, trajectory=trajectory)
    metrics = mission.compute_metrics(flown, again.plan, again.trajectory, again.logs)
    assert len(calls) == 1, "a resolved scenario is never generated again"
    assert again.scenario is flown and np.array_equal(plan.waypoints, result.plan.waypoints)
    assert metrics["min_clearance_m"] == result.metrics["min_clearance_m"]


def test_resolved_scenario_round_trips_through_yaml():
    """Its YAML lists the generated world, and reads back to a scenario resolving to it."""
    r = small().resolved()
    text = yaml_dump_typed(r)
    loaded = load_config(Scenario, data=text)
    assert type(loaded) is Scenario and loaded.forest == r.forest
    assert loaded.world == r.world and len(loaded.world.trees) == 12
    again = loaded.resolved()
    assert again.world == r.world
    assert yaml_dump_typed(again) == text


def test_no_path_is_a_no_path_error_naming_the_forest():
    s = small(text=WALL)
    for call in (mission.plan_mission, mission.fly):
        with pytest.raises(NoPathError) as info:
            call(copy.deepcopy(s))
        assert not isinstance(info.value, SimulationError)
        text = str(info.value)
        assert "random forest (seed 0: 2 trees, 1 box) has no path" in text
        assert "no collision-free path from start (1, 1, 1) to goal (11, 9, 2)" in text


def test_fly_uses_the_generated_world():
    s = small(
        text=SMALL.replace("goal: [11, 9, 2]", "goal: [4, 3, 1.5]").replace(
            "tree_count: 12", "tree_count: 4"
        )
    )
    result = mission.fly(s)
    generated = s.resolved().world
    assert s.world.trees == [] and result.scenario.world.trees == generated.trees
    clearance = generated.path_clearance(result.states[:3].T).clearance
    assert result.metrics["min_clearance_m"] == pytest.approx(
        clearance - s.vehicle.vehicle_radius - result.metrics["clearance_chord_bound_m"]
    )
    assert result.metrics["collision"] is False


def test_bundled_random_forest_plans_short_flights():
    s = load_scenario(bundled_scenario_path("random_forest"))
    assert s.forest.kind == "random" and s.hold_time == 2.0
    assert all(t.height > s.world.bounds.max[2] for t in s.resolved().world.trees)
    durations = []
    for seed in range(8):
        s.forest.seed = seed
        resolved = s.resolved()
        assert len(resolved.world.trees) == 15
        plan, trajectory = mission.plan_mission(resolved)
        assert plan.condensed_clearance >= plan.inflation - 1e-9
        durations.append(trajectory.total_duration)
    assert 8.0 < np.median(durations) < 16.0 and max(durations) < 25.0


# ---- command line ------------------------------------------------------------


def test_plan_cli_random_forest(capsys):
    argv = ["plan", "--forest", "random", "--seed", "3", "--resolution", "0.5", "--json"]
    assert cli.main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["forest"]["kind"] == "random" and report["forest"]["seed"] == 3
    assert report["forest"]["trees"] == 30
    s = load_scenario(bundled_scenario_path("paper_forest"))
    s.forest.kind, s.forest.seed, s.planner.resolution = "random", 3, 0.5
    world = s.resolved().world
    assert world.path_clearance(report["waypoints"]).clearance >= report["inflation_m"] - 1e-9
    assert cli.main(argv[:-1]) == 0
    assert "random forest (seed 3: 30 trees, 0 boxes)" in capsys.readouterr().out
    assert cli.main(["plan", "--forest", "random", "--seed", "-1"]) == 2
    assert "forest.seed = -1: must be an integer >= 0" in capsys.readouterr().err


def test_fly_cli_without_a_path_exits_2(tmp_path, capsys):
    _, path = small(tmp_path, WALL)
    argv = ["fly", str(path), "--no-replay", "--out", str(tmp_path / "out")]
    assert cli.main(argv + ["--seed", "4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and err[0].startswith("flying")  # the status line, then the error
    assert err[1].startswith(f"quad-drake fly: error: {path}: random forest (seed 4: ")
    assert "has no path" in err[1]
    assert not (tmp_path / "out").exists()
