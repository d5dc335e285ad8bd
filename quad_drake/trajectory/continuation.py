"""Trajectories that continue a moving reference and end at rest (docs/equations.md §17.4),
and the trajectory source that plays whichever one the online planner last handed it.

RestSegment: on [t0, t0 + T] the degree-7 polynomial p(tau) = sum_n c_n tau^n (tau = t - t0)
that starts at a state (p, v, a, j), so c_0 = p, c_1 = v, c_2 = a / 2, c_3 = j / 6, and
ends at rest at p1 (p = p1, v = a = j = 0 at tau = T): c_4..c_7 solve a 4 x 4 linear system
per axis. Past its end it holds p1 with every derivative zero. Joining one at the state of
the previous trajectory keeps position, velocity, acceleration and jerk continuous (the
flatness feed-forward's inputs); snap and crackle may jump there, as at the waypoints of
the rest-to-rest quintics.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

__all__ = ["RestSegment", "PlannedTrajectorySource", "allocate_rest_segment"]

_DEGREE = 7
#: d^k/dtau^k of tau^n = _FALLING[k, n] tau^(n - k).
_FALLING = np.array([[math.perm(n, k) for n in range(_DEGREE + 1)] for k in range(6)], dtype=float)


class RestSegment:
    """A degree-7 polynomial reference [m] from t0 [s] for T [s], then at rest.

    coefficients: (3, 8), c_n of each axis in powers of tau = t - t0. Immutable.
    """

    __slots__ = ("t0", "duration", "coefficients")

    def __init__(self, t0: float, duration: float, coefficients):
        self.t0 = float(t0)
        self.duration = float(duration)
        c = np.array(coefficients, dtype=float).reshape(3, _DEGREE + 1)
        c.setflags(write=False)
        self.coefficients = c

    def __deepcopy__(self, memo):
        return self  # immutable

    @classmethod
    def hover(cls, t0: float, position) -> RestSegment:
        """At rest at ``position`` [m] from t0 on."""
        c = np.zeros((3, _DEGREE + 1))
        c[:, 0] = position
        return cls(t0, 0.0, c)

    @classmethod
    def to_rest(cls, t0: float, state, end, duration: float) -> RestSegment:
        """From ``state`` (4, 3): p [m], v [m/s], a [m/s^2], j [m/s^3] at t0, to rest at
        ``end`` [m] after ``duration`` [s] > 0."""
        s = np.asarray(state, dtype=float).reshape(4, 3)
        T = float(duration)
        c = np.zeros((3, _DEGREE + 1))
        c[:, 0], c[:, 1], c[:, 2], c[:, 3] = s[0], s[1], s[2] / 2.0, s[3] / 6.0
        # Row k: the k-th derivative at tau = T of tau^4..tau^7, against what the known
        # coefficients leave to reach (p1, 0, 0, 0).
        A = np.array([[_FALLING[k, n] * T ** (n - k) for n in range(4, 8)] for k in range(4)])
        known = np.array(
            [[_FALLING[k, n] * T ** (n - k) if n >= k else 0.0 for n in range(4)] for k in range(4)]
        )
        target = np.zeros((4, 3))
        target[0] = end
        c[:, 4:] = np.linalg.solve(A, target - known @ c[:, :4].T).T
        return cls(t0, T, c)

    @property
    def end_time(self) -> float:
        """When it comes to rest [s]."""
        return self.t0 + self.duration

    @property
    def end_point(self) -> np.ndarray:
        """Where it comes to rest [m]."""
        return self.derivatives(self.end_time)[0]

    def derivatives(self, t: float, order: int = 5) -> np.ndarray:
        """(order + 1, 3): position [m] and its derivatives up to ``order`` (<= 5) at t [s];
        before t0 it is at its start state, after its end at rest."""
        tau = min(max(float(t) - self.t0, 0.0), self.duration)
        out = np.zeros((order + 1, 3))
        powers = tau ** np.arange(_DEGREE + 1)
        for k in range(order + 1):
            if k and t - self.t0 > self.duration:
                break  # at rest
            out[k] = self.coefficients[:, k:] @ (_FALLING[k, k:] * powers[: _DEGREE + 1 - k])
        return out

    def sample(self, times) -> np.ndarray:
        """(len(times), 3) positions [m] at ``times`` [s] (clamped to the segment)."""
        tau = np.clip(np.asarray(times, float) - self.t0, 0.0, self.duration)
        return (tau[:, None] ** np.arange(_DEGREE + 1)) @ self.coefficients.T

    def max_norms(self, samples: int = 64) -> tuple[float, float]:
        """(max |v| [m/s], max |a| [m/s^2]) over the segment, from ``samples`` points."""
        if self.duration == 0.0:
            return 0.0, 0.0
        tau = np.linspace(0.0, self.duration, samples)
        powers = tau[:, None] ** np.arange(_DEGREE + 1)
        v = powers[:, :_DEGREE] @ (self.coefficients[:, 1:] * _FALLING[1, 1:]).T
        a = powers[:, : _DEGREE - 1] @ (self.coefficients[:, 2:] * _FALLING[2, 2:]).T
        return (float(np.max(np.linalg.norm(v, axis=1))), float(np.max(np.linalg.norm(a, axis=1))))


def allocate_rest_segment(
    t0: float, state, end, *, average_speed: float, max_acceleration: float, max_tries: int = 30
) -> RestSegment:
    """A RestSegment from ``state`` to rest at ``end``: the duration starts at the
    straight distance / average_speed [m/s] (at least what stopping from the current
    speed takes at max_acceleration [m/s^2], and 0.1 s) and grows by 10 % until the
    sampled peak acceleration is within ``max_acceleration`` (at most ``max_tries``
    times): the shortest such duration, as the quintics' 80 % loop seeks."""
    s = np.asarray(state, dtype=float).reshape(4, 3)
    length = float(np.linalg.norm(np.asarray(end, float) - s[0]))
    speed = float(np.linalg.norm(s[1]))
    T = max(length / average_speed, speed / max_acceleration, 0.1)
    segment = RestSegment.to_rest(t0, s, end, T)
    for _ in range(max_tries):
        if segment.max_norms()[1] <= max_acceleration:
            break
        T *= 1.1
        segment = RestSegment.to_rest(t0, s, end, T)
    return segment


