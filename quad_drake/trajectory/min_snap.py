"""Minimum-snap piecewise polynomials through the waypoints (Mellinger and Kumar 2011).

One polynomial of degree ``degree`` (>= 7) per segment and axis, written in the
segment's normalised time s = τ / T_i ∈ [0, 1] (τ: time since the segment
started, T_i: its duration) for conditioning:

    x_i(τ) = Σ_k c_{i,k} s^k,   d^n x_i / dτ^n = T_i^-n d^n x_i / ds^n.

The quadratic program (one MathematicalProgram, three independent axes):

    minimise   Σ_i ∫_0^{T_i} (d^4 x_i / dτ^4)² dτ = Σ_i T_i^-7 c_iᵀ H c_i
    subject to x_i(0) = w_i, x_i(T_i) = w_{i+1}                   (the waypoints)
               d^n x_i(T_i) = d^n x_{i+1}(0),  n = 1..4            (interior waypoints)
               d^n x_0(0) = d^n x_{M-1}(T_{M-1}) = 0,  n = 1..3    (rest at both ends)

with H_jk = j!/(j-4)! k!/(k-4)! / (j+k-7) for j, k >= 4 (zero otherwise).
The Euler-Lagrange equation of this problem is d^8 x / dτ^8 = 0, so the
optimum is a degree-7 spline whose derivatives 1..6 are continuous at the
interior waypoints (only 1..4 are imposed); the tests use that as an
optimality check. The result is stored with exact coefficients (in the local
time τ) in a Drake PiecewisePolynomial, played by the trajectory source like
the quintics (``TrajectorySource(traj, output_derivative_order=2)``).

Solver: Clarabel (an interior-point solver shipped with Drake) with its
feasibility and gap tolerances tightened to 1e-12, because the continuity
equalities must hold to 1e-9 (measured on the paper forest: waypoint jumps of
position..snap below 4e-14, normalised equality residual 6e-13). OSQP (also
shipped) can be chosen, but at Drake's default OSQP tolerances the position
jumps reach 1.1e-9 m and the residual 5e-8 there, outside the 1e-9 budget.

Timing. The limits are the peak |acceleration| <= max_acceleration and the
peak speed <= PEAK_SPEED_FACTOR * average_speed (15/8 V: what a rest-to-rest
quintic flown at average_speed reaches at mid-segment). Scaling every duration
by α leaves the normalised coefficients unchanged (the cost is multiplied by
α^-7 and every constraint row by a power of α), divides speeds by α and
accelerations by α²; so the smallest admissible α is
max(v_pk / v_lim, sqrt(a_pk / a_max)), computed from the exact peaks (roots of
v·a and a·j on every segment). Before scaling, the relative durations are
chosen by ``time_allocation``:

* ``"proportional"``: T_i ∝ segment length;
* ``"snap"``: Mellinger-Kumar's objective: minimise the snap cost over the
  durations with their sum fixed (they descend its gradient; here Nelder-Mead,
  derivative-free, on log-durations through a softmax; the cost
  scales as (total time)^-7, so the relative durations do not depend on the
  total);
* ``"time"``: minimise the scaled total time itself over the relative
  durations (same search), i.e. the fastest min-snap trajectory within the
  limits.

Clearance. The trajectory is sampled on every segment at a period
<= ``clearance_period``; between two samples the curve stays within
a_pk dt² / 8 of their chord (|p - chord| <= max|p''| (t-t0)(t1-t)/2), and the
world's exact segment clearance of every chord less that bound is a rigorous
lower bound on the trajectory's clearance. Where it is below the inflation the
segment cut a corner: the midpoint of that segment's straight chord is added
as a waypoint (it lies on a condensed segment, whose clearance the planner
checked to be >= the inflation) and everything (allocation, scaling, QP,
check) is done again. The centre must also stay in the map box
``world.bounds`` (as the planner's path does; the ground is its z = 0 face):
each axis' exact extrema per segment are checked, and a segment that leaves
the box is split the same way (its chord lies in the convex box). A
trajectory that still fails after ``max_inserted_waypoints`` insertions
raises MinSnapClearanceError; no unchecked trajectory is returned.
"""

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolverOptions
from pydrake.trajectories import PiecewisePolynomial
from scipy.optimize import minimize

