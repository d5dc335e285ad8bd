"""A campaign's summary: success rate with its 95 % Wilson interval, percentiles, histograms.

Runs whose forest has no path (outcome ``no_path``) and runs whose drawn
scenario is invalid (``invalid_config``) are not flights of the controller:
they are counted apart and left out of the success rate, which is
successes / flown runs (SUCCESS_RATE_DEFINITION). Percentiles (numpy's
linear interpolation) are over the runs whose flight finished.
"""

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from quad_drake.atomic import write_text_atomic

__all__ = [
    "Z95",
    "SUCCESS_RATE_DEFINITION",
    "wilson_interval",
    "failure_category",
    "summarize",
    "format_summary",
    "histogram_figure",
    "plot_histograms",
    "write_summary",
]

#: The 0.975 quantile of the standard normal distribution.
Z95 = 1.959963984540054

#: What success_rate is, as summary.json states it.
SUCCESS_RATE_DEFINITION = (
    "successes / flown runs; flown = runs - no_path - invalid_config "
    "(runs without a path, or whose drawn scenario is invalid, are not "
    "flights of the controller)"
)

#: Row columns summarized, with the unit they are shown in and its scale.
_METRICS = {
    "max_error_m": ("max tracking error", "cm", 100.0),
    "final_error_m": ("final error", "cm", 100.0),
    "min_clearance_m": ("min clearance", "m", 1.0),
    "max_tilt_deg": ("max tilt", "deg", 1.0),
    "saturation_time_s": ("rotor saturation time", "s", 1.0),
}


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % for the default z).

    With p = successes / n: centre (p + z^2/2n) / (1 + z^2/n), half-width
    z / (1 + z^2/n) * sqrt(p (1 - p) / n + z^2 / 4n^2). Unlike p +- z sqrt(p(1-p)/n)
    it stays in [0, 1] and is not empty at p = 0 or 1.
    """
    if n <= 0 or not 0 <= successes <= n:
        raise ValueError(f"wilson_interval({successes}, {n}): need 0 <= successes <= n, n > 0")
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def failure_category(reason: str) -> str:
    """The kind of failure: ``"not converged (1.2 cm)"`` -> ``"not converged"``."""
    return reason.split(": ", 1)[0].split(" (", 1)[0]


def _percentiles(values: list[float]) -> dict | None:
    if not values:
        return None
    v = np.asarray(values, float)
    return {
        "n": len(v),
        "min": float(v.min()),
        "p50": float(np.percentile(v, 50)),
        "p90": float(np.percentile(v, 90)),
        "p99": float(np.percentile(v, 99)),
        "max": float(v.max()),
    }


def summarize(rows: list[dict]) -> dict:
    """The summary (JSON-friendly) of a campaign's rows (dicts as in runs.csv)."""
    flown = [r for r in rows if r["outcome"] in ("ok", "failed")]
    invalid = [r for r in rows if r["outcome"] == "invalid_config"]
    successes = sum(1 for r in flown if r["success"])
    failures = Counter(
        failure_category(r["failure_reason"]) for r in rows if r["outcome"] in ("failed", "no_path")
    )
    summary = {
        "runs": len(rows),
        "no_path": sum(1 for r in rows if r["outcome"] == "no_path"),
        "invalid_config": len(invalid),
        "flown": len(flown),
        "successes": successes,
        "success_rate": successes / len(flown) if flown else None,
        "success_rate_definition": SUCCESS_RATE_DEFINITION,
        "success_rate_wilson_95": list(wilson_interval(successes, len(flown))) if flown else None,
        "collisions": sum(1 for r in rows if r["collision"]),
        "failure_reasons": dict(failures.most_common()),
        "metrics": {
            key: _percentiles([r[key] for r in rows if r[key] is not None]) for key in _METRICS
        },
        "wall_time_s": {
            "total": sum(r["wall_time_s"] for r in rows),
            "per_run": _percentiles([r["wall_time_s"] for r in rows]),
        },
    }
    if invalid:
        summary["first_invalid_config"] = {
            k: invalid[0][k] for k in ("run", "seed", "failure_reason")
        }
    failed = [r for r in flown if not r["success"]]
    if failed:
        # The worst failure: an aborted flight (no final error) first, then the largest error.
        worst = max(
            failed, key=lambda r: math.inf if r["final_error_m"] is None else r["final_error_m"]
        )
        summary["worst_failure"] = {
            k: worst[k] for k in ("run", "seed", "final_error_m", "failure_reason")
        }
    return summary


