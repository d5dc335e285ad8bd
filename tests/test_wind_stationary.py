"""Dryden gusts are stationary from the first sample on.

A flight is a short window of a turbulence field that has been blowing for
ever, so the gust state at t = 0 must already have the stationary
distribution. Started from rest instead, the u gust (first order,
time constant L_u / V) has the variance sigma^2 (1 - exp(-2 V t / L_u)) at
t and a 37.5 s flight at V = 1 m/s with L_u = 67.37 m sees about 0.40
sigma^2 of gust energy. Both checks average over independent seeds, with
tolerances from the sample size.
"""

import math

import numpy as np
from scipy.stats import chi2

from quad_drake.disturbances.config import GustConfig, WindConfig
from quad_drake.disturbances.wind import gust_history

#: Two-sided probability of a false alarm of each statistical check.
FALSE_ALARM = 1e-6


def local_gusts(intensity, seed, duration, sample_period=0.05):
    """(u, v, w) gust samples [m/s] in calm mean wind (u is world x, v world y, w world z)."""
    config = WindConfig(
        gusts=GustConfig(intensity=list(intensity), sample_period=sample_period, seed=seed)
    )
    return gust_history(config, duration)[1]


def assert_variance(x, sigma, what):
    """x: independent N(0, sigma^2) draws, checked by the chi-square law of sum (x / sigma)^2."""
    low, high = chi2.ppf(FALSE_ALARM / 2, len(x)), chi2.isf(FALSE_ALARM / 2, len(x))
    assert low < np.sum((x / sigma) ** 2) < high, (what, np.mean(x**2) / sigma**2)


def test_lateral_and_vertical_gusts_at_t0_have_the_stationary_variance():
    sigma, seeds = np.array([0.0, 0.8, 0.5]), 150  # u: below, with its window
    first = np.array([local_gusts(sigma, seed, 0.0)[:, 0] for seed in range(seeds)])
    assert_variance(first[:, 1], sigma[1], "v")
    assert_variance(first[:, 2], sigma[2], "w")


def test_u_gust_at_t0_and_over_a_short_flight_has_the_stationary_variance():
    # Default MIL-HDBK-1797 scales, calm mean wind: V = 1 m/s, L_u = 67.37 m,
    # so the 37.5 s window is about half a correlation time.
    sigma, h, duration, seeds = 1.0, 0.5, 37.5, 250
    L, V = GustConfig().length_scale[0], 1.0
    u = np.array([local_gusts([sigma, 0.0, 0.0], seed, duration, h)[0] for seed in range(seeds)])
    assert_variance(u[:, 0], sigma, "u at t = 0")
    energy = np.mean(u**2, axis=1)
    # The window mean of u^2 over samples u_j of a zero-mean Gaussian process with
    # covariance C_jk has expectation mean_j C_jj and variance 2 sum_jk C_jk^2 / n^2
    # (Isserlis). Stationary: C_jk = sigma^2 rho(|j - k| h), rho(tau) = exp(-V tau / L).
    # From rest: C_jk = sigma^2 (rho(|j - k| h) - rho((j + k) h)).
    n = int(math.ceil(duration / h)) + 1
    j, k = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    stationary = sigma**2 * np.exp(-V * np.abs(j - k) * h / L)
    from_rest = stationary - sigma**2 * np.exp(-V * (j + k) * h / L)
    # Normal approximation of the mean over the seeds, 5 standard errors
    # (one window mean is far from normal; 250 of them are close enough).
    tol = 5 * math.sqrt(2 * np.sum(stationary**2) / n**2 / seeds)
    assert abs(np.mean(energy) - sigma**2) < tol, (np.mean(energy), tol)
    # The check can tell the two apart: started from rest, the estimate would lie
    # beyond the tolerance by 5 of its own standard errors.
    rest_mean = np.trace(from_rest) / n
    rest_error = math.sqrt(2 * np.sum(from_rest**2) / n**2 / seeds)
    assert sigma**2 - rest_mean - tol > 5 * rest_error, (rest_mean, rest_error, tol)