from quad_drake.config import ConfigError, check_integer, check_positive
from quad_drake.limits import check_clearance_samples, check_reference_duration
from quad_drake.progress import Step
from quad_drake.trajectory.quintic import PEAK_SPEED_FACTOR

__all__ = [
    "MinSnapSettings",
    "MinSnapConfig",
    "MinSnapSolution",
    "MinSnapTrajectory",
    "MinSnapClearanceError",
    "solve_min_snap",
    "polynomial_peaks",
    "trajectory_clearance",
    "bounds_excess",
    "plan_min_snap_trajectory",
    "TIME_ALLOCATIONS",
    "SOLVERS",
]

#: MinSnapConfig.time_allocation values (see the module docstring).
TIME_ALLOCATIONS = ("proportional", "snap", "time")
#: MinSnapConfig.solver values -> the Drake solver class.
SOLVERS = {"clarabel": ClarabelSolver, "osqp": OsqpSolver}
_SNAP_ORDER = 4  # minimise the 4th derivative
_REST_ORDER = 3  # v, a, jerk zero at both ends
_CLARABEL_TOLERANCE = 1e-12  # tol_feas, tol_gap_abs, tol_gap_rel
_SCALE_SLACK = 1.0 + 1e-9  # the scaled peaks land just inside the limits despite rounding
_BOUNDS_TOLERANCE = 1e-9  # m, rounding allowed outside the map box (the start may lie on it)
#: Highest MinSnapConfig.degree: Clarabel solved the paper forest's QPs up to 11 and
#: failed from 13 on (numerical error).
MAX_DEGREE = 11


class MinSnapClearanceError(ValueError):
    """No checked collision-free min-snap trajectory was found within the insertion budget."""


@dataclass
class MinSnapSettings:
    """The scenario's ``min_snap:`` block: what trajectory.kind = min_snap adds to the limits.

    The speed and acceleration limits come from the ``trajectory:`` block
    (average_speed, max_acceleration); see MinSnapConfig for the meaning of each field.
    """

    degree: int = 7  # polynomial degree per segment and axis (>= 7)
    solver: str = "clarabel"  # "clarabel" or "osqp"
    time_allocation: str = "snap"  # "proportional", "snap" (Mellinger-Kumar) or "time"
    allocation_evaluations: int = 400  # max QP solves of the duration search per round
    clearance_period: float = 0.01  # s, longest time between two clearance samples
    max_inserted_waypoints: int = 40  # chord midpoints added before giving up

    def validate(self, *, name: str = "min_snap") -> "MinSnapSettings":
        """Raises ConfigError naming the first invalid field; returns self."""
        MinSnapConfig(**vars(self)).validate(name=name)
        return self


@dataclass
class MinSnapConfig:
    """Minimum-snap trajectory settings."""

    average_speed: float = 3.0  # m/s; the peak-speed limit is PEAK_SPEED_FACTOR (15/8) times it
    max_acceleration: float = 1.0  # m/s², bound on the peak |acceleration| over the trajectory
    degree: int = 7  # polynomial degree per segment and axis (>= 7)
    solver: str = "clarabel"  # QP solver shipped with Drake: "clarabel" or "osqp"
    time_allocation: str = "snap"  # "proportional", "snap" (Mellinger-Kumar) or "time"
    allocation_evaluations: int = 400  # max QP solves of the duration search per round
    clearance_period: float = 0.01  # s, longest time between two clearance samples
    max_inserted_waypoints: int = 40  # chord midpoints added before giving up

    def validate(self, *, name: str = "min_snap") -> "MinSnapConfig":
        """Raises ConfigError naming the first invalid field; returns self."""
        check_positive(name, "average_speed", self.average_speed)
        check_positive(name, "max_acceleration", self.max_acceleration)
        check_integer(name, "degree", self.degree, minimum=7)
        if self.degree > MAX_DEGREE:
            raise ConfigError(
                f"{name}.degree = {self.degree!r}: at most {MAX_DEGREE} (the QP in "
                f"monomials of normalised time is too ill-conditioned beyond; the "
                f"optimum is a degree-7 spline anyway)"
            )
        if self.solver not in SOLVERS:
            raise ConfigError(
                f"{name}.solver = {self.solver!r}: valid solvers are {', '.join(SOLVERS)}"
            )
        if self.time_allocation not in TIME_ALLOCATIONS:
            raise ConfigError(
                f"{name}.time_allocation = {self.time_allocation!r}: valid "
                f"allocations are {', '.join(TIME_ALLOCATIONS)}"
            )
        check_integer(name, "allocation_evaluations", self.allocation_evaluations, minimum=0)
        check_positive(name, "clearance_period", self.clearance_period)
        check_integer(name, "max_inserted_waypoints", self.max_inserted_waypoints, minimum=0)
        return self

    @property
    def speed_limit(self) -> float:
        """m/s, peak speed of a rest-to-rest quintic flown at average_speed."""
        return PEAK_SPEED_FACTOR * self.average_speed


