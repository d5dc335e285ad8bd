"""Time-response figures of a flight (the paper's Figs. 5 and 6, tracking error, rotors).

Figures are plain matplotlib ``Figure`` objects (no pyplot), so drawing them
neither needs a display nor changes the caller's matplotlib backend. Every
time plot marks the flight's phases (:class:`Phases`): the waypoint times,
the arrival (the trajectory's end) and the hover at the goal that follows;
its legend sits below the axes, where it hides no curve.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from quad_drake.atomic import atomic_path

__all__ = [
    "Phases",
    "save_figure",
    "position_figure",
    "attitude_figure",
    "tracking_error_figure",
    "rotor_speed_figure",
]

# Purple: a colour none of the plotted signals (tab:blue, orange, green, red) has.
ARRIVAL_STYLE: dict[str, Any] = dict(color="tab:purple", ls="-", lw=1.3, zorder=1)
HOVER_STYLE: dict[str, Any] = dict(color="tab:purple", alpha=0.10, lw=0, zorder=0)
WAYPOINT_STYLE: dict[str, Any] = dict(color="0.55", ls=":", lw=0.9, zorder=0)
LIMIT_STYLE: dict[str, Any] = dict(color="r", ls="-.", lw=1.0)


@dataclass(frozen=True)
class Phases:
    """When the flight's phases change [s].

    waypoint_times: the trajectory's inner segment boundaries (waypoints reached);
    arrival: the trajectory's end, where the reference reaches the goal and the
    hover at the goal (the hold) begins; it lasts to the end of the logs.
    """

    waypoint_times: tuple = ()
    arrival: float | None = None


def save_figure(fig: Figure, path, *, dpi: int = 120) -> Path:
    """Saves a matplotlib figure atomically (format from the suffix); returns the path."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    return Path(path)


def _min_span(ax, span: float) -> None:
    """Widens the y axis to at least ``span`` so that round-off noise is not magnified."""
    lo, hi = ax.get_ylim()
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - span / 2, mid + span / 2)


def _subplots(rows: int, height: float):
    fig = Figure(figsize=(8, height), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, 1, sharex=True))
    return fig, axes


def _mark_phases(axes, phases: Phases | None, t_end: float) -> list:
    """Waypoint times (dotted), arrival (solid) and the hover span (shaded) on every
    axes; returns the legend handles of what was drawn."""
    if phases is None:
        return []
    handles: list[Artist] = []
    for ax in axes:
        for t in phases.waypoint_times:
            ax.axvline(t, **WAYPOINT_STYLE)
        if phases.arrival is not None:
            ax.axvline(phases.arrival, **ARRIVAL_STYLE)
            if t_end > phases.arrival:
                ax.axvspan(phases.arrival, t_end, **HOVER_STYLE)
    if len(phases.waypoint_times):
        handles.append(Line2D([], [], **WAYPOINT_STYLE, label="waypoint reached"))
    if phases.arrival is not None:
        handles.append(
            Line2D(
                [],
                [],
                **ARRIVAL_STYLE,
                label=f"arrival (trajectory end, t = {phases.arrival:.4g} s)",
            )
        )
        if t_end > phases.arrival:
            handles.append(
                Patch(**HOVER_STYLE, label=f"hover at the goal ({t_end - phases.arrival:.3g} s)")
            )
    return handles


def _legend_below(fig: Figure, handles: list) -> None:
    """One legend for the figure, below the axes (it hides no curve and no limit)."""
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 4), fontsize=8)


def _against_reference(time, signals, references, names, unit, min_span, title, phases) -> Figure:
    """One panel per signal with its reference; y span >= min_span.

    The flown signal is a wide translucent band and the reference a thin
    dashed line on top of it, so that both stay visible where they coincide.
    """
    fig, axes = _subplots(len(names), 7.0)
    handles = _mark_phases(axes, phases, float(time[-1]))
    for ax, signal, reference, name in zip(axes, signals, references, names):
        (flown,) = ax.plot(time, signal, color="tab:blue", lw=3.0, alpha=0.55, label="flown")
        (ref,) = ax.plot(time, reference, "k--", lw=1.0, zorder=3, label="reference")
        ax.set_ylabel(f"{name} [{unit}]")
        _min_span(ax, min_span)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time [s]")
    _legend_below(fig, [flown, ref, *handles])
    return fig


