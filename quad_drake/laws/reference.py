"""A piecewise polynomial reference and its derivatives, from packed coefficients.

The batched system evaluates each mission's trajectory itself instead of
through a TrajectorySource per mission: segment k of a mission spans
[breaks[k], breaks[k + 1]) and holds, per row, the coefficients c_0..c_d
of its polynomial in (t - breaks[k]), as PiecewisePolynomial stores them.
"""

from quad_drake.laws.binding import law
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["segment_at", "reference_derivatives"]


@law
def segment_at(breaks, first, last, t):
    """The segment index k in [first, last) with breaks[k] <= t < breaks[k + 1], clamped."""
    lo, hi = first, last - 1
    if t <= breaks[first]:
        return first
    if t >= breaks[last]:
        return last - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if breaks[mid] <= t:
            lo = mid
        else:
            hi = mid - 1
    return lo


@law
def reference_derivatives(breaks, coefficients, first, last, t, orders, out):
    """Derivatives 0..orders-1 of the 3 rows at time t (clamped to the span; orders 3 and up
    zero from the end on) into out (orders, 3).

    Each derivative is the polynomial's coefficients differentiated as
    PiecewisePolynomial.derivative does (c_i i), evaluated by Horner's rule.
    """
    k = segment_at(breaks, first, last, t)
    tc = min(max(t, breaks[first]), breaks[last])
    dt = tc - breaks[k]
    degree = coefficients.shape[2] - 1
    past_end = t >= breaks[last]
    for row in range(3):
        for order in range(orders):
            value = 0.0
            # From the end on the jerk and snap are zero (simulation._jerk_and_snap holds
            # zero there), while the position, velocity and acceleration hold.
            if not (past_end and order >= 3):
                for i in range(degree, order - 1, -1):
                    c = coefficients[k, row, i]
                    for j in range(order):
                        c = c * (i - j)
                    value = value * dt + c
            out[order, row] = value