# ---- the QP ---------------------------------------------------------------------


def _falling(k: np.ndarray, n: int) -> np.ndarray:
    """k (k-1) ... (k-n+1), zero where k < n."""
    out = np.ones_like(k, dtype=float)
    for j in range(n):
        out *= np.maximum(k - j, 0)
    return out


def _derivative_row(degree: int, n: int, s: float) -> np.ndarray:
    """d^n/ds^n of the monomials s^0..s^degree at s (s = 0 or 1)."""
    k = np.arange(degree + 1)
    power = np.maximum(k - n, 0)
    return _falling(k, n) * np.where(k >= n, float(s) ** power, 0.0)


def _snap_gram(degree: int) -> np.ndarray:
    """H with ∫_0^1 (d^4 x/ds^4)² ds = cᵀ H c for x = Σ c_k s^k."""
    k = np.arange(degree + 1)
    f = _falling(k, _SNAP_ORDER)
    exponent = k[:, None] + k[None, :] - 2 * _SNAP_ORDER + 1
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(
            (k[:, None] >= _SNAP_ORDER) & (k[None, :] >= _SNAP_ORDER),
            np.outer(f, f) / exponent,
            0.0,
        )


@dataclass
class MinSnapSolution:
    """One QP solve: coefficients in normalised time and the PiecewisePolynomial."""

    position: PiecewisePolynomial  # 3 rows [m], local-time coefficients
    coefficients: np.ndarray  # (M, 3, degree+1), c_{i,axis,k} of s^k, s = τ / T_i
    durations: np.ndarray  # (M,) s
    cost: float  # m²/s⁷, Σ ∫ |snap|² dt over the three axes
    solver: str  # name of the Drake solver used
    solve_time_s: float  # s, wall time of Solve()
    max_equality_residual: float  # largest |A c - b| of the normalised constraint rows


def _constraint_rows(waypoints: np.ndarray, durations: np.ndarray, degree: int):
    """(A, b) of one axis' equalities (positions, rest, continuity), rows normalised."""
    m = len(durations)
    nc = degree + 1
    t_ref = float(np.mean(durations))
    rows: list[np.ndarray] = []
    rhs: list[int | None] = []  # waypoint index, or None for a zero right-hand side

    def row():
        return np.zeros(m * nc)

    for i in range(m):
        for s, w in ((0.0, i), (1.0, i + 1)):
            r = row()
            r[i * nc : (i + 1) * nc] = _derivative_row(degree, 0, s)
            rows.append(r)
            rhs.append(w)  # index into the waypoint column, replaced per axis
    for n in range(1, _REST_ORDER + 1):
        for i, s in ((0, 0.0), (m - 1, 1.0)):
            r = row()
            r[i * nc : (i + 1) * nc] = _derivative_row(degree, n, s) * (t_ref / durations[i]) ** n
            rows.append(r)
            rhs.append(None)
    for i in range(m - 1):
        for n in range(1, _SNAP_ORDER + 1):
            r = row()
            r[i * nc : (i + 1) * nc] = _derivative_row(degree, n, 1.0) * (t_ref / durations[i]) ** n
            r[(i + 1) * nc : (i + 2) * nc] = (
                -_derivative_row(degree, n, 0.0) * (t_ref / durations[i + 1]) ** n
            )
            rows.append(r)
            rhs.append(None)
    a = np.array(rows)
    b = np.array([[0.0 if w is None else waypoints[w, axis] for w in rhs] for axis in range(3)])
    return a, b


