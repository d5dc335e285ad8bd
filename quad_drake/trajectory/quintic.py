"""Rest-to-rest quintic segments through the waypoints, as one Drake PiecewisePolynomial.

For each straight segment r_i -> r_f (``docs/equations.md`` §4, the
paper's Eq 18-22 corrected), with t_f the segment duration and τ the time since
the segment started:

    r(τ) = r_i + a3 τ³ + a4 τ⁴ + a5 τ⁵,
    a3 = 10 Δr / t_f³,  a4 = -15 Δr / t_f⁴,  a5 = 6 Δr / t_f⁵,  Δr = r_f - r_i.

Position, velocity and acceleration are zero-velocity/zero-acceleration at both
ends (C² across waypoints; jerk jumps). All three axes share one t_f, so the
vehicle stays on the straight segment. The polynomial coefficients are stored
exactly in the PiecewisePolynomial, so ``traj.derivative(k)`` is exact for any
k (velocity, acceleration, jerk, snap) and
``TrajectorySource(traj, output_derivative_order=2)`` outputs
[position; velocity; acceleration] (9 values).

Timing (the paper's speed-reduction loop): t_f = L / V_avg with L = |Δr|; the
peak acceleration of the quintic is a_pk = (10/√3) L / t_f²; while
a_pk > a_max, V_avg <- speed_reduction * V_avg (0.8 in the paper) and t_f is
recomputed. The number of reductions is recorded per segment.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.trajectories import PiecewisePolynomial

from quad_drake.config import ConfigError, check_positive
from quad_drake.kinds import TRAJECTORY_KINDS
from quad_drake.limits import check_reference_duration

__all__ = [
    "TRAJECTORY_KINDS",
    "TrajectoryConfig",
    "SegmentTiming",
    "QuinticTrajectory",
    "quintic_segment_timing",
    "plan_quintic_trajectory",
    "PEAK_ACCELERATION_FACTOR",
    "PEAK_SPEED_FACTOR",
]

PEAK_ACCELERATION_FACTOR = 10.0 / math.sqrt(3.0)  # a_pk = this * L / t_f² (at s = 1/2 ∓ √3/6)
PEAK_SPEED_FACTOR = 15.0 / 8.0  # v_pk = this * L / t_f (at s = 1/2)
_MAX_REDUCTIONS = 10_000  # the loop always ends (a_pk ∝ V²), but slowly for a factor near 1


@dataclass
class TrajectoryConfig:
    """Trajectory settings (YAML: the scenario's ``trajectory:`` block)."""

    kind: str = "quintic"  # "quintic" (rest at every waypoint) or "min_snap" (passes through)
    average_speed: float = 3.0  # m/s, first-guess average speed V_avg of every segment
    max_acceleration: float = 1.0  # m/s², a_max, bound on each segment's peak |acceleration|
    speed_reduction: float = 0.8  # factor (0, 1) applied to V_avg while a_pk > a_max (paper: 80 %)

    def validate(self, *, name: str = "trajectory") -> "TrajectoryConfig":
        """Raises ConfigError naming the first invalid field; returns self."""
        if self.kind not in TRAJECTORY_KINDS:
            raise ConfigError(
                f"{name}.kind = {self.kind!r}: valid kinds are {', '.join(TRAJECTORY_KINDS)}"
            )
        check_positive(name, "average_speed", self.average_speed)
        check_positive(name, "max_acceleration", self.max_acceleration)
        check_positive(name, "speed_reduction", self.speed_reduction)
        if not self.speed_reduction < 1.0:
            raise ConfigError(
                f"{name}.speed_reduction = {self.speed_reduction!r}: must be in (0, 1)"
            )
        return self


@dataclass(frozen=True)
class SegmentTiming:
    """Result of the speed-reduction loop for one segment."""

    length: float  # m, L = |Δr|
    duration: float  # s, t_f = L / average_speed
    average_speed: float  # m/s, final V_avg (after the reductions)
    peak_speed: float  # m/s, (15/8) V_avg at mid-segment
    peak_acceleration: float  # m/s², (10/√3) L / t_f²
    reductions: int  # number of times V_avg was multiplied by speed_reduction


def quintic_segment_timing(
    length: float, *, average_speed: float, max_acceleration: float, speed_reduction: float = 0.8
) -> SegmentTiming:
    """The paper's loop for one segment of ``length`` [m] (equations.md §4).

    Starts from ``average_speed`` [m/s]; while the quintic's peak acceleration
    exceeds ``max_acceleration`` [m/s²], multiplies the speed by
    ``speed_reduction``.
    """
    TrajectoryConfig(
        average_speed=average_speed,
        max_acceleration=max_acceleration,
        speed_reduction=speed_reduction,
    ).validate(name="quintic_segment_timing")
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"segment length = {length!r}: must be a finite number > 0 (m)")
    speed = float(average_speed)
    reductions = 0
    while True:
        duration = length / speed
        peak = PEAK_ACCELERATION_FACTOR * length / duration**2
        if peak <= max_acceleration:
            break
        if reductions >= _MAX_REDUCTIONS:  # e.g. speed_reduction = 0.9999999
            raise ConfigError(
                f"trajectory.speed_reduction = {speed_reduction!r}: {_MAX_REDUCTIONS} reductions "
                f"of average_speed = {average_speed!r} m/s still leave a {length:.4g} m "
                f"segment's peak acceleration above max_acceleration = {max_acceleration!r} "
                f"m/s^2: use a smaller factor"
            )
        speed *= speed_reduction
        reductions += 1
    return SegmentTiming(
        length=float(length),
        duration=duration,
        average_speed=speed,
        peak_speed=PEAK_SPEED_FACTOR * speed,
        peak_acceleration=peak,
        reductions=reductions,
    )


