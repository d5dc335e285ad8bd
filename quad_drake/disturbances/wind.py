"""Wind: mean velocity plus Dryden gusts, acting on the vehicle through quadratic drag.

The gusts are the MIL-HDBK-1797 Dryden shaping filters, V the airspeed and
L the MIL-HDBK-1797 length scales::

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
    H_v(s) = sigma_v sqrt(2 L_v / (pi V)) (1 + 2 sqrt(3) (L_v / V) s) / (1 + 2 (L_v / V) s)^2
    H_w(s) = the same as H_v with L_w, sigma_w

driven by unit white noise. (These are MIL-F-8785C's forms with its lateral
and vertical scales written as 2 L_v, 2 L_w.) The stationary variance of each
output is sigma^2 and the u autocorrelation is sigma_u^2 exp(-V tau / L_u).

The filters are realised offline: at construction the whole gust history
for the flight is drawn by the exact discretisation of each filter at
``sample_period`` (Van Loan's matrix exponential gives the transition
matrix and the covariance of the integrated noise, so the samples have
exactly the continuous filter's statistics at any period), starting from the
stationary distribution. WindForce plays the samples back by linear
interpolation (quad_drake.laws.wind): a continuous input with no discrete events to cut the
integrator's steps. Past the end of the history the gust holds its last
value.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit
from pydrake.systems.framework import LeafSystem
from scipy.linalg import expm, solve_continuous_lyapunov

from quad_drake.config import ConfigError
from quad_drake.disturbances.config import WindConfig
from quad_drake.laws import bind, warm_up
from quad_drake.laws import wind as wind_laws

__all__ = [
    "WindForce",
    "dryden_state_space",
    "gust_history",
    "gust_frame",
    "air_velocity_samples",
    "max_air_speed",
    "drag_force",
    "drag_force_bound",
]


def dryden_state_space(component: str, sigma: float, length_scale: float, airspeed: float):
    """(A, B, C) of the Dryden filter of ``component`` ("u", "v" or "w"), unit white noise in.

    C is scaled so that the stationary output variance C P C^T is sigma^2
    exactly, P the stationary state covariance (A P + P A^T + B B^T = 0);
    this fixes the sqrt(2 L / (pi V)) gains without a convention for the
    noise's spectral density.
    """
    if component == "u":
        T = length_scale / airspeed
        A, B, C = np.array([[-1.0 / T]]), np.array([[1.0 / T]]), np.array([[1.0]])
    elif component in ("v", "w"):
        T = 2.0 * length_scale / airspeed
        zero = 2.0 * math.sqrt(3.0) * length_scale / airspeed
        # (1 + zero s) / (1 + T s)^2 in controllable canonical form.
        A = np.array([[0.0, 1.0], [-1.0 / T**2, -2.0 / T]])
        B = np.array([[0.0], [1.0]])
        C = np.array([[1.0 / T**2, zero / T**2]])
    else:
        raise ValueError(f"component = {component!r}: must be 'u', 'v' or 'w'")
    P = solve_continuous_lyapunov(A, -B @ B.T)
    C = C * (sigma / math.sqrt((C @ P @ C.T).item()))
    return A, B, C


def _discretize(A: np.ndarray, B: np.ndarray, h: float):
    """Van Loan: (Ad, Qd) with x[k+1] = Ad x[k] + w[k], w ~ N(0, Qd), for unit white noise."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A
    M[:n, n:] = B @ B.T
    M[n:, n:] = A.T
    E = expm(M * h)
    Ad = E[n:, n:].T
    Qd = Ad @ E[:n, n:]
    return Ad, 0.5 * (Qd + Qd.T)


@functools.lru_cache(maxsize=64)
def _discrete_filter(component: str, length_scale: float, airspeed: float, h: float):
    """(C for sigma = 1, Ad, chol(P), chol(Qd)) of a Dryden filter sampled every h [s].

    The intensity sigma only scales C, so one discretization serves every sigma.
    """
    A, B, C = dryden_state_space(component, 1.0, length_scale, airspeed)
    Ad, Qd = _discretize(A, B, h)
    P = solve_continuous_lyapunov(A, -B @ B.T)
    return C[0], Ad, np.linalg.cholesky(P), np.linalg.cholesky(Qd)


@njit(cache=True)
def _filter_states(Ad, x0, noise):
    """x[0] = x0, x[k + 1] = Ad x[k] + noise[k]: the filter's states (n, order)."""
    n, order = noise.shape
    states = np.empty((n, order))
    x = x0.copy()
    for k in range(n):
        states[k] = x
        x = Ad @ x + noise[k]
    return states


def gust_frame(config: WindConfig) -> np.ndarray:
    """3x3 matrix whose columns are the u, v, w directions in the world frame.

    u: along the horizontal mean wind (world x when it has none), v: 90 deg
    to the left of u, horizontal, w: world z (up).
    """
    wx, wy = config.mean_velocity[0], config.mean_velocity[1]
    norm = math.hypot(wx, wy)
    ux, uy = (wx / norm, wy / norm) if norm > 0 else (1.0, 0.0)
    return np.array([[ux, -uy, 0.0], [uy, ux, 0.0], [0.0, 0.0, 1.0]])


#: Upper bound on a flight's gust samples (the history is drawn at construction).
MAX_GUST_SAMPLES = 2_000_000