def solve_min_snap(
    waypoints, durations, *, degree: int = 7, solver: str = "clarabel", start_time: float = 0.0
) -> MinSnapSolution:
    """The minimum-snap QP (module docstring) for given segment ``durations`` [s].

    waypoints: (M+1, 3) m; durations: (M,) s, all > 0. Builds one
    MathematicalProgram (coefficients of the three axes), solves it with the
    named solver (Clarabel at 1e-12 tolerances, or OSQP at its defaults) and
    returns the coefficients and a PiecewisePolynomial starting at
    ``start_time`` [s]. Raises RuntimeError if the solver reports failure.
    """
    p = np.asarray(waypoints, dtype=float)
    durations = np.asarray(durations, dtype=float)
    m = len(durations)
    if p.ndim != 2 or p.shape != (m + 1, 3):
        raise ValueError(f"waypoints: expected shape ({m + 1}, 3) for {m} durations, got {p.shape}")
    if not (np.all(np.isfinite(durations)) and np.all(durations > 0)):
        raise ValueError(f"durations = {durations.tolist()}: must be finite and > 0 (s)")
    if solver not in SOLVERS:
        raise ConfigError(f"solver = {solver!r}: valid solvers are {', '.join(SOLVERS)}")
    check_integer("solve_min_snap", "degree", degree, minimum=7)
    nc = degree + 1
    t_ref = float(np.mean(durations))
    # Positions relative to the first waypoint keep the numbers O(path length).
    origin = p[0].copy()
    a, b = _constraint_rows(p - origin, durations, degree)
    gram = _snap_gram(degree)
    weights = (t_ref / durations) ** 7  # the cost in units of t_ref^-7
    hessian = np.zeros((m * nc, m * nc))
    for i in range(m):
        hessian[i * nc : (i + 1) * nc, i * nc : (i + 1) * nc] = 2.0 * weights[i] * gram
    prog = MathematicalProgram()
    variables = [prog.NewContinuousVariables(m * nc, f"c_{axis}") for axis in "xyz"]
    for axis in range(3):
        prog.AddQuadraticCost(hessian, np.zeros(m * nc), variables[axis], is_convex=True)
        prog.AddLinearEqualityConstraint(a, b[axis], variables[axis])
    options = SolverOptions()
    qp_solver = SOLVERS[solver]()
    if not qp_solver.available():  # pragma: no cover - both ship with the Drake wheel
        raise RuntimeError(f"the {solver} solver is not available in this Drake build")
    if solver == "clarabel":
        for key in ("tol_feas", "tol_gap_abs", "tol_gap_rel"):
            options.SetOption(ClarabelSolver.id(), key, _CLARABEL_TOLERANCE)
    t0 = time.perf_counter()
    result = qp_solver.Solve(prog, None, options)
    solve_time = time.perf_counter() - t0
    if not result.is_success():
        raise RuntimeError(f"min-snap QP: {solver} returned {result.get_solution_result()}")
    c = np.stack([result.GetSolution(v) for v in variables])  # (3, m*nc)
    residual = float(np.max(np.abs(c @ a.T - b)))
    coefficients = c.reshape(3, m, nc).transpose(1, 0, 2).copy()
    coefficients[:, :, 0] += origin[None, :]
    cost = float(sum(c[axis] @ hessian @ c[axis] / 2.0 for axis in range(3))) / t_ref**7
    return MinSnapSolution(
        position=_piecewise(coefficients, durations, start_time),
        coefficients=coefficients,
        durations=durations.copy(),
        cost=cost,
        solver=qp_solver.solver_id().name(),
        solve_time_s=solve_time,
        max_equality_residual=residual,
    )


