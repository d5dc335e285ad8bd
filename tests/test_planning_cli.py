"""``quad-drake plan`` (quad_drake.planning.cli): report, JSON, figures, errors."""

import argparse
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from quad_drake.planning import cli, plan_path
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.visualization.path_figures import save_figure, save_path_figures

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

SMALL = """
world:
  bounds: {min: [0, 0, 0], max: [10, 6, 4]}
  trees: [{x: 5, y: 3, radius: 0.5, height: 10}]
  boxes: [{center: [2, 5, 1], size: [1, 1, 2]}]
start: [1, 3, 1]
goal: [9, 3, 2]
planner: {resolution: 0.25, connectivity: 26, safety_margin: 0.1}
trajectory: {average_speed: 2.0, max_acceleration: 1.0}
"""


def parse(argv):
    return cli.configure_parser(argparse.ArgumentParser()).parse_args(argv)


def test_json_report_of_the_bundled_scenario(capsys):
    assert cli.run(parse(["--json"])) == 0
    report = json.loads(capsys.readouterr().out)
    s = load_scenario(bundled_scenario_path())
    plan = plan_path(s)
    assert report["grid_shape"] == [151, 116, 61]
    assert report["raw_length_m"] == pytest.approx(plan.raw_length)
    assert report["condensed_length_m"] == pytest.approx(plan.condensed_length)
    assert report["reduction_percent"] == pytest.approx(plan.reduction_percent)
    np.testing.assert_allclose(report["waypoints"], plan.waypoints)
    segments = report["trajectory"]["segments"]
    assert len(segments) == len(plan.waypoints) - 1
    assert report["total_flight_time_s"] == pytest.approx(sum(x["duration_s"] for x in segments))
    for x in segments:
        assert x["peak_acceleration_m_s2"] <= s.trajectory.max_acceleration
        assert x["average_speed_m_s"] == pytest.approx(x["length_m"] / x["duration_s"])
    assert report["straight_line_blocked"] is True
    assert report["planning_time_s"] > 0


