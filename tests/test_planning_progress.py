"""Long planning steps report progress on the ``quad_drake.progress`` logger.

The records are caught by a handler on that logger; with the delays set to
zero every step reports, so the counts are exact: one line per Iris call,
per GCS re-solve, per min-snap allocation QP, per obstacle of the grid.
The throttle is checked with a stand-in clock, and that library use prints
nothing (and the CLI each line once) in fresh interpreters.
"""

import contextlib
import logging
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

import quad_drake.planning.gcs as gcs_module
import quad_drake.planning.planner as planner_module
import quad_drake.trajectory.min_snap as min_snap_module
from quad_drake import progress
from quad_drake.planning import Bounds, Box, PlannerConfig, Tree, World, plan_path
from quad_drake.planning.gcs import GcsConfig, plan_gcs
from quad_drake.trajectory import plan_min_snap_trajectory

ROOT = Path(__file__).resolve().parents[1]


class _Lines(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.lines: list[str] = []

    def emit(self, record):
        self.lines.append(record.getMessage())

    def matching(self, text: str) -> list[str]:
        return [line for line in self.lines if text in line]


@contextlib.contextmanager
def _captured(handler=None):
    """The progress records of the block, in ``handler`` (a new _Lines by default)."""
    logger = logging.getLogger(progress.LOGGER_NAME)
    handler, level = handler or _Lines(), logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        yield handler
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


@pytest.fixture
def lines(monkeypatch):
    """Every progress record of the test; every step reports at once."""
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    monkeypatch.setattr(progress, "INTERVAL_S", 0.0)
    with _captured() as handler:
        yield handler


def _small_world() -> World:
    return World(
        bounds=Bounds(min=[0.0, 0.0, 0.0], max=[10.0, 8.0, 5.0]),
        trees=[
            Tree(x=3.0, y=3.0, radius=0.4, height=10.0),
            Tree(x=6.0, y=5.0, radius=0.3, height=3.0),
        ],
        boxes=[Box(center=[5.0, 2.0, 1.5], size=[1.0, 3.0, 3.0])],
    ).validate()


SMALL = dict(start=[0.5, 0.5, 0.0], goal=[9.0, 7.0, 2.0], vehicle_radius=0.3)


def test_each_gcs_region_and_re_solve_reports(lines, monkeypatch):
    iris_calls, solves = [], []
    iris, solve = gcs_module.Iris, gcs_module._solve_gcs

    def counted_iris(*args, **kwargs):
        region = iris(*args, **kwargs)
        iris_calls.append(region)
        return region

    def counted_solve(*args, **kwargs):
        solves.append(kwargs.get("acceleration"))
        return solve(*args, **kwargs)

    monkeypatch.setattr(gcs_module, "Iris", counted_iris)
    monkeypatch.setattr(gcs_module, "_solve_gcs", counted_solve)
    plan = plan_gcs(
        world=_small_world(),
        planner=PlannerConfig(resolution=0.25, safety_margin=0.1),
        max_speed=2.0,
        max_acceleration=1.5,
        config=GcsConfig(),
        **SMALL,
    )
    region_lines = lines.matching("regions (gcs.max_regions)")
    assert len(iris_calls) >= 2 and len(region_lines) == len(iris_calls)
    # The lines count the kept regions one by one; pruning then keeps some of them.
    kept = [int(line.split(": ")[1].split("/")[0]) for line in region_lines]
    outcome = [line.rsplit(" ", 1)[1] for line in region_lines]
    assert set(outcome) <= {"kept", "failed"}
    assert kept == list(np.cumsum([o == "kept" for o in outcome]))
    assert kept[-1] >= len(plan.regions) >= 2
    re_solves = lines.matching("re-solves with the acceleration bound")
    assert len(re_solves) == len([a for a in solves if a is not None]) >= 1
    assert [line.split(": ")[1].split(" ")[0] for line in re_solves] == [
        f"{k}/3" for k in range(1, len(re_solves) + 1)
    ]
    assert any(line.startswith("GCS solve over") and "done in" in line for line in lines.lines)


def test_each_min_snap_allocation_qp_reports(lines, monkeypatch):
    in_allocation, allocation_qps = [False], [0]
    allocate, solve = min_snap_module._allocate, min_snap_module.solve_min_snap

    def flagged(*args, **kwargs):
        in_allocation[0] = True
        try:
            return allocate(*args, **kwargs)
        finally:
            in_allocation[0] = False

    def counted(*args, **kwargs):
        allocation_qps[0] += in_allocation[0]
        return solve(*args, **kwargs)

    monkeypatch.setattr(min_snap_module, "_allocate", flagged)
    monkeypatch.setattr(min_snap_module, "solve_min_snap", counted)
    world = _small_world()
    plan = plan_path(world=world, config=PlannerConfig(resolution=0.25), **SMALL)
    assert len(plan.waypoints) >= 3  # two segments at least: the durations are searched
    trajectory = plan_min_snap_trajectory(
        plan, world, average_speed=2.0, max_acceleration=1.0, allocation_evaluations=30
    )
    qp_lines = lines.matching("QPs solved (snap time allocation")
    assert allocation_qps[0] >= 2 and len(qp_lines) == allocation_qps[0]
    assert [int(line.split(": ")[1].split(" ")[0]) for line in qp_lines] == sorted(
        int(line.split(": ")[1].split(" ")[0]) for line in qp_lines
    )
    assert trajectory.qp_solves > allocation_qps[0]  # the scaling QPs are not allocation
    assert f"min-snap trajectory through {len(plan.waypoints)} waypoints ..." in lines.lines


def test_the_grid_build_reports_each_obstacle_and_condensing_each_jump(lines):
    plan = plan_path(world=_small_world(), config=PlannerConfig(resolution=0.25), **SMALL)
    obstacle_lines = lines.matching(" obstacles")
    assert [line.split(": ")[-1] for line in obstacle_lines] == [
        f"{k}/3 obstacles" for k in (1, 2, 3)
    ]
    assert obstacle_lines[0].startswith("occupancy grid (41 x 33 x 21 = 2.84e+04 cells)")
    jumps = [line for line in lines.matching("-point raw path: ") if line.endswith(" points")]
    # One line per condensing jump: every waypoint after the start.
    assert len(jumps) == len(plan.waypoints) - 1
    assert jumps[-1].endswith(f"{len(plan.raw_path) - 1}/{len(plan.raw_path) - 1} points")


@pytest.mark.parametrize("large", [True, False])
def test_a_large_grid_search_is_announced_before_it_starts(monkeypatch, large):
    """skimage's Dijkstra holds the GIL, so a large search says so before it starts; a
    small one says nothing (delays as in use, a search that cannot be late)."""
    seen_at_search = []

    class Stop(Exception):
        pass

    def search(*args, **kwargs):
        seen_at_search.extend(handler.lines)
        raise Stop

    cells = 41 * 33 * 21
    monkeypatch.setattr(planner_module, "LARGE_SEARCH_CELLS", cells if large else cells + 1)
    monkeypatch.setitem(planner_module.SEARCHES, "dijkstra", search)
    monkeypatch.setattr(progress, "DELAY_S", 1e9)
    with _captured() as handler, pytest.raises(Stop):
        plan_path(world=_small_world(), config=PlannerConfig(resolution=0.25), **SMALL)
    announced = [f"grid search (dijkstra, 6-connected, 41 x 33 x 21 = {cells:.3g} cells) ..."]
    assert seen_at_search == (announced if large else [])
    assert handler.lines == seen_at_search  # an interrupted step does not say "done"


def test_gcs_steps_are_announced_before_iris_runs(monkeypatch):
    """Iris holds the GIL, so the region step says what it does before the first call
    (delays as in use: nothing else could speak)."""
    seen = []

    class Stop(Exception):
        pass

    def iris(*args, **kwargs):
        seen.extend(handler.lines)
        raise Stop

    monkeypatch.setattr(gcs_module, "Iris", iris)
    monkeypatch.setattr(progress, "DELAY_S", 1e9)
    with _captured() as handler, pytest.raises(Stop):
        plan_gcs(world=_small_world(), planner=PlannerConfig(resolution=0.25), **SMALL)
    assert len(seen) == 1 and seen[0].startswith("GCS regions (Iris) around the ")
    assert seen[0].endswith("-point grid path ...")


def test_throttle_and_delay(monkeypatch):
    """advance() reports only after DELAY_S and then at most every INTERVAL_S (clock
    stand-in; no watcher thread)."""
    now = [100.0]
    monkeypatch.setattr(progress.time, "monotonic", lambda: now[0])
    monkeypatch.setattr(
        progress.threading, "Thread", lambda **kwargs: type("T", (), {"start": lambda self: None})()
    )
    monkeypatch.setattr(progress, "DELAY_S", 2.0)
    monkeypatch.setattr(progress, "INTERVAL_S", 0.5)
    with _captured() as handler, progress.Step("work") as step:
        for t, k in ((0.0, 1), (1.9, 2), (2.0, 3), (2.3, 4), (2.5, 5), (2.9, 6), (3.0, 7)):
            now[0] = 100.0 + t
            step.advance(k, 7, "items")
        now[0] = 104.0
    assert handler.lines == [
        "work: 3/7 items",
        "work: 5/7 items",
        "work: 7/7 items",
        "work: done in 4.0 s",
    ]


def test_a_long_call_that_releases_the_gil_is_reported_while_it_runs(monkeypatch):
    """The watcher thread says "<what> ..." while the step still runs (here: waiting on an
    event that only that line sets; the timeout is a hang guard)."""
    monkeypatch.setattr(progress, "DELAY_S", 0.01)
    said = threading.Event()
    handler = _Lines()
    handler.emit = lambda record: (handler.lines.append(record.getMessage()), said.set())
    with _captured(handler), progress.Step("solving"):
        assert said.wait(60.0), "no progress line while the step ran"
        during = list(handler.lines)
    assert during == ["solving ..."]
    assert handler.lines[-1].startswith("solving: done in ")


_SCRIPT = """
import logging, sys
from quad_drake import progress
progress.DELAY_S = progress.INTERVAL_S = 0.0
if "root" in sys.argv:
    logging.basicConfig(level=logging.INFO, format="ROOT %(message)s")
if "cli" in sys.argv:
    progress.enable_cli_progress()
    progress.enable_cli_progress()
with progress.Step("step") as step:
    step.advance(1, 2, "things")
"""


@pytest.mark.parametrize(
    "mode, expected",
    [
        ((), []),
        (("cli",), ["  step ...", "  step: 1/2 things", "  step: done in"]),
        (("root", "cli"), ["  step ...", "  step: 1/2 things", "  step: done in"]),
    ],
)
def test_progress_prints_only_when_enabled_and_once(mode, expected):
    proc = subprocess.run(
        [sys.executable, "-c", _SCRIPT, *mode],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    got = proc.stderr.splitlines()
    assert len(got) == len(expected) and all(g.startswith(e) for g, e in zip(got, expected)), got
    assert proc.stdout == ""


def test_the_cli_enables_progress_first(monkeypatch):
    from quad_drake import cli

    calls = []

    def parser():
        calls.append("parser")
        raise SystemExit(0)

    monkeypatch.setattr(cli, "enable_cli_progress", lambda: calls.append("enabled"))
    monkeypatch.setattr(cli, "_build_parser", parser)
    with pytest.raises(SystemExit):
        cli.main(["--version"])
    assert calls == ["enabled", "parser"]