def _piecewise(
    coefficients: np.ndarray, durations: np.ndarray, start_time: float
) -> PiecewisePolynomial:
    """Converts normalised coefficients to local-time ones: a_k = c_k / T^k."""
    breaks = start_time + np.concatenate([[0.0], np.cumsum(durations)])
    k = np.arange(coefficients.shape[2])
    matrices = []
    for i, tf in enumerate(durations):
        local = coefficients[i] / tf ** k[None, :]
        matrices.append(
            np.array([Polynomial(local[axis]) for axis in range(3)], dtype=object).reshape(3, 1)
        )
    return PiecewisePolynomial(matrices, breaks.tolist())


# ---- peaks and clearance -----------------------------------------------------------


def _poly_derivative(c: np.ndarray, n: int) -> np.ndarray:
    """Coefficients (ascending, last axis) of d^n/ds^n."""
    k = np.arange(c.shape[-1])
    return (c * _falling(k, n))[..., n:]


def _peak_norm(d: np.ndarray) -> float:
    """max over s in [0, 1] of |Σ_k d[:, k] s^k| (3-vector polynomial), exact.

    The maximum is at an end or at a root of d/ds |d|²/2 = d·d'; every root's
    real part (clipped to [0, 1]) is a candidate, so a root that rounding moved
    off the real axis is still evaluated (a candidate that is not a maximiser
    only gives a value below the maximum).
    """
    dd = _poly_derivative(d, 1)
    prod = np.zeros(d.shape[1] + dd.shape[1] - 1)
    for axis in range(3):
        prod += np.convolve(d[axis], dd[axis])
    nz = np.nonzero(np.abs(prod) > 0)[0]
    candidates = [0.0, 1.0]
    if len(nz) and nz[-1] > 0:
        roots = np.roots(prod[: nz[-1] + 1][::-1])
        candidates.extend(np.clip(roots.real, 0.0, 1.0).tolist())
    s = np.array(candidates)
    values = np.stack([np.polynomial.polynomial.polyval(s, d[axis]) for axis in range(3)])
    return float(np.max(np.linalg.norm(values, axis=0)))