@dataclass
class QuinticTrajectory:
    """Position reference through the waypoints, with per-segment timing."""

    position: PiecewisePolynomial  # 3 rows [m], breaks at the waypoint times [s]
    waypoints: np.ndarray  # (K, 3) m
    breaks: np.ndarray  # (K,) s, time at which each waypoint is reached
    segments: list[SegmentTiming]  # K-1 entries

    @property
    def total_duration(self) -> float:
        """Flight time [s] from the first to the last waypoint."""
        return float(self.breaks[-1] - self.breaks[0])

    @property
    def segment_lengths(self) -> np.ndarray:
        """(K-1,) m."""
        return np.array([s.length for s in self.segments])

    @property
    def segment_durations(self) -> np.ndarray:
        """(K-1,) s."""
        return np.array([s.duration for s in self.segments])

    @property
    def segment_average_speeds(self) -> np.ndarray:
        """(K-1,) m/s, final average speed of each segment."""
        return np.array([s.average_speed for s in self.segments])

    @property
    def segment_peak_accelerations(self) -> np.ndarray:
        """(K-1,) m/s²."""
        return np.array([s.peak_acceleration for s in self.segments])

    @property
    def segment_reductions(self) -> np.ndarray:
        """(K-1,) int, number of speed reductions per segment."""
        return np.array([s.reductions for s in self.segments], dtype=int)

    def to_dict(self) -> dict:
        """JSON-friendly summary (per segment and totals)."""
        return {
            "total_duration_s": self.total_duration,
            "segments": [
                {
                    "length_m": s.length,
                    "duration_s": s.duration,
                    "average_speed_m_s": s.average_speed,
                    "peak_speed_m_s": s.peak_speed,
                    "peak_acceleration_m_s2": s.peak_acceleration,
                    "reductions": s.reductions,
                }
                for s in self.segments
            ],
        }


def plan_quintic_trajectory(
    waypoints,
    *,
    average_speed: float,
    max_acceleration: float,
    speed_reduction: float = 0.8,
    start_time: float = 0.0,
) -> QuinticTrajectory:
    """One rest-to-rest quintic per segment of ``waypoints`` ((K, 3) m, K >= 2).

    Each segment's duration comes from :func:`quintic_segment_timing`. The
    segments are concatenated in time starting at ``start_time`` [s] into a
    3-row PiecewisePolynomial with exact coefficients.

    Raises:
        ValueError (ConfigError for the settings) naming the bad argument:
        non-positive speed or acceleration, a reduction factor outside (0, 1),
        fewer than two waypoints, non-finite values, repeated waypoints, a
        reference longer than quad_drake.limits.MAX_FLIGHT_DURATION_S.
    """
    TrajectoryConfig(
        average_speed=average_speed,
        max_acceleration=max_acceleration,
        speed_reduction=speed_reduction,
    ).validate(name="plan_quintic_trajectory")
    p = np.asarray(waypoints, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
        raise ValueError(f"waypoints: expected a (K, 3) array with K >= 2, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("waypoints: all coordinates must be finite")
    if not math.isfinite(start_time):
        raise ValueError(f"start_time = {start_time!r}: must be finite")
    lengths = np.linalg.norm(np.diff(p, axis=0), axis=1)
    for k, length in enumerate(lengths):
        if length <= 1e-9:
            raise ValueError(
                f"waypoints[{k}] and waypoints[{k + 1}] coincide ({p[k].tolist()}; "
                f"segment length {length:.3g} m): remove repeated waypoints"
            )
    segments = [
        quintic_segment_timing(
            float(length),
            average_speed=average_speed,
            max_acceleration=max_acceleration,
            speed_reduction=speed_reduction,
        )
        for length in lengths
    ]
    breaks = start_time + np.concatenate([[0.0], np.cumsum([s.duration for s in segments])])
    check_reference_duration(
        breaks[-1] - start_time,
        what=f"the quintic reference through {len(p)} waypoints",
        cause=(
            f"trajectory.average_speed = {average_speed!r} m/s and max_acceleration = "
            f"{max_acceleration!r} m/s^2 over {lengths.sum():.4g} m of path"
        ),
    )
    matrices = []
    for k, seg in enumerate(segments):
        dr = p[k + 1] - p[k]
        tf = seg.duration
        rows = [
            Polynomial(
                np.array(
                    [
                        p[k, i],
                        0.0,
                        0.0,
                        10.0 * dr[i] / tf**3,
                        -15.0 * dr[i] / tf**4,
                        6.0 * dr[i] / tf**5,
                    ]
                )
            )
            for i in range(3)
        ]
        matrices.append(np.array(rows, dtype=object).reshape(3, 1))
    position = PiecewisePolynomial(matrices, breaks.tolist())
    return QuinticTrajectory(
        position=position, waypoints=p.copy(), breaks=breaks, segments=segments
    )