def format_summary(summary: dict) -> str:
    """A plain-text table of the summary (with what flew, when it has a provenance)."""
    from quad_drake.provenance import provenance_rows

    width = 26
    lines = [
        f"  {label:{width}} {text}"
        for label, text in (
            provenance_rows(summary["provenance"]) if "provenance" in summary else []
        )
    ]
    lines.append(
        f"  {'runs':{width}} {summary['runs']} ({summary['no_path']} without a path, "
        f"{summary['invalid_config']} with an invalid drawn scenario, "
        f"{summary['flown']} flown)"
    )
    if summary["flown"]:
        lo, hi = summary["success_rate_wilson_95"]
        lines.append(
            f"  {'success':{width}} {summary['successes']} / {summary['flown']} flown = "
            f"{100 * summary['success_rate']:.1f} % (95 % Wilson interval "
            f"{100 * lo:.1f}-{100 * hi:.1f} %; runs not flown are left out)"
        )
    if "first_invalid_config" in summary:
        w = summary["first_invalid_config"]
        lines.append(
            f"  {'first invalid scenario':{width}} run {w['run']} (seed {w['seed']}): "
            f"{w['failure_reason']}"
        )
    lines.append(f"  {'collisions':{width}} {summary['collisions']}")
    if summary["failure_reasons"]:
        lines.append(
            f"  {'failures':{width}} "
            + ", ".join(f"{k}: {v}" for k, v in summary["failure_reasons"].items())
        )
    if "worst_failure" in summary:
        w = summary["worst_failure"]
        lines.append(
            f"  {'worst failure':{width}} run {w['run']} (seed {w['seed']}): {w['failure_reason']}"
        )
    lines.append(f"  {'':{width}} {'p50':>10} {'p90':>10} {'p99':>10} {'max':>10}   (min)")
    for key, (label, unit, scale) in _METRICS.items():
        p = summary["metrics"][key]
        if p is None:
            continue
        cells = " ".join(f"{scale * p[q]:10.4g}" for q in ("p50", "p90", "p99", "max"))
        lines.append(f"  {label + ' [' + unit + ']':{width}} {cells}   ({scale * p['min']:.4g})")
    return "\n".join(lines)


#: Bar colours of the histograms by outcome.
OUTCOME_COLORS = {"success": "tab:green", "failure": "tab:red"}


def histogram_figure(rows: list[dict], criteria=None):
    """Histograms of max error, final error, min clearance and max tilt (a 2 x 2 Figure).

    Each panel stacks the successful runs' counts (green) under the failed
    ones' (red); the counts axis has integer ticks. With ``criteria``
    (SuccessCriteria) the final-error and clearance limits are drawn.
    """
    from matplotlib.artist import Artist
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    fig = Figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    limits = {}
    if criteria is not None:
        limits = {
            "final_error_m": criteria.max_final_error_m,
            "min_clearance_m": criteria.min_clearance_m,
        }
    for ax, key in zip(axes, ("max_error_m", "final_error_m", "min_clearance_m", "max_tilt_deg")):
        label, unit, scale = _METRICS[key]
        ax.set_xlabel(f"{label} [{unit}]")
        ax.set_ylabel("runs")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        by_outcome = [
            scale
            * np.asarray(
                [r[key] for r in rows if r[key] is not None and bool(r["success"]) == success],
                float,
            )
            for success in (True, False)
        ]
        values = np.concatenate(by_outcome)
        if values.size == 0:
            ax.text(
                0.5, 0.5, "no finished flights", ha="center", va="center", transform=ax.transAxes
            )
            continue
        bins: int | np.ndarray = int(np.clip(np.sqrt(values.size) * 2, 5, 40))  # count or edges
        if values.min() > 0 and values.max() > 100 * values.min():
            ax.set_xscale("log")
            bins = np.geomspace(values.min(), values.max(), bins + 1)
        ax.hist(
            by_outcome,
            bins=bins,
            stacked=True,
            alpha=0.85,
            color=[OUTCOME_COLORS["success"], OUTCOME_COLORS["failure"]],
            label=["success", "failure"],
        )
        if key in limits:
            ax.axvline(scale * limits[key], color="k", linestyle="--")
    handles: list[Artist] = [
        Patch(color=OUTCOME_COLORS["success"], alpha=0.85, label="successful runs"),
        Patch(color=OUTCOME_COLORS["failure"], alpha=0.85, label="failed runs"),
    ]
    if limits:
        handles.append(Line2D([], [], color="k", linestyle="--", label="success limit"))
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=9)
    summary = summarize(rows)
    fig.suptitle(
        f"{summary['runs']} runs: {summary['successes']} of {summary['flown']} flown succeeded"
    )
    return fig


def plot_histograms(rows: list[dict], path, criteria=None) -> Path:
    """Saves :func:`histogram_figure` as a PNG at ``path``; returns the path."""
    from quad_drake.visualization.figures import save_figure

    return save_figure(histogram_figure(rows, criteria), path)


def write_summary(
    out_dir, rows: list[dict], criteria=None, *, provenance: dict | None = None
) -> tuple[dict, dict[str, Path]]:
    """Writes summary.json (with ``provenance``, quad_drake.provenance.campaign_provenance,
    when given) and histograms.png into ``out_dir`` (atomically)."""
    out = Path(out_dir)
    summary = summarize(rows)
    if provenance is not None:
        summary["provenance"] = provenance
    files = {"summary": out / "summary.json", "histograms": out / "histograms.png"}
    write_text_atomic(files["summary"], json.dumps(summary, indent=2, allow_nan=False) + "\n")
    plot_histograms(rows, files["histograms"], criteria)
    return summary, files
