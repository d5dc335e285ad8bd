"""tune_gains: a seeded, derivative-free search for the backstepping gains in log-gain space."""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize

from quad_drake.controller.gains import BacksteppingGains
from quad_drake.tuning.config import PARAMETERS, TuningConfig
from quad_drake.tuning.cost import Evaluation, evaluate_gains, make_flights

__all__ = ["SIGNIFICANT_DIGITS", "TuningResult", "tune_gains", "gains_at", "parameters_of"]

#: Gains are evaluated (and written) rounded to this many significant digits,
#: so the file written from a result holds exactly the gains that were scored.
SIGNIFICANT_DIGITS = 6


@dataclass
class TuningResult:
    """What tune_gains returns.

    history: one entry per evaluation in order, {"cost", "penalty",
    "parameters": {name: value}}; history[0] is the start (config.start).
    """

    config: TuningConfig
    gains: BacksteppingGains  # the best gain set evaluated
    cost: float
    breakdown: dict[str, float]  # the best gain set's cost terms
    best: Evaluation  # its flights' figures too
    start: Evaluation  # the start gains' evaluation
    evaluations: int  # gain sets flown (repeated points are not flown again)
    wall_time: float  # s, planning and every evaluation
    message: str  # why the search stopped
    history: list[dict] = field(default_factory=list)

    @property
    def parameters(self) -> dict[str, float]:
        """The tuned parameters' values in the best gain set."""
        return parameters_of(self.gains, self.config)


class _BudgetExhausted(Exception):
    """max_evaluations gain sets have been flown."""


def _round(value: float) -> float:
    return float(f"{value:.{SIGNIFICANT_DIGITS}g}")


def gains_at(log_gains, config: TuningConfig) -> BacksteppingGains:
    """config.start with each tuned parameter set to exp(log gain), clipped to its bounds
    and rounded to SIGNIFICANT_DIGITS."""
    changes: dict[str, Any] = {}  # BacksteppingGains field -> value
    for key, x in zip(config.tuned, np.asarray(log_gains, float)):
        low, high = config.bounds_of(key)
        value = _round(min(max(math.exp(float(x)), low), high))
        changes.update({name: value for name in PARAMETERS[key]})
    return dataclasses.replace(config.start, **changes)


def parameters_of(gains: BacksteppingGains, config: TuningConfig) -> dict[str, float]:
    """name -> value of config's tuned parameters in ``gains``."""
    return {key: getattr(gains, PARAMETERS[key][0]) for key in config.tuned}


def _initial_directions(config: TuningConfig) -> np.ndarray:
    """n orthonormal directions of length initial_step, drawn from ``seed`` (rows)."""
    n = len(config.tuned)
    rng = np.random.default_rng(config.seed)
    q, r = np.linalg.qr(rng.standard_normal((n, n)))
    q = q * np.sign(np.diag(r))  # the QR of a Gaussian matrix, made unique: Haar-distributed
    return config.initial_step * q.T


def tune_gains(
    config: TuningConfig | None = None,
    *,
    progress: Callable[[int, float, float], None] | None = None,
) -> TuningResult:
    """Minimizes the cost of quad_drake.tuning over config's tuned parameters.

    The search variable is the log of each tuned gain, within its bounds,
    starting at config.start; scipy.optimize.minimize (Nelder-Mead, adaptive,
    or Powell) runs until config.max_evaluations gain sets have been flown or
    it converges. The seed orients the initial simplex (or Powell's initial
    directions), so the same config gives the same result. progress, when
    given, is called after each evaluation with (evaluations, cost, best cost).
    """
    config = (config or TuningConfig()).validate()
    started = time.perf_counter()
    flights = make_flights(config)
    lower = np.array([math.log(config.bounds_of(k)[0]) for k in config.tuned])
    upper = np.array([math.log(config.bounds_of(k)[1]) for k in config.tuned])
    x0 = np.log([getattr(config.start, PARAMETERS[k][0]) for k in config.tuned])
    seen: dict[tuple, float] = {}
    history: list[dict] = []
    evaluations: list[Evaluation] = []

    def cost(x) -> float:
        gains = gains_at(x, config)
        key = tuple(getattr(gains, PARAMETERS[k][0]) for k in config.tuned)
        if key in seen:
            return seen[key]
        if len(evaluations) >= config.max_evaluations:
            raise _BudgetExhausted
        evaluation = evaluate_gains(gains, config, flights=flights)
        seen[key] = evaluation.cost
        evaluations.append(evaluation)
        history.append(
            {
                "cost": evaluation.cost,
                "penalty": evaluation.penalty,
                "parameters": dict(zip(config.tuned, key)),
            }
        )
        if progress is not None:
            progress(len(evaluations), evaluation.cost, min(seen.values()))
        return evaluation.cost

    cost(x0)  # the start is evaluated first: history[0], and the result never costs more
    directions = _initial_directions(config)
    bounds = list(zip(lower, upper))
    # scipy's own limits only back up the budget: it is what stops the search.
    limit = 100 * config.max_evaluations
    message = "converged"
    try:
        with warnings.catch_warnings():
            # Nelder-Mead warns that it clips an initial simplex reaching past the bounds.
            warnings.simplefilter("ignore", RuntimeWarning)
            if config.method == "nelder-mead":
                simplex = np.clip(np.vstack([x0, x0 + directions]), lower, upper)
                result = minimize(
                    cost,
                    x0,
                    method="Nelder-Mead",
                    bounds=bounds,
                    options={
                        "initial_simplex": simplex,
                        "adaptive": True,
                        "maxfev": limit,
                        "maxiter": limit,
                        "xatol": 1e-4,
                        "fatol": 1e-6,
                    },
                )
            else:
                result = minimize(
                    cost,
                    x0,
                    method="Powell",
                    bounds=bounds,
                    options={"direc": directions, "maxfev": limit, "xtol": 1e-4, "ftol": 1e-6},
                )
        message = f"{config.method}: {result.message}"
    except _BudgetExhausted:
        message = f"budget of {config.max_evaluations} evaluations used"
    # The first of the cheapest: ties go to the earlier evaluation.
    best = min(evaluations, key=lambda e: e.cost)
    return TuningResult(
        config=config,
        gains=best.gains,
        cost=best.cost,
        breakdown=best.breakdown,
        best=best,
        start=evaluations[0],
        evaluations=len(evaluations),
        wall_time=time.perf_counter() - started,
        message=message,
        history=history,
    )
