"""The paper's Fig. 3 (and Fig. 4): obstacles, raw Dijkstra path, condensed path.

Two views, drawn with matplotlib's object API on ``matplotlib.figure.Figure``
(rendered by Agg; pyplot and its global backend are not touched):

* top view (x-y): trunks as filled circles and boxes as rectangles, each with
  its inflated outline dashed (when ``inflation`` is given), map bounds, raw path (thin),
  condensed path (thick) with the waypoints as stars, optional flown path, and
  optional convex regions (a GCS plan's, as their x-y projections);
* 3-D view: trunks as cylinders, boxes as cuboids, the same paths.

Files are written atomically: to a temporary file in the target directory,
then ``os.replace`` onto the final name, so a reader never sees half a PNG.
Coordinates are in metres.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyBboxPatch, Patch, Polygon, Rectangle
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from quad_drake.visualization.figures import save_figure

__all__ = [
    "draw_top_view",
    "draw_3d_view",
    "path_figures",
    "save_figure",
    "save_path_figures",
    "convex_hull_2d",
    "region_outline",
]

RAW_STYLE = dict(color="0.45", lw=0.9, label="Dijkstra raw path")
CONDENSED_STYLE = dict(color="tab:blue", lw=2.2, label="condensed path")
FLOWN_STYLE = dict(color="tab:red", lw=1.4, label="flown path")
STAR_STYLE = dict(
    marker="*", s=170, color="tab:blue", edgecolor="navy", zorder=5, label="waypoints"
)
TREE_COLOR = "#6b4f2a"
BOX_COLOR = "#8c8c8c"
# Translucent fill, opaque outline: overlapping regions stay apart.
REGION_STYLE = dict(facecolor=(0.09, 0.75, 0.81, 0.10), edgecolor="teal", lw=0.9, zorder=1)


def _raw_style(label: str | None) -> dict:
    return RAW_STYLE if label is None else dict(RAW_STYLE, label=label)


def _points(p):
    return None if p is None else np.asarray(p, dtype=float).reshape(-1, 3)


def convex_hull_2d(points) -> np.ndarray:
    """(M, 2) vertices of the convex hull of (N, 2) points, counter-clockwise
    (Andrew's monotone chain; collinear points dropped)."""
    pts = sorted(set(map(tuple, np.asarray(points, float).reshape(-1, 2))))
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq):
        chain = []
        for p in seq:
            while (
                len(chain) >= 2
                and (
                    (chain[-1][0] - chain[-2][0]) * (p[1] - chain[-2][1])
                    - (chain[-1][1] - chain[-2][1]) * (p[0] - chain[-2][0])
                )
                <= 0
            ):
                chain.pop()
            chain.append(p)
        return chain[:-1]

    return np.array(half(pts) + half(reversed(pts)))


def region_outline(region) -> np.ndarray:
    """(M, 2) x-y outline [m] of a bounded 3-D convex region (an HPolyhedron): the
    convex hull of its vertices projected on the x-y plane, i.e. its top view."""
    from pydrake.geometry.optimization import VPolytope

    return convex_hull_2d(VPolytope(region).vertices()[:2].T)