class PlannedTrajectorySource(LeafSystem):
    """The reference from the trajectory the online planner last handed over.

    .. pydrake_system::

        name: PlannedTrajectorySource
        input_ports:
        - trajectory
        output_ports:
        - reference
        - reference_jerk_snap
        - reference_crackle

    - trajectory (abstract): a RestSegment (the planner's current one).
    - reference (9): position [m], velocity [m/s], acceleration [m/s^2] at the context's
      time; reference_jerk_snap (6): jerk [m/s^3], snap [m/s^4]; reference_crackle (3)
      [m/s^5]: what TrajectorySource's outputs of a PiecewisePolynomial give.

    No state: every output is the input's trajectory at the context's time.
    """

    def __init__(self, start):
        LeafSystem.__init__(self)
        self.start_position = np.asarray(start, dtype=float)
        self.trajectory_input_port = self.DeclareAbstractInputPort(
            "trajectory", AbstractValue.Make(RestSegment.hover(0.0, self.start_position))
        )
        # The three outputs share one evaluation of the trajectory per time.
        self._derivatives = self.DeclareCacheEntry(
            "derivatives",
            ValueProducer(
                allocate=lambda: AbstractValue.Make(np.zeros((6, 3))),
                calc=lambda c, value: value.set_value(
                    self.trajectory_input_port.Eval(c).derivatives(c.get_time())
                ),
            ),
            prerequisites_of_calc={
                self.time_ticket(),
                self.input_port_ticket(self.trajectory_input_port.get_index()),
            },
        )
        self.reference_output_port = self.DeclareVectorOutputPort(
            "reference",
            9,
            lambda c, o: o.SetFromVector(self._rows(c, 0, 3)),
            prerequisites_of_calc={self._derivatives.ticket()},
        )
        self.jerk_snap_output_port = self.DeclareVectorOutputPort(
            "reference_jerk_snap",
            6,
            lambda c, o: o.SetFromVector(self._rows(c, 3, 5)),
            prerequisites_of_calc={self._derivatives.ticket()},
        )
        self.crackle_output_port = self.DeclareVectorOutputPort(
            "reference_crackle",
            3,
            lambda c, o: o.SetFromVector(self._rows(c, 5, 6)),
            prerequisites_of_calc={self._derivatives.ticket()},
        )

    def _rows(self, context, first: int, last: int) -> np.ndarray:
        return self._derivatives.Eval(context)[first:last].ravel()
