"""The flight and campaign figures: what they draw, read from their matplotlib artists.

No pixel comparison: every check is on the figure objects (lines, patches,
legends, limits, ticks) against numbers written out here.
"""

import math

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgb
from matplotlib.patches import Polygon
from matplotlib.path import Path as MplPath
from pydrake.geometry.optimization import HPolyhedron

from quad_drake import mission
from quad_drake.campaign.summary import OUTCOME_COLORS, histogram_figure
from quad_drake.params import QuadrotorParams
from quad_drake.planning import Bounds, Tree, World
from quad_drake.scenario import load_scenario
from quad_drake.visualization import figures
from quad_drake.visualization.figures import Phases
from quad_drake.visualization.flight_figures import flight_figures
from quad_drake.visualization.path_figures import path_figures

T = np.linspace(0.0, 10.0, 1001)  # s
PHASES = Phases(waypoint_times=(4.0,), arrival=8.0)


def drawn(fig):
    """The figure after a draw, so that its layout (and every extent) is final."""
    FigureCanvasAgg(fig)
    fig.draw_without_rendering()
    return fig


def data_x_range(ax, artist) -> tuple[float, float]:
    box = artist.get_window_extent().transformed(ax.transData.inverted())
    return box.x0, box.x1


def assert_legends_clear_of_the_axes(fig):
    """Every legend lies outside every axes, so it hides no curve, limit or mark."""
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    assert legends, "the figure has no legend"
    for legend in legends:
        box = legend.get_window_extent()
        for ax in fig.axes:
            assert not box.overlaps(ax.get_window_extent()), (
                f"legend {box} overlaps the axes {ax.get_window_extent()}"
            )


def rotor_inputs():
    params = QuadrotorParams()
    # Four rotors carry the weight: 4 Kf w^2 = m g.
    hover = math.sqrt(params.mass * params.gravity / (4.0 * params.Kf))
    deviation = np.array([3.0 * np.sin(T + k) for k in range(4)])
    limits = (params.min_rotor_speed, params.max_rotor_speed)
    return params, hover, hover + deviation, deviation, limits


def test_rotor_speeds_are_deviations_from_hover_with_the_limits_in_view():
    params, hover, speeds, deviation, limits = rotor_inputs()
    fig = drawn(figures.rotor_speed_figure(T, speeds, limits, params.hover_rotor_speed(), PHASES))
    top, zoom = fig.axes
    low, high = limits[0] - hover, limits[1] - hover  # about -204 and +56 rad/s
    for ax in (top, zoom):
        rotors = {
            line.get_label(): line
            for line in ax.get_lines()
            if line.get_label().startswith("rotor ")
        }
        for k in range(4):
            np.testing.assert_allclose(
                rotors[f"rotor {k + 1}"].get_ydata(), deviation[k], atol=1e-9
            )
    y0, y1 = top.get_ylim()
    assert y0 < low and y1 > high, (top.get_ylim(), low, high)
    drawn_limits = sorted(
        line.get_ydata()[0] for line in top.get_lines() if line.get_linestyle() == "-."
    )
    assert drawn_limits == pytest.approx([low, high])
    assert f"{hover:.1f} rad/s" in top.get_title()
    # The zoom shows the deviations large: they span most of its height.
    z0, z1 = zoom.get_ylim()
    assert np.ptp(deviation) > 0.6 * (z1 - z0), (zoom.get_ylim(), np.ptp(deviation))
    assert_legends_clear_of_the_axes(fig)


def time_figures(phases):
    t = T
    state = np.zeros((12, t.size))
    state[0] = np.minimum(t, 8.0)
    reference = np.zeros((9, t.size))
    _, _, speeds, _, limits = rotor_inputs()
    return {
        "position": figures.position_figure(t, state, reference, phases),
        "attitude": figures.attitude_figure(t, state, np.zeros((3, t.size)), phases),
        "tracking error": figures.tracking_error_figure(t, state, reference, phases),
        "rotors": figures.rotor_speed_figure(t, speeds, limits, 203.7, phases),
    }