def draw_top_view(
    ax,
    world,
    *,
    raw_path=None,
    waypoints=None,
    flown_path=None,
    inflation: float | None = None,
    start=None,
    goal=None,
    raw_label: str | None = None,
    regions=(),
) -> None:
    """Draws the x-y view on a 2-D Axes; paths are (N, 3) arrays [m].

    raw_label: the legend entry of ``raw_path`` (default: the Dijkstra raw path).
    regions: bounded 3-D convex regions (HPolyhedron), each drawn as the
    translucent polygon of its x-y projection, under the obstacles.
    """
    lo, hi = np.asarray(world.bounds.min, float), np.asarray(world.bounds.max, float)
    for k, region in enumerate(regions):
        ax.add_patch(
            Polygon(
                region_outline(region),
                closed=True,
                **REGION_STYLE,
                label=(f"{len(regions)} convex free regions (x-y projection)" if k == 0 else None),
            )
        )
    ax.add_patch(
        Rectangle((lo[0], lo[1]), *(hi - lo)[:2], fill=False, ec="k", lw=1.0, label="map bounds")
    )
    inflated_label = (
        f"obstacles inflated by {inflation:.3g} m (vehicle radius + margin)" if inflation else None
    )
    for k, tree in enumerate(world.trees):
        ax.add_patch(
            Circle(
                (tree.x, tree.y),
                tree.radius,
                color=TREE_COLOR,
                zorder=2,
                label="tree trunks" if k == 0 else None,
            )
        )
        if inflation:
            ax.add_patch(
                Circle(
                    (tree.x, tree.y),
                    tree.radius + inflation,
                    fill=False,
                    ec=TREE_COLOR,
                    ls="--",
                    lw=0.6,
                    zorder=2,
                    label=inflated_label if k == 0 else None,
                )
            )
    for k, box in enumerate(world.boxes):
        c, s = np.asarray(box.center, float), np.asarray(box.size, float)
        top = c[2] + s[2] / 2
        ax.add_patch(
            Rectangle(
                c[:2] - s[:2] / 2,
                s[0],
                s[1],
                color=BOX_COLOR,
                zorder=2,
                label="boxes (label: top height)" if k == 0 else None,
            )
        )
        ax.annotate(
            f"top {top:.3g} m", c[:2], ha="center", va="center", fontsize=7, color="w", zorder=3
        )
        if inflation:
            # The inflated box seen from above: the rectangle grown by a disc
            # (rounded corners of radius ``inflation``).
            ax.add_patch(
                FancyBboxPatch(
                    c[:2] - s[:2] / 2,
                    s[0],
                    s[1],
                    boxstyle=f"round,pad={inflation}",
                    fill=False,
                    ec=BOX_COLOR,
                    ls="--",
                    lw=0.6,
                    zorder=2,
                    label=(inflated_label if not world.trees and k == 0 else None),
                )
            )
    raw, wp, flown = _points(raw_path), _points(waypoints), _points(flown_path)
    if raw is not None:
        ax.plot(raw[:, 0], raw[:, 1], **_raw_style(raw_label))
    if wp is not None:
        ax.plot(wp[:, 0], wp[:, 1], **CONDENSED_STYLE)
        ax.scatter(wp[:, 0], wp[:, 1], **{**STAR_STYLE, "label": "waypoints (label: altitude)"})
        # The top view hides the altitude: each waypoint says its z.
        for x, y, z in wp:
            ax.annotate(
                f"{z:.3g} m",
                (x, y),
                textcoords="offset points",
                xytext=(6, 5),
                fontsize=7,
                color="navy",
                zorder=6,
            )
    if flown is not None:
        ax.plot(flown[:, 0], flown[:, 1], **FLOWN_STYLE)
    for label, p, marker in (("start", start, "o"), ("goal", goal, "s")):
        if p is not None:
            ax.plot(p[0], p[1], marker, color="k", ms=7, zorder=6)
            ax.annotate(label, (p[0], p[1]), textcoords="offset points", xytext=(6, -12))
    ax.set_xlim(lo[0] - 0.5, hi[0] + 0.5)
    ax.set_ylim(lo[1] - 0.5, hi[1] + 0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3)


def _cylinder(ax, x, y, r, h, z_max, n=20):
    theta = np.linspace(0, 2 * np.pi, n)
    z = np.array([0.0, min(h, z_max)])
    tt, zz = np.meshgrid(theta, z)
    ax.plot_surface(
        x + r * np.cos(tt),
        y + r * np.sin(tt),
        zz,
        color=TREE_COLOR,
        alpha=0.45,
        linewidth=0,
        shade=True,
        zorder=1,
    )


def _cuboid(ax, center, size):
    c, h = np.asarray(center, float), np.asarray(size, float) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    v = c + corners * h
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    ax.add_collection3d(
        Poly3DCollection(
            [v[f] for f in faces],
            facecolor=BOX_COLOR,
            edgecolor="0.3",
            alpha=0.45,
            lw=0.4,
            zorder=1,
        )
    )


