"""Time-response figures of a flight (the paper's Figs. 5 and 6, tracking error, rotors).

Figures are plain matplotlib ``Figure`` objects (no pyplot), so drawing them
neither needs a display nor changes the caller's matplotlib backend.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from quad_drake.atomic import atomic_path

__all__ = ["save_figure", "plot_position_response", "plot_attitude_response",
           "plot_tracking_error", "plot_rotor_speeds"]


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
    axes = fig.subplots(rows, 1, sharex=True)
    return fig, axes


def _mark_waypoints(axes, waypoint_times) -> None:
    """Dotted vertical lines at the waypoint times (the trajectory segments' boundaries)."""
    for i, ax in enumerate(np.atleast_1d(axes)):
        for k, t in enumerate(waypoint_times if waypoint_times is not None else ()):
            ax.axvline(t, color="0.55", ls=":", lw=0.9, zorder=0,
                       label="waypoint reached" if (i == 0 and k == 0) else None)


def _plot_against_reference(time, signals, references, names, unit, min_span, title, path,
                            waypoint_times=None):
    """One panel per signal with its reference; y span >= min_span.

    The flown signal is a wide translucent band and the reference a thin
    dashed line on top of it, so that both stay visible where they coincide.
    """
    fig, axes = _subplots(len(names), 6.5)
    _mark_waypoints(axes, waypoint_times)
    for ax, signal, reference, name in zip(axes, signals, references, names):
        ax.plot(time, signal, lw=3.0, alpha=0.55, label=f"{name} flown")
        ax.plot(time, reference, "k--", lw=1.0, zorder=3, label=f"{name} reference")
        ax.set_ylabel(f"{name} [{unit}]")
        _min_span(ax, min_span)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time [s]")
    save_figure(fig, path)


def plot_position_response(time, state, reference, path, waypoint_times=None) -> None:
    """Fig. 5: x, y, z against the reference [m] over time [s]."""
    _plot_against_reference(time, state[:3], reference[:3], ("x", "y", "z"), "m", 0.1,
                            "Fig. 5 position response", path, waypoint_times)


def plot_attitude_response(time, state, attitude_reference, path,
                           waypoint_times=None) -> None:
    """Fig. 6: roll, pitch, yaw against the controller's attitude reference [deg]."""
    _plot_against_reference(time, np.degrees(state[3:6]), np.degrees(attitude_reference),
                            ("roll", "pitch", "yaw"), "deg", 1.0,
                            "Fig. 6 attitude response", path, waypoint_times)


def plot_tracking_error(time, state, reference, path, waypoint_times=None) -> None:
    """Per-axis and total position tracking error [cm]."""
    err = state[:3] - reference[:3]
    fig, ax = _subplots(1, 3.5)
    _mark_waypoints(ax, waypoint_times)
    for k, name in enumerate("xyz"):
        ax.plot(time, 100 * err[k], lw=1.0, label=f"e_{name}")
    ax.plot(time, 100 * np.linalg.norm(err, axis=0), "k", lw=1.4, label="|e|")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [cm]")
    ax.set_title("Position tracking error")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    save_figure(fig, path)


def plot_rotor_speeds(time, rotor_speeds, limits, path, waypoint_times=None) -> None:
    """Commanded rotor speeds [rad/s] with the rotor limits."""
    fig, ax = _subplots(1, 3.5)
    _mark_waypoints(ax, waypoint_times)
    for k in range(4):
        ax.plot(time, rotor_speeds[k], lw=1.0, label=f"rotor {k + 1}")
    for i, limit in enumerate(limits):
        ax.axhline(limit, color="r", ls="-.", lw=1.0, label="rotor limits" if i == 0 else None)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("rotor speed [rad/s]")
    ax.set_title("Commanded rotor speeds")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", ncol=3, fontsize=8)
    save_figure(fig, path)