def test_text_report_and_figures(tmp_path, capsys):
    scenario = tmp_path / "small.yaml"
    scenario.write_text(SMALL)
    out = tmp_path / "out"
    assert (
        cli.run(
            parse([str(scenario), "--resolution", "0.5", "--connectivity", "6", "--out", str(out)])
        )
        == 0
    )
    text = capsys.readouterr().out
    for needle in (
        "grid: 21 x 13 x 9",
        "0.5 m, 6-connected",
        "planning time:",
        "raw Dijkstra path:",
        "condensed path:",
        "% shorter",
        "waypoints [m]:",
        "total flight time:",
        "reductions",
    ):
        assert needle in text, f"report lacks {needle!r}:\n{text}"
    for name in ("path_top.png", "path_3d.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000, f"{name} is not a PNG"
    report = json.loads((out / "plan.json").read_text())
    assert report["connectivity"] == 6 and report["resolution_m"] == 0.5
    assert not [f for f in os.listdir(out) if f.startswith(".")], "temporary files left behind"


@pytest.mark.parametrize(
    "argv_tail, message",
    [
        (["--resolution", "-0.2"], "planner.resolution = -0.2: must be > 0"),
        (["--resolution", "0"], "planner.resolution = 0.0: must be > 0"),
    ],
)
def test_bad_override_is_one_line_exit_2(tmp_path, capsys, argv_tail, message):
    scenario = tmp_path / "small.yaml"
    scenario.write_text(SMALL)
    assert cli.run(parse([str(scenario)] + argv_tail)) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_bad_files_are_one_line_exit_2(tmp_path, capsys):
    missing = tmp_path / "missing.yaml"
    assert cli.run(parse([str(missing)])) == 2
    assert "config file not found" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text(SMALL + "colour: green\n")
    assert cli.run(parse([str(bad)])) == 2
    assert "unknown field 'colour'" in capsys.readouterr().err
    inside = tmp_path / "inside.yaml"
    inside.write_text(SMALL.replace("start: [1, 3, 1]", "start: [5, 3, 1]"))
    assert cli.run(parse([str(inside)])) == 2
    assert "start (5, 3, 1) is inside obstacle trees[0]" in capsys.readouterr().err
    wall = tmp_path / "wall.yaml"
    trees = ", ".join(
        f"{{x: 5, y: {y:.1f}, radius: 0.3, height: 10}}" for y in np.arange(-0.2, 6.3, 0.6)
    )
    wall.write_text(
        SMALL.replace("trees: [{x: 5, y: 3, radius: 0.5, height: 10}]", f"trees: [{trees}]")
    )
    assert cli.run(parse([str(wall)])) == 2
    assert "no collision-free path" in capsys.readouterr().err


@pytest.mark.slow
def test_python_dash_m_entry_point(tmp_path):
    scenario = tmp_path / "small.yaml"
    scenario.write_text(SMALL)
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run(
        [sys.executable, "-m", "quad_drake.planning.cli", str(scenario), "--json"],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["connectivity"] == 26


def test_save_figure_is_atomic_and_flown_path_is_drawn(tmp_path):
    s = load_scenario(tmp_path_yaml(tmp_path))
    plan = plan_path(s)
    flown = plan.waypoints + 0.05
    files = save_path_figures(
        s.world,
        tmp_path / "figs",
        raw_path=plan.raw_path,
        waypoints=plan.waypoints,
        flown_path=flown,
        inflation=plan.inflation,
        prefix="fig4",
    )
    assert sorted(p.name for p in files.values()) == ["fig4_3d.png", "fig4_top.png"]
    before = files["top"].read_bytes()
    # A failing save leaves the old file intact and no temporary file.
    from matplotlib.figure import Figure

    class Boom(Figure):
        def savefig(self, *args, **kwargs):
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        save_figure(Boom(), files["top"])
    assert files["top"].read_bytes() == before
    assert sorted(os.listdir(tmp_path / "figs")) == ["fig4_3d.png", "fig4_top.png"]


def tmp_path_yaml(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    return path


def test_figures_explain_themselves():
    """Every drawn kind of element has a legend entry; the top view states the altitudes."""
    from matplotlib.figure import Figure

    from quad_drake.planning import Bounds, Box, Tree, World
    from quad_drake.visualization import figures
    from quad_drake.visualization.path_figures import path_figures

    world = World(
        bounds=Bounds([0, 0, 0], [10, 6, 4]),
        trees=[Tree(x=5.0, y=3.0, radius=0.5, height=10.0)],
        boxes=[Box([2.0, 4.5, 1.0], [1.0, 1.0, 2.0])],
    )
    waypoints = np.array([[0.5, 0.5, 1.0], [5.0, 5.2, 2.5], [9.5, 5.5, 3.0]])
    top, fig3d = path_figures(
        world, raw_path=waypoints, waypoints=waypoints, flown_path=waypoints, inflation=0.4
    )
    labels = [t.get_text() for t in top.legends[0].get_texts()]
    for expected in (
        "tree trunks",
        "boxes",
        "inflated by 0.4 m",
        "raw path",
        "condensed path",
        "flown path",
        "waypoints",
        "map bounds",
    ):
        assert any(expected in label for label in labels), (expected, labels)
    notes = [t.get_text() for t in top.axes[0].texts]
    assert {"1 m", "2.5 m", "3 m"} <= set(notes) and "top 2 m" in notes, notes
    labels3d = [t.get_text() for t in fig3d.axes[0].get_legend().get_texts()]
    assert "tree trunks" in labels3d and "boxes" in labels3d, labels3d

    # Time plots: the reference is drawn above the flown signal, waypoints are marked.
    t = np.linspace(0, 4, 50)
    fig = figures.position_figure(
        t, np.zeros((12, 50)), np.zeros((9, 50)), figures.Phases(waypoint_times=(1.5, 3.0))
    )
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    flown, reference = lines["flown"], lines["reference"]
    assert reference.get_zorder() > flown.get_zorder() and reference.get_linestyle() == "--"
    marks = [line for line in ax.get_lines() if line.get_xdata()[0] in (1.5, 3.0)]
    assert len(marks) == 2


@pytest.mark.parametrize("option", ["--planner=gcs", "--trajectory=min_snap"])
def test_peer_plans_report_what_they_planned(tmp_path, capsys, option):
    """plan --planner gcs / --trajectory min_snap on a small world: the report is the peer's,
    its figures are written, and the text names the checked clearance."""
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    out = tmp_path / "out"
    assert cli.run(parse([str(path), option, "--out", str(out)])) == 0
    text = capsys.readouterr().out
    assert "checked clearance" in text and "-0.000" not in text
    report = json.loads((out / "plan.json").read_text())
    margin = 0.1  # SMALL's planner.safety_margin: the clearances reported are beyond the radius
    if option == "--planner=gcs":
        assert report["planner"] == "gcs" and report["trajectory"] == {"kind": "gcs"}
        assert report["clearance_m"] >= margin - 1e-9
        assert "GCS:" in text
        duration = report["total_duration_s"]
    else:
        assert report["trajectory"]["inserted_waypoints"] >= 0
        assert report["trajectory"]["clearance_m"] >= margin - 1e-9
        assert "minimum snap" in text
        duration = report["trajectory"]["total_duration_s"]
    assert report["total_flight_time_s"] == pytest.approx(duration)
    assert (out / "path_top.png").read_bytes().startswith(PNG_SIGNATURE)


def test_gcs_plan_top_view_draws_its_regions(tmp_path, monkeypatch):
    """plan --planner gcs --out: the top view holds one polygon per region of the plan."""
    from matplotlib.patches import Polygon

    from quad_drake.visualization import path_figures as module

    saved, save = {}, module.save_figure

    def keep(fig, path, **kw):
        saved[os.path.basename(path)] = fig
        return save(fig, path, **kw)

    monkeypatch.setattr(module, "save_figure", keep)
    path = tmp_path / "small.yaml"
    path.write_text(SMALL)
    out = tmp_path / "out"
    assert cli.run(parse([str(path), "--planner=gcs", "--out", str(out)])) == 0
    regions = json.loads((out / "plan.json").read_text())["num_regions"]
    polygons = [p for p in saved["path_top.png"].axes[0].patches if isinstance(p, Polygon)]
    assert len(polygons) == regions >= 2