def gust_history(config: WindConfig, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Seeded gust samples covering [0, duration]: (times (N,) [s], velocities (3, N) [m/s], world).

    Each component has its own random stream (spawned from the seed), so a
    longer history starts with the samples of a shorter one. All zero when
    the gusts are off.
    """
    g = config.gusts
    h = g.sample_period
    n = int(math.ceil(duration / h)) + 1
    if g.is_active and n > MAX_GUST_SAMPLES:
        raise ConfigError(
            f"wind.gusts.sample_period = {h!r} s gives {n:.3g} gust samples for {duration:.4g} s "
            f"of flight (> {MAX_GUST_SAMPLES:.0e}): use a longer period"
        )
    times = h * np.arange(n)
    local = np.zeros((3, n))
    if g.is_active:
        V = config.gust_airspeed
        streams = np.random.SeedSequence(g.seed).spawn(3)
        for i, (name, sigma, L) in enumerate(zip("uvw", g.intensity, g.length_scale)):
            if sigma == 0:
                continue
            C_unit, Ad, P_root, Qd_root = _discrete_filter(name, float(L), float(V), float(h))
            rng = np.random.default_rng(streams[i])
            x = P_root @ rng.standard_normal(Ad.shape[0])
            noise = rng.standard_normal((n, Ad.shape[0])) @ Qd_root.T
            local[i] = _filter_states(np.ascontiguousarray(Ad), x, noise) @ (sigma * C_unit)
    return times, gust_frame(config) @ local


def max_air_speed(config: WindConfig, duration: float) -> float:
    """max |v_air(t)| over [0, duration] [m/s] (exact: interpolation cannot exceed the samples)."""
    times, gusts = gust_history(config, duration)
    mean = np.asarray(config.mean_velocity, float).reshape(3, 1)
    return float(np.max(np.linalg.norm(gusts + mean, axis=0)))


def drag_force(k: float, air_velocity, velocity) -> np.ndarray:
    """F = k |v_air - v| (v_air - v) [N]: quadratic drag of the relative wind (quad_drake.laws.wind)."""
    return np.array(wind_laws.drag_force(k, *air_velocity, *velocity))


def air_velocity_samples(config: WindConfig, duration: float) -> tuple[float, np.ndarray]:
    """(sample period [s], mean wind plus gusts (3, N) [m/s]) from t = 0 over [0, duration]."""
    _, gusts = gust_history(config, duration)
    return config.gusts.sample_period, gusts + np.asarray(config.mean_velocity, float).reshape(3, 1)


class WindForce(LeafSystem):
    """The wind's drag on the vehicle as the plant's disturbance input.

    .. pydrake_system::

        name: WindForce
        input_ports:
        - state
        output_ports:
        - disturbance
        - wind_velocity

    - state (12): the plant's (true) state; its velocity [m/s] enters the drag.
    - disturbance (6): k |v_air - v| (v_air - v) [N] (world frame), then a
      zero body torque [N m]; v_air(t) = mean wind + Dryden gusts (see the
      module docstring), drawn for [0, duration] at construction.
    - wind_velocity (3): v_air(t) [m/s], world frame (for a plant whose own
      aerodynamics see the air, docs/equations.md §11).
    """

    def __init__(self, config: WindConfig, duration: float):
        LeafSystem.__init__(self)
        self.config = config.validate()
        self._period, self._air = air_velocity_samples(self.config, duration)
        self._drag = bind(wind_laws.drag_force, "numba")
        self._sampled = bind(wind_laws.sampled_value, "numba")
        warm_up(self._drag, *(0.0,) * 7)
        warm_up(self._sampled, self._air, 0, self._period, self._air.shape[1], 0.0)
        self.state_input_port = self.DeclareVectorInputPort("state", 12)
        self.disturbance_output_port = self.DeclareVectorOutputPort(
            "disturbance", 6, self._calc_disturbance
        )
        self.wind_velocity_output_port = self.DeclareVectorOutputPort(
            "wind_velocity",
            3,
            lambda context, output: output.SetFromVector(self._air_velocity(context)),
            {self.time_ticket()},
        )

    def _air_velocity(self, context) -> list:
        t, count = context.get_time(), self._air.shape[1]
        return [self._sampled(self._air, row, self._period, count, t) for row in range(3)]

    def _calc_disturbance(self, context, output):
        v = self.state_input_port.Eval(context)
        force = self._drag(
            self.config.drag_coefficient, *self._air_velocity(context), v[6], v[7], v[8]
        )
        output.SetFromVector(np.array([*force, 0.0, 0.0, 0.0]))


def drag_force_bound(
    k: float,
    air_speed: float,
    sampled_speed: float,
    other_acceleration: float,
    mass: float,
    dt: float,
) -> float:
    """Upper bound on |k |v_air - v| (v_air - v)| [N] between speed samples dt [s] apart.

    air_speed: max |v_air| [m/s]; sampled_speed: max |v| at the samples
    [m/s]; other_acceleration: bound on |a| from every other force [m/s^2].
    Between two samples |v| <= sampled_speed + A dt / 2 with A the bound on
    |a| there, A <= other_acceleration + k (air_speed + |v|)^2 / mass. So
    y = air_speed + max |v| satisfies alpha y^2 - y + c >= 0 with alpha =
    k dt / (2 mass), c = air_speed + sampled_speed + other_acceleration dt / 2,
    and, being c at dt = 0 and continuous in dt, y is at most the smaller
    root. inf when there is no real root (samples too sparse for a bound).
    """
    alpha = k * dt / (2.0 * mass)
    c = air_speed + sampled_speed + other_acceleration * dt / 2.0
    disc = 1.0 - 4.0 * alpha * c
    if disc < 0:
        return math.inf
    y = 2.0 * c / (1.0 + math.sqrt(disc))  # the smaller root, without cancellation
    return k * y * y