def polynomial_peaks(
    coefficients: np.ndarray, durations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact per-segment peak speed [m/s] and peak |acceleration| [m/s²], each (M,)."""
    v = np.array(
        [_peak_norm(_poly_derivative(c, 1)) / tf for c, tf in zip(coefficients, durations)]
    )
    a = np.array(
        [_peak_norm(_poly_derivative(c, 2)) / tf**2 for c, tf in zip(coefficients, durations)]
    )
    return v, a


def trajectory_clearance(
    coefficients: np.ndarray,
    durations: np.ndarray,
    world,
    *,
    period: float,
    peak_accelerations: np.ndarray | None = None,
) -> tuple[np.ndarray, list]:
    """Rigorous lower bound [m] on each segment's clearance from the obstacles, (M,).

    Each segment is sampled at n = ceil(T_i / period) equal steps dt; the
    exact clearance of every chord between two samples (World.segment_clearances)
    less a_pk dt² / 8 (how far the curve can leave its chord) bounds the
    clearance of the curve between them. Returns the bounds and the nearest
    obstacle per segment; ConfigError, before sampling, when that takes more
    than quad_drake.limits.MAX_CLEARANCE_SAMPLES chords.
    """
    counts = [max(1, math.ceil(tf / period)) for tf in durations]
    check_clearance_samples(sum(counts), period=period, duration=float(np.sum(durations)))
    if peak_accelerations is None:
        peak_accelerations = polynomial_peaks(coefficients, durations)[1]
    p0, p1, owner, slack = [], [], [], []
    for i, (c, tf, n) in enumerate(zip(coefficients, durations, counts)):
        s = np.linspace(0.0, 1.0, n + 1)
        pts = np.stack([np.polynomial.polynomial.polyval(s, c[axis]) for axis in range(3)], 1)
        p0.append(pts[:-1])
        p1.append(pts[1:])
        owner.append(np.full(n, i))
        slack.append(np.full(n, peak_accelerations[i] * (tf / n) ** 2 / 8.0))
    values, names = world.segment_clearances(np.vstack(p0), np.vstack(p1))
    bound = values - np.concatenate(slack)
    segment_of = np.concatenate(owner)
    m = len(durations)
    out = np.full(m, np.inf)
    nearest = [None] * m
    for i in range(m):
        idx = np.nonzero(segment_of == i)[0]
        j = idx[int(np.argmin(bound[idx]))]
        out[i] = bound[j]
        nearest[i] = names[j]
    return out, nearest


def bounds_excess(coefficients: np.ndarray, bounds) -> np.ndarray:
    """How far [m] each segment leaves the box ``bounds`` (min, max), exactly; (M,).

    Each axis' extrema on a segment are at its ends or at real roots of its
    velocity polynomial (every root's clipped real part is a candidate, as in
    the peak computation). Zero for a segment inside the box.
    """
    lo, hi = np.asarray(bounds.min, dtype=float), np.asarray(bounds.max, dtype=float)
    out = np.zeros(len(coefficients))
    for i, c in enumerate(coefficients):
        for axis in range(3):
            d = _poly_derivative(c[axis], 1)
            nz = np.nonzero(np.abs(d) > 0)[0]
            s = [0.0, 1.0]
            if len(nz) and nz[-1] > 0:
                s.extend(np.clip(np.roots(d[: nz[-1] + 1][::-1]).real, 0.0, 1.0).tolist())
            x = np.polynomial.polynomial.polyval(np.array(s), c[axis])
            out[i] = max(out[i], lo[axis] - x.min(), x.max() - hi[axis])
    return out


# ---- time allocation and the planner ----------------------------------------------


def _softmax_durations(z: np.ndarray, total: float) -> np.ndarray:
    w = np.exp(np.concatenate([[0.0], z]) - np.max(np.concatenate([[0.0], z])))
    return total * w / w.sum()


def _scale_factor(sol: MinSnapSolution, cfg: MinSnapConfig) -> float:
    """Smallest α such that durations α T meet both limits (module docstring)."""
    v, a = polynomial_peaks(sol.coefficients, sol.durations)
    return max(float(v.max()) / cfg.speed_limit, math.sqrt(float(a.max()) / cfg.max_acceleration))


def _allocate(
    waypoints: np.ndarray, durations: np.ndarray, cfg: MinSnapConfig, counter: list, step
) -> np.ndarray:
    """Relative durations by cfg.time_allocation, starting from ``durations``;
    each QP is counted in ``counter[0]`` and reported to the progress ``step``."""
    m = len(durations)
    if cfg.time_allocation == "proportional" or m < 2 or cfg.allocation_evaluations == 0:
        return durations
    total = float(durations.sum())

    def objective(z):
        counter[0] += 1
        step.advance(
            counter[0],
            None,
            f"QPs solved ({cfg.time_allocation} time allocation, {len(waypoints)} waypoints)",
        )
        sol = solve_min_snap(
            waypoints, _softmax_durations(z, total), degree=cfg.degree, solver=cfg.solver
        )
        if cfg.time_allocation == "snap":
            return math.log(sol.cost)
        return math.log(_scale_factor(sol, cfg))

    z0 = np.log(durations[1:] / durations[0])
    res = minimize(
        objective,
        z0,
        method="Nelder-Mead",
        options={"maxfev": cfg.allocation_evaluations, "xatol": 1e-3, "fatol": 1e-6},
    )
    # Nelder-Mead's first simplex holds z0, so res.x is never worse than the start.
    return _softmax_durations(res.x, total)


@dataclass
class MinSnapTrajectory:
    """Minimum-snap position reference through the waypoints, checked for clearance."""

    position: PiecewisePolynomial  # 3 rows [m], breaks at the waypoint times [s]
    waypoints: np.ndarray  # (K, 3) m, the waypoints flown through (inserted ones included)
    breaks: np.ndarray  # (K,) s, time at which each waypoint is reached
    coefficients: np.ndarray  # (K-1, 3, degree+1), normalised-time coefficients
    clearance: float  # m, checked lower bound on the clearance of the whole trajectory
    nearest_obstacle: str | None  # obstacle where that bound is smallest
    inflation: float  # m, the clearance required (vehicle radius + safety margin)
    inserted_waypoints: int  # chord midpoints added to fix corner cutting
    solve_time_s: float  # s, wall time of planning (every QP, the search and the checks)
    solver: str  # Drake solver of the QPs
    qp_solves: int  # QPs solved in total
    snap_cost: float  # m²/s⁷, Σ ∫ |snap|² dt of the returned trajectory
    peak_speed: float  # m/s, exact
    peak_acceleration: float  # m/s², exact
    speed_limit: float  # m/s
    max_acceleration: float  # m/s²
    max_equality_residual: float  # of the last QP's normalised equality rows
    bounds_excess: float  # m, how far the trajectory leaves the map box (0 inside)
    config: MinSnapConfig = field(default_factory=MinSnapConfig)

    @property
    def total_duration(self) -> float:
        """Flight time [s] from the first to the last waypoint."""
        return float(self.breaks[-1] - self.breaks[0])

    @property
    def segment_durations(self) -> np.ndarray:
        """(K-1,) s."""
        return np.diff(self.breaks)

    def to_dict(self) -> dict:
        """JSON-friendly summary (clearance None in a world without obstacles)."""
        return {
            "total_duration_s": self.total_duration,
            "waypoints": self.waypoints.tolist(),
            "breaks_s": self.breaks.tolist(),
            "segment_durations_s": self.segment_durations.tolist(),
            "clearance_m": self.clearance if math.isfinite(self.clearance) else None,
            "nearest_obstacle": self.nearest_obstacle,
            "inflation_m": self.inflation,
            "inserted_waypoints": self.inserted_waypoints,
            "solve_time_s": self.solve_time_s,
            "solver": self.solver,
            "qp_solves": self.qp_solves,
            "snap_cost_m2_s7": self.snap_cost,
            "peak_speed_m_s": self.peak_speed,
            "peak_acceleration_m_s2": self.peak_acceleration,
            "speed_limit_m_s": self.speed_limit,
            "max_acceleration_m_s2": self.max_acceleration,
            "degree": self.config.degree,
            "time_allocation": self.config.time_allocation,
            "clearance_period_s": self.config.clearance_period,
            "bounds_excess_m": self.bounds_excess,
        }


def plan_min_snap_trajectory(
    plan,
    world,
    *,
    average_speed: float,
    max_acceleration: float,
    degree: int = 7,
    solver: str = "clarabel",
    time_allocation: str = "snap",
    allocation_evaluations: int = 400,
    clearance_period: float = 0.01,
    max_inserted_waypoints: int = 40,
    start_time: float = 0.0,
) -> MinSnapTrajectory:
    """Minimum-snap trajectory through ``plan.waypoints``, clear of ``world`` by plan.inflation.

    plan: a quad_drake.planning.PlanResult (waypoints, inflation); world: the
    World it was planned in. The settings are MinSnapConfig's fields. Rounds:
    allocate durations (starting from T_i ∝ length, or from the previous round),
    scale them to the limits, solve the QP, check the clearance and the map
    bounds; where a segment's clearance bound is below the inflation or it
    leaves the map, add its chord midpoint and repeat.

    Raises:
        ConfigError for invalid settings or a reference longer than
        quad_drake.limits.MAX_FLIGHT_DURATION_S; ValueError for repeated waypoints;
        MinSnapClearanceError when more than max_inserted_waypoints would be
        needed (the message names the segment, obstacle and clearance).
    """
    cfg = MinSnapConfig(
        average_speed=average_speed,
        max_acceleration=max_acceleration,
        degree=degree,
        solver=solver,
        time_allocation=time_allocation,
        allocation_evaluations=allocation_evaluations,
        clearance_period=clearance_period,
        max_inserted_waypoints=max_inserted_waypoints,
    ).validate(name="plan_min_snap_trajectory")
    if not math.isfinite(start_time):
        raise ValueError(f"start_time = {start_time!r}: must be finite")
    wps = np.asarray(plan.waypoints, dtype=float)
    if wps.ndim != 2 or wps.shape[1] != 3 or len(wps) < 2 or not np.all(np.isfinite(wps)):
        raise ValueError(
            f"plan.waypoints: expected a finite (K, 3) array with K >= 2, got shape {wps.shape}"
        )
    lengths = np.linalg.norm(np.diff(wps, axis=0), axis=1)
    for k, length in enumerate(lengths):
        if length <= 1e-9:
            raise ValueError(
                f"plan.waypoints[{k}] and [{k + 1}] coincide ({wps[k].tolist()}): "
                f"remove repeated waypoints"
            )
    with Step(f"min-snap trajectory through {len(wps)} waypoints") as step:
        return _plan_rounds(wps, lengths, world, float(plan.inflation), cfg, start_time, step)


def _plan_rounds(wps, lengths, world, inflation, cfg, start_time, step) -> MinSnapTrajectory:
    """plan_min_snap_trajectory's rounds: allocate, scale, solve, check, insert."""
    t0 = time.perf_counter()
    counter = [0]
    durations = lengths / cfg.average_speed
    inserted = 0
    while True:
        durations = _allocate(wps, durations, cfg, counter, step)
        sol = solve_min_snap(wps, durations, degree=cfg.degree, solver=cfg.solver)
        counter[0] += 1
        durations = durations * _scale_factor(sol, cfg) * _SCALE_SLACK
        check_reference_duration(
            float(durations.sum()),
            what=f"the min-snap reference through {len(wps)} waypoints",
            cause=(
                f"trajectory.average_speed = {cfg.average_speed!r} m/s and max_acceleration "
                f"= {cfg.max_acceleration!r} m/s^2 over {lengths.sum():.4g} m of path"
            ),
        )
        sol = solve_min_snap(
            wps, durations, degree=cfg.degree, solver=cfg.solver, start_time=start_time
        )
        counter[0] += 1
        v, a = polynomial_peaks(sol.coefficients, durations)
        clear, nearest = trajectory_clearance(
            sol.coefficients, durations, world, period=cfg.clearance_period, peak_accelerations=a
        )
        outside = bounds_excess(sol.coefficients, world.bounds)
        bad = np.nonzero((clear < inflation) | (outside > _BOUNDS_TOLERANCE))[0]
        if not len(bad):
            break
        if inserted + len(bad) > cfg.max_inserted_waypoints:
            i = int(bad[np.argmin(clear[bad] - outside[bad])])
            raise MinSnapClearanceError(
                f"min-snap segment {i} ({wps[i].tolist()} -> {wps[i + 1].tolist()}) "
                + (
                    f"keeps only {clear[i]:.4g} m from {nearest[i]} (< inflation {inflation:g} m)"
                    if clear[i] < inflation
                    else f"leaves the map bounds by {outside[i]:.3g} m"
                )
                + f"; {len(bad)} segment(s) still cut corners or leave the map after "
                f"{inserted} inserted waypoints (max_inserted_waypoints = "
                f"{cfg.max_inserted_waypoints})"
            )
        new_wps, new_durations = [wps[0]], []
        for i in range(len(durations)):
            if i in bad:
                new_wps.append(0.5 * (wps[i] + wps[i + 1]))
                new_durations.extend([durations[i] / 2.0] * 2)
            else:
                new_durations.append(durations[i])
            new_wps.append(wps[i + 1])
        wps, durations = np.array(new_wps), np.array(new_durations)
        inserted += len(bad)
    k = int(np.argmin(clear))
    return MinSnapTrajectory(
        position=sol.position,
        waypoints=wps.copy(),
        breaks=start_time + np.concatenate([[0.0], np.cumsum(durations)]),
        coefficients=sol.coefficients,
        clearance=float(clear[k]),
        nearest_obstacle=nearest[k],
        inflation=inflation,
        inserted_waypoints=inserted,
        solve_time_s=time.perf_counter() - t0,
        solver=sol.solver,
        qp_solves=counter[0],
        snap_cost=sol.cost,
        peak_speed=float(v.max()),
        peak_acceleration=float(a.max()),
        speed_limit=cfg.speed_limit,
        max_acceleration=cfg.max_acceleration,
        max_equality_residual=sol.max_equality_residual,
        bounds_excess=float(outside.max()),
        config=cfg,
    )