def position_figure(time, state, reference, phases: Phases | None = None) -> Figure:
    """Fig. 5: x, y, z against the reference [m] over time [s]."""
    return _against_reference(
        time,
        state[:3],
        reference[:3],
        ("x", "y", "z"),
        "m",
        0.1,
        "Fig. 5 position response",
        phases,
    )


def attitude_figure(time, state, attitude_reference, phases: Phases | None = None) -> Figure:
    """Fig. 6: roll, pitch, yaw against the controller's attitude reference [deg]."""
    return _against_reference(
        time,
        np.degrees(state[3:6]),
        np.degrees(attitude_reference),
        ("roll", "pitch", "yaw"),
        "deg",
        1.0,
        "Fig. 6 attitude response",
        phases,
    )


def tracking_error_figure(time, state, reference, phases: Phases | None = None) -> Figure:
    """Per-axis and total position tracking error [cm]."""
    err = state[:3] - reference[:3]
    fig, (ax,) = _subplots(1, 4.0)
    handles = _mark_phases([ax], phases, float(time[-1]))
    lines = [
        ax.plot(time, 100 * err[k], lw=1.0, label=f"e_{name}")[0] for k, name in enumerate("xyz")
    ]
    lines += ax.plot(time, 100 * np.linalg.norm(err, axis=0), "k", lw=1.4, label="|e|")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [cm]")
    ax.set_title("Position tracking error")
    ax.grid(True, alpha=0.3)
    _legend_below(fig, [*lines, *handles])
    return fig


def rotor_speed_figure(
    time, rotor_speeds, limits, hover_speed: float, phases: Phases | None = None
) -> Figure:
    """Commanded rotor speeds as deviations from the hover speed [rad/s].

    Two panels over time [s]: the top one keeps both rotor limits
    (``limits`` = (min, max) [rad/s], drawn as deviations) in view, so the
    headroom reads at a glance; the bottom one zooms on the deviations (the
    limits show there only when the speeds come near them).
    """
    deviation = np.asarray(rotor_speeds, float) - hover_speed
    low, high = (limit - hover_speed for limit in limits)
    fig, axes = _subplots(2, 5.5)
    handles = _mark_phases(axes, phases, float(time[-1]))
    for ax in axes:
        lines = [ax.plot(time, deviation[k], lw=1.0, label=f"rotor {k + 1}")[0] for k in range(4)]
        limit = ax.axhline(low, **LIMIT_STYLE, label="rotor limits (min, max)")
        ax.axhline(high, **LIMIT_STYLE)
        ax.axhline(0.0, color="k", lw=0.6, zorder=0)
        ax.grid(True, alpha=0.3)
    top, zoom = axes
    pad = 0.05 * (high - low)
    top.set_ylim(low - pad, high + pad)
    top.set_ylabel(r"$\omega - \omega_\mathrm{hover}$ [rad/s]")
    top.set_title(
        f"Commanded rotor speeds, deviation from hover "
        rf"($\omega_\mathrm{{hover}}$ = {hover_speed:.1f} rad/s; limits "
        f"{limits[0]:.4g} and {limits[1]:.4g} rad/s)",
        fontsize=10,
    )
    d_lo, d_hi = float(deviation.min()), float(deviation.max())
    margin = max(0.1 * (d_hi - d_lo), 0.5)
    zoom.set_ylim(d_lo - margin, d_hi + margin)
    zoom.set_ylabel(r"$\omega - \omega_\mathrm{hover}$, zoom [rad/s]")
    zoom.set_xlabel("time [s]")
    _legend_below(fig, [*lines, limit, *handles])
    return fig
