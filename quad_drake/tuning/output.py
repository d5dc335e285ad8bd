"""The tuned gains as a BacksteppingGains YAML file, with the run's cost and settings as comments."""

from __future__ import annotations

import dataclasses
import datetime
import math
from pathlib import Path

from quad_drake.atomic import write_text_atomic
from quad_drake.config import load_validated
from quad_drake.controller.gains import BacksteppingGains
from quad_drake.tuning.config import PARAMETERS
from quad_drake.tuning.cost import Evaluation
from quad_drake.tuning.flights import known
from quad_drake.tuning.optimize import TuningResult

__all__ = ["SHIPPED_GAINS_PATH", "load_tuned_gains", "gains_yaml", "write_gains", "figures_summary"]

#: The shipped tuned gains: TuningConfig() with its default seed.
SHIPPED_GAINS_PATH = Path(__file__).resolve().parent.parent / "gains" / "tuned.yaml"


def load_tuned_gains(path=SHIPPED_GAINS_PATH) -> BacksteppingGains:
    """The gains of a file written by write_gains (default: the shipped ones), validated."""
    return load_validated(BacksteppingGains, path)


def figures_summary(evaluation: Evaluation) -> str:
    """One line of the evaluation's flight figures (mm, %, deg)."""
    f = evaluation.figures
    parts = []
    mission = f["mission"]
    if mission.failed:
        parts.append("paper mission FAILED")
    else:
        parts.append(
            f"paper mission max error {1e3 * known(mission.max_error_m):.3f} mm, "
            f"RMS {1e3 * known(mission.rms_error_m):.4f} mm, "
            f"max tilt {mission.max_tilt_deg:.2f} deg, "
            f"saturated {100 * known(mission.saturated_fraction):.1f} %"
        )
    for name, flight in f.items():
        if name == "mission":
            continue
        label = name.replace("_", " ")
        if flight.failed:
            parts.append(f"{label} FAILED")
        elif flight.iae is None:  # a combined step: tilt and how far it settled
            parts.append(
                f"{label} tilt {flight.max_tilt_deg:.2f} deg, final error "
                f"{100 * known(flight.final_position_error_m):.2f} cm, "
                f"{flight.final_yaw_error_deg:.2f} deg"
            )
        else:
            parts.append(
                f"{label} overshoot {100 * known(flight.overshoot):.2f} %, "
                f"IAE {flight.iae:.3f} s, tilt {flight.max_tilt_deg:.2f} deg, "
                f"saturated {100 * known(flight.saturated_fraction):.1f} %"
            )
    return "; ".join(parts)


def _breakdown(evaluation: Evaluation) -> str:
    nonzero = [f"{k} {v:.4f}" for k, v in evaluation.breakdown.items() if v != 0.0]
    return ", ".join(nonzero) if nonzero else "all terms zero"


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def gains_yaml(
    result: TuningResult, *, date: datetime.date | None = None, smoke_test: bool = False
) -> str:
    """The YAML text of result.gains: every BacksteppingGains field, comments first.

    smoke_test: the run was ``--quick`` (a few evaluations); the header says
    that the gains are not a tuning result.
    """
    config = result.config
    date = date or datetime.datetime.now(datetime.timezone.utc).date()
    tied = {name: key for key in config.tuned for name in PARAMETERS[key]}
    defaults = BacksteppingGains()
    lines = [
        *(
            [
                f"# SMOKE TEST ({config.max_evaluations} evaluations, --quick): these gains are "
                f"NOT a tuning result; do not fly them as tuned gains."
            ]
            if smoke_test
            else []
        ),
        "# Integral backstepping gains "
        + ("from a smoke test of" if smoke_test else "tuned by")
        + " quad_drake.tuning (the cost is documented there).",
        "# Load with quad_drake.config.load_validated(BacksteppingGains, path).",
        f"# Regenerate: python -m quad_drake.tuning {'--quick ' if smoke_test else ''}"
        + (f"--vehicle {config.vehicle} " if config.vehicle else "")
        + f"--seed {config.seed} --out <this file>",
        f"# date: {date.isoformat()} (UTC)",
        f"# cost: {result.cost:.6g} (start gains: {result.start.cost:.6g}, "
        f"{100 * (1 - result.cost / result.start.cost):.1f} % lower)",
        f"# breakdown: {_breakdown(result.best)}",
        f"# start breakdown: {_breakdown(result.start)}",
        f"# figures: {figures_summary(result.best)}",
        f"# start figures: {figures_summary(result.start)}",
        f"# search: {config.method} in log-gain space, seed {config.seed}, "
        f"initial step {config.initial_step:g}, {result.evaluations} evaluations "
        f"(max_evaluations {config.max_evaluations}; {result.message}), "
        f"wall time {result.wall_time:.1f} s",
        f"# tuned: {', '.join(config.tuned)}",
        f"# bounds: {', '.join(f'{k} {config.bounds_of(k)}' for k in config.tuned)}",
        f"# flights: bundled scenario {config.mission} (backend fused"
        + (f", airframe {config.vehicle}" if config.vehicle else "")
        + "); from hover at "
        f"(0, 0, 2) m, {config.step_duration:g} s: x and z steps of {config.position_step:g} m"
        + (f", a yaw step of {config.yaw_step_deg:g} deg" if config.flies_yaw_step else "")
        + "".join(
            f"; combined{k + 1}: {size:g} m along {tuple(float(v) for v in direction)} "
            f"with a {yaw:g} deg yaw step"
            for k, (direction, size, yaw) in enumerate(config.combined_steps)
        ),
        f"# weights: {dataclasses.asdict(config.weights)}",
        f"# constraints: {dataclasses.asdict(config.constraints)}, max tilt "
        f"{result.gains.tilt_limit_deg:g} deg (tilt_limit_deg)",
    ]
    for f in dataclasses.fields(BacksteppingGains):
        value = getattr(result.gains, f.name)
        if f.name in tied:
            note = f"  # tuned ({tied[f.name]})"
        elif (
            isinstance(value, float)
            and not isinstance(value, bool)
            and math.isfinite(value)
            and value != getattr(defaults, f.name)
        ):
            note = "  # start value, not tuned"
        else:
            note = ""
        lines.append(f"{f.name}: {_value(value)}{note}")
    return "\n".join(lines) + "\n"


def write_gains(
    path, result: TuningResult, *, date: datetime.date | None = None, smoke_test: bool = False
) -> Path:
    """Writes gains_yaml(result) to ``path`` atomically; returns the path."""
    path = Path(path)
    write_text_atomic(path, gains_yaml(result, date=date, smoke_test=smoke_test))
    return path