def draw_3d_view(
    ax,
    world,
    *,
    raw_path=None,
    waypoints=None,
    flown_path=None,
    start=None,
    goal=None,
    raw_label: str | None = None,
) -> None:
    """Draws the 3-D view on an Axes3D; trunks are clipped at the map top.

    Paths are drawn above the obstacles (fixed z-order instead of matplotlib's
    depth sorting, which hides thin lines behind the cylinders).
    """
    ax.computed_zorder = False
    lo, hi = np.asarray(world.bounds.min, float), np.asarray(world.bounds.max, float)
    for tree in world.trees:
        _cylinder(ax, tree.x, tree.y, tree.radius, tree.height, hi[2])
    for box in world.boxes:
        _cuboid(ax, box.center, box.size)
    raw, wp, flown = _points(raw_path), _points(waypoints), _points(flown_path)
    if raw is not None:
        ax.plot(raw[:, 0], raw[:, 1], raw[:, 2], zorder=10, **_raw_style(raw_label))
    if wp is not None:
        ax.plot(wp[:, 0], wp[:, 1], wp[:, 2], zorder=11, **CONDENSED_STYLE)
        ax.scatter(wp[:, 0], wp[:, 1], wp[:, 2], depthshade=False, **{**STAR_STYLE, "zorder": 13})
    if flown is not None:
        ax.plot(flown[:, 0], flown[:, 1], flown[:, 2], zorder=12, **FLOWN_STYLE)
    for p in (start, goal):
        if p is not None:
            ax.scatter([p[0]], [p[1]], [p[2]], color="k", s=30, zorder=14)
    # Surfaces make no legend entries: proxies name the obstacles.
    proxies = [Patch(color=TREE_COLOR, alpha=0.45, label="tree trunks")] if world.trees else []
    if world.boxes:
        proxies.append(Patch(color=BOX_COLOR, alpha=0.45, label="boxes"))
    ax.legend(handles=[*ax.get_legend_handles_labels()[0], *proxies], loc="upper left", fontsize=8)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=28, azim=-125)


def path_figures(
    world,
    *,
    raw_path=None,
    waypoints=None,
    flown_path=None,
    inflation: float | None = None,
    start=None,
    goal=None,
    title: str | None = None,
    raw_label: str | None = None,
    regions=(),
) -> tuple[Figure, Figure]:
    """(top-view figure, 3-D figure) of the world and the given paths [m].

    ``start``/``goal`` default to the first/last point of the condensed (or
    raw) path; ``regions`` (convex HPolyhedra) are drawn in the top view only.
    """
    ref = _points(waypoints) if waypoints is not None else _points(raw_path)
    if ref is not None:
        start = ref[0] if start is None else start
        goal = ref[-1] if goal is None else goal
    top = Figure(figsize=(8.0, 7.4), layout="constrained")
    ax = top.add_subplot()
    draw_top_view(
        ax,
        world,
        raw_path=raw_path,
        waypoints=waypoints,
        flown_path=flown_path,
        inflation=inflation,
        start=start,
        goal=goal,
        raw_label=raw_label,
        regions=regions,
    )
    # Below the map, where it hides no obstacle.
    top.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=3, fontsize=8)
    ax.set_title((title + ": " if title else "") + "top view")
    fig3d = Figure(figsize=(9.0, 7.0), layout="constrained")
    ax3 = fig3d.add_subplot(projection="3d")
    draw_3d_view(
        ax3,
        world,
        raw_path=raw_path,
        waypoints=waypoints,
        flown_path=flown_path,
        start=start,
        goal=goal,
        raw_label=raw_label,
    )
    ax3.set_title((title + ": " if title else "") + "3-D view")
    return top, fig3d


def save_path_figures(
    world,
    out_dir: str | os.PathLike,
    *,
    raw_path=None,
    waypoints=None,
    flown_path=None,
    inflation: float | None = None,
    start=None,
    goal=None,
    prefix: str = "path",
    title: str | None = None,
    dpi: int = 120,
    raw_label: str | None = None,
    regions=(),
) -> dict[str, Path]:
    """Writes ``{prefix}_top.png`` and ``{prefix}_3d.png`` into ``out_dir``.

    Returns {"top": path, "3d": path}.
    """
    top, fig3d = path_figures(
        world,
        raw_path=raw_path,
        waypoints=waypoints,
        flown_path=flown_path,
        inflation=inflation,
        start=start,
        goal=goal,
        title=title,
        raw_label=raw_label,
        regions=regions,
    )
    out = Path(out_dir)
    return {
        "top": save_figure(top, out / f"{prefix}_top.png", dpi=dpi),
        "3d": save_figure(fig3d, out / f"{prefix}_3d.png", dpi=dpi),
    }
