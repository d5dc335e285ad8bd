"""Time-response figures of a flight (the paper's Figs. 5 and 6, tracking error, rotors)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from quad_drake.atomic import atomic_path  # noqa: E402

__all__ = ["save_figure", "plot_position_response", "plot_attitude_response",
           "plot_tracking_error", "plot_rotor_speeds"]


def save_figure(fig, path, dpi: int = 120) -> None:
    """Saves a matplotlib figure atomically (format from the suffix) and closes it."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    plt.close(fig)


def plot_position_response(time, state, reference, path) -> None:
    """Fig. 5: x, y, z against the reference [m] over time [s]."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    for k, name in enumerate("xyz"):
        axes[k].plot(time, reference[k], "k--", lw=1.2, label=f"{name} reference")
        axes[k].plot(time, state[k], lw=1.4, label=name)
        axes[k].set_ylabel(f"{name} [m]")
        axes[k].grid(True, alpha=0.3)
        axes[k].legend(loc="lower right")
    axes[0].set_title("Position response (paper Fig. 5)")
    axes[-1].set_xlabel("time [s]")
    save_figure(fig, path)


def plot_attitude_response(time, state, attitude_reference, path) -> None:
    """Fig. 6: roll, pitch, yaw against the controller's attitude reference [deg]."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 6.5), sharex=True)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        axes[k].plot(time, np.degrees(attitude_reference[k]), "k--", lw=1.2,
                     label=f"{name} reference")
        axes[k].plot(time, np.degrees(state[3 + k]), lw=1.4, label=name)
        axes[k].set_ylabel(f"{name} [deg]")
        axes[k].grid(True, alpha=0.3)
        axes[k].legend(loc="lower right")
    axes[0].set_title("Attitude response (paper Fig. 6)")
    axes[-1].set_xlabel("time [s]")
    save_figure(fig, path)


def plot_tracking_error(time, state, reference, path) -> None:
    """Per-axis and total position tracking error [cm]."""
    err = state[:3] - reference[:3]
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for k, name in enumerate("xyz"):
        ax.plot(time, 100 * err[k], lw=1.0, label=f"e_{name}")
    ax.plot(time, 100 * np.linalg.norm(err, axis=0), "k", lw=1.4, label="|e|")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [cm]")
    ax.set_title("Position tracking error")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    save_figure(fig, path)


def plot_rotor_speeds(time, rotor_speeds, limits, path) -> None:
    """Commanded rotor speeds [rad/s] with the rotor limits."""
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for k in range(4):
        ax.plot(time, rotor_speeds[k], lw=1.0, label=f"rotor {k + 1}")
    for limit in limits:
        ax.axhline(limit, color="r", ls=":", lw=1.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("rotor speed [rad/s]")
    ax.set_title("Rotor speeds (dotted: limits)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", ncol=4)
    save_figure(fig, path)