@pytest.mark.parametrize("name", ["position", "attitude", "tracking error", "rotors"])
def test_arrival_and_hover_are_marked_on_every_panel(name):
    fig = drawn(time_figures(PHASES)[name])
    for ax in fig.axes:
        vertical = [
            line.get_xdata()[0] for line in ax.get_lines() if len(set(line.get_xdata())) == 1
        ]
        assert sorted(vertical) == [4.0, 8.0], vertical  # the waypoint, the arrival
        spans = [data_x_range(ax, p) for p in ax.patches]
        assert [s for s in spans if s == pytest.approx((8.0, 10.0), abs=1e-6)], spans
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("arrival" in label and "t = 8 s" in label for label in labels), labels
    assert any("hover" in label and "(2 s)" in label for label in labels), labels
    assert any("waypoint" in label for label in labels), labels
    assert_legends_clear_of_the_axes(fig)


def test_without_phases_nothing_is_marked():
    fig = time_figures(None)["position"]
    ax = fig.axes[0]
    assert not ax.patches and all(len(set(line.get_xdata())) > 1 for line in ax.get_lines())


# ---- GCS regions in the top view --------------------------------------------------------


def test_top_view_draws_each_region_as_its_xy_projection():
    world = World(
        bounds=Bounds([0, 0, 0], [10, 6, 4]), trees=[Tree(x=5.0, y=3.0, radius=0.5, height=10.0)]
    )
    box = HPolyhedron.MakeBox([0.5, 1.0, 0.0], [3.0, 5.0, 2.0])
    # The simplex with vertices 0, (2, 0, 0), (0, 2, 0), (0, 0, 2), shifted by (6, 1, 1):
    # its top view is the triangle (6, 1), (8, 1), (6, 3).
    a = np.array([[-1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0], [1.0, 1.0, 1.0]])
    shift = np.array([6.0, 1.0, 1.0])
    simplex = HPolyhedron(a, np.array([0.0, 0.0, 0.0, 2.0]) + a @ shift)
    top, _ = path_figures(world, raw_path=[[1, 2, 1], [7, 1.5, 1.5]], regions=[box, simplex])
    polygons = [p for p in top.axes[0].patches if isinstance(p, Polygon)]
    assert len(polygons) == 2
    expected = [
        {(0.5, 1.0), (3.0, 1.0), (3.0, 5.0), (0.5, 5.0)},
        {(6.0, 1.0), (8.0, 1.0), (6.0, 3.0)},
    ]
    for polygon, corners in zip(polygons, expected):
        xy = polygon.get_xy()
        drawn_corners = {(round(x, 9) + 0.0, round(y, 9) + 0.0) for x, y in xy}
        assert drawn_corners == corners
    labels = [t.get_text() for t in top.legends[0].get_texts()]
    assert "2 convex free regions (x-y projection)" in labels, labels


# ---- a tiny GCS flight: the figures mission.write_outputs saves --------------------------

TINY = """
world:
  bounds: {min: [-1, -1, 0], max: [6, 6, 4]}
  trees: [{x: 2.5, y: 2.0, radius: 0.3, height: 5}]
start: [0, 0, 0]
goal: [5, 4, 2]
hold_time: 1.5
planner: {kind: gcs}
"""


@pytest.fixture(scope="module")
def tiny_gcs_flight(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    path.write_text(TINY)
    result = mission.fly(load_scenario(path))
    return result, {name: drawn(fig) for name, fig in flight_figures(result).items()}


def test_flight_figures_mark_the_arrival_at_the_flight_time(tiny_gcs_flight):
    result, figs = tiny_gcs_flight
    arrival = result.metrics["flight_time_s"]
    end = result.logs.time[-1]
    assert end - arrival == pytest.approx(1.5, abs=0.011)  # the scenario's hold_time
    for name in ("fig5", "fig6", "tracking_error", "rotor_speeds"):
        for ax in figs[name].axes:
            vertical = {
                line.get_xdata()[0] for line in ax.get_lines() if len(set(line.get_xdata())) == 1
            }
            assert max(vertical) == pytest.approx(arrival, abs=1e-9), (name, vertical)
            spans = [data_x_range(ax, p) for p in ax.patches]
            assert [s for s in spans if s == pytest.approx((arrival, end), abs=1e-6)], spans
    v = result.scenario.vehicle
    hover = math.sqrt(v.mass * v.gravity / (4.0 * v.Kf))
    assert f"{hover:.1f} rad/s" in figs["rotor_speeds"].axes[0].get_title()


def test_gcs_top_view_holds_every_region_around_its_seed(tiny_gcs_flight):
    result, figs = tiny_gcs_flight
    plan = result.plan
    polygons = [p for p in figs["fig3_top"].axes[0].patches if isinstance(p, Polygon)]
    assert len(polygons) == len(plan.regions) >= 2
    lo, hi = result.scenario.world.bounds.min, result.scenario.world.bounds.max
    for polygon, seed in zip(polygons, plan.seeds):
        xy = polygon.get_xy()
        assert MplPath(xy).contains_point(seed[:2]), (seed, xy)
        assert np.all(xy >= np.asarray(lo[:2]) - 1e-6) and np.all(xy <= np.asarray(hi[:2]) + 1e-6)
    flown = [p for p in figs["fig4_top"].axes[0].patches if isinstance(p, Polygon)]
    assert not flown, "the regions belong to the plan's figure, not the flight's"


# ---- campaign histograms -----------------------------------------------------------------


def campaign_row(run, success, max_error, final, reason=""):
    no_path = reason == "no_path"
    outcome = "ok" if success else ("no_path" if no_path else "failed")
    return dict(
        run=run,
        seed=run,
        outcome=outcome,
        success=success,
        collision=None if no_path else False,
        max_error_m=None if no_path else max_error,
        final_error_m=final,
        min_clearance_m=None if no_path else 0.2 + 0.01 * run,
        max_tilt_deg=None if no_path else 5.0 + run,
        saturation_time_s=0.0,
        wall_time_s=1.0,
        failure_reason=reason,
    )


ROWS = [
    campaign_row(0, True, 0.010, 0.001),
    campaign_row(1, True, 0.011, 0.0012),
    campaign_row(2, True, 0.012, 0.0011),
    campaign_row(3, False, 0.050, 0.2, "not converged (20 cm)"),
    campaign_row(4, False, 0.080, None, "diverged"),
    campaign_row(5, False, None, None, "no_path"),
]


def test_histograms_count_runs_in_integers_coloured_by_outcome():
    fig = drawn(histogram_figure(ROWS))
    keys = ("max_error_m", "final_error_m", "min_clearance_m", "max_tilt_deg")
    for ax, key in zip(fig.axes, keys):
        y0, y1 = ax.get_ylim()
        ticks = [t for t in ax.get_yticks() if y0 <= t <= y1]
        assert len(ticks) >= 2 and all(float(t).is_integer() for t in ticks), (key, ticks)
        successes, failures = ax.containers  # stacked: successes below, failures on top
        for bars, outcome, success in ((successes, "success", True), (failures, "failure", False)):
            expected = sum(1 for r in ROWS if r[key] is not None and r["success"] == success)
            heights = [p.get_height() for p in bars.patches]
            assert sum(heights) == expected, (key, outcome, heights)
            for p in bars.patches:
                assert p.get_facecolor()[:3] == pytest.approx(to_rgb(OUTCOME_COLORS[outcome]))
        for below, above in zip(successes.patches, failures.patches):
            assert above.get_y() == pytest.approx(below.get_height())
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "successful runs" in labels and "failed runs" in labels, labels
    assert "3 of 5 flown succeeded" in fig.get_suptitle()
