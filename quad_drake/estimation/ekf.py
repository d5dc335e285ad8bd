"""ErrorStateEkf: an error-state Kalman filter on the IMU, corrected by the mocap (§15).

The filter's arithmetic is plain NumPy on floats (module functions, so the tests can call
them); the Euler view it hands the controllers comes from the laws of laws/rotation.py, the
same the plant's `state` output uses.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.config import ConfigError, check_positive
from quad_drake.estimation.config import EstimatorConfig
from quad_drake.laws import bind, rotation
from quad_drake.sensors.config import ImuConfig, MocapConfig

__all__ = [
    "ErrorStateEkf",
    "ESTIMATE_NAMES",
    "ERROR_STATE_NAMES",
    "N_ESTIMATE",
    "N_ERROR",
    "quaternion_product",
    "quaternion_exp",
    "quaternion_log",
    "rotation_of",
    "propagate",
    "mocap_update",
    "skew",
]

#: The nominal state (the `estimate` output): position [m], velocity [m/s] (world), the
#: attitude quaternion (w, x, y, z) world-from-body, accelerometer bias [m/s^2] and gyro
#: bias [rad/s] (body axes).
ESTIMATE_NAMES = (
    "x",
    "y",
    "z",
    "xdot",
    "ydot",
    "zdot",
    "qw",
    "qx",
    "qy",
    "qz",
    "bax",
    "bay",
    "baz",
    "bgx",
    "bgy",
    "bgz",
)
#: The error state (P's order): dp [m], dv [m/s] (world), dtheta [rad] (BODY frame: the
#: true attitude is q (x) Exp(dtheta)), dba [m/s^2], dbg [rad/s].
ERROR_STATE_NAMES = (
    "dx",
    "dy",
    "dz",
    "dvx",
    "dvy",
    "dvz",
    "dthx",
    "dthy",
    "dthz",
    "dbax",
    "dbay",
    "dbaz",
    "dbgx",
    "dbgy",
    "dbgz",
)
N_ESTIMATE, N_ERROR = 16, 15
_META = ("imu_ticks", "entries", "fused", "rejected", "lost", "yaw", "time")


def skew(v) -> np.ndarray:
    """[v]_x, the matrix of v x (.)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def quaternion_product(a, b) -> np.ndarray:
    """a (x) b, Hamilton product of (w, x, y, z) quaternions (R(a b) = R(a) R(b))."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def quaternion_exp(v) -> np.ndarray:
    """Exp(v): the unit quaternion of the rotation by |v| [rad] about v / |v|."""
    v = np.asarray(v, float)
    angle = float(np.linalg.norm(v))
    if angle < 1e-12:
        return np.array([1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]]) / math.sqrt(
            1.0 + 0.25 * angle * angle
        )
    s = math.sin(0.5 * angle) / angle
    return np.array([math.cos(0.5 * angle), s * v[0], s * v[1], s * v[2]])


def quaternion_log(q) -> np.ndarray:
    """Log(q): the rotation vector [rad] of the unit quaternion q (angle in [0, pi])."""
    q = np.asarray(q, float)
    if q[0] < 0:
        q = -q  # the same rotation, the shorter way
    n = float(np.linalg.norm(q[1:]))
    if n < 1e-12:
        return 2.0 * q[1:] / q[0]
    return 2.0 * math.atan2(n, q[0]) / n * q[1:]


# The plant's conversions (laws/rotation.py), on floats.
_ROTATION = bind(rotation.rotation_from_quaternion, "drake")
_EULER = bind(rotation.euler_from_rotation, "drake")


def rotation_of(q) -> np.ndarray:
    """R(q), body to world, for a quaternion (w, x, y, z): laws.rotation's
    rotation_from_quaternion (which gives the columns) as a matrix."""
    return np.array(_ROTATION(*q), float).T


def _unwrapped(yaw: float, previous: float) -> float:
    """yaw [rad] shifted by whole turns to within pi of previous [rad]."""
    return yaw + 2 * math.pi * round((previous - yaw) / (2 * math.pi))


def _nominal_step(x, f, w, dt, gravity):
    """The nominal state x (16) carried dt [s] on the bias-corrected specific force f
    [m/s^2] and body rate w [rad/s]: p + v dt + a dt^2 / 2, v + a dt, q Exp(w dt) with
    a = R f - g e_z; the biases kept. Returns (x_next, R, Exp(w dt))."""
    p, v, q = x[0:3], x[3:6], x[6:10]
    R = rotation_of(q)
    a = R @ f - np.array([0.0, 0.0, gravity])
    dq = quaternion_exp(w * dt)
    q_next = quaternion_product(q, dq)
    q_next = q_next / np.linalg.norm(q_next)
    return (np.concatenate([p + v * dt + 0.5 * dt * dt * a, v + a * dt, q_next, x[10:16]]), R, dq)


def propagate(x, P, u, dt, gravity, noise, u_previous=None) -> tuple[np.ndarray, np.ndarray]:
    """One IMU step (§15.2): the nominal state x (16) and covariance P (15 x 15) at t_{k-1}
    carried to t_k = t_{k-1} + dt [s] by the sample u (6: specific force [m/s^2], body rates
    [rad/s]) taken at t_{k-1}. noise: EstimatorConfig.noise's dict.

    With u_previous, the sample taken at t_{k-2}, the step's mean specific force and rate
    are extrapolated from both (Adams-Bashforth 2: 3/2 u - 1/2 u_previous, the older force
    first rotated into the body axes at t_{k-1}): second order in dt, where the held
    sample alone lags the motion by half a step. Without it (the first step), u is held."""
    ba, bg = x[10:13], x[13:16]
    f = u[0:3] - ba
    w = u[3:6] - bg
    if u_previous is not None:
        w_previous = u_previous[3:6] - bg
        f = 1.5 * f - 0.5 * rotation_of(quaternion_exp(-w_previous * dt)) @ (u_previous[0:3] - ba)
        w = 1.5 * w - 0.5 * w_previous
    x_next, R, dq = _nominal_step(x, f, w, dt, gravity)
    eye = np.eye(3)
    F = np.eye(N_ERROR)
    F[0:3, 3:6] = eye * dt
    F[0:3, 6:9] = -0.5 * dt * dt * R @ skew(f)
    F[0:3, 9:12] = -0.5 * dt * dt * R
    F[3:6, 6:9] = -dt * R @ skew(f)
    F[3:6, 9:12] = -dt * R
    F[6:9, 6:9] = rotation_of(dq).T
    F[6:9, 12:15] = -eye * dt
    # The noise of the held sample (variance N^2 rate = N^2 / dt per axis) over the step,
    # and the biases' random walk (K^2 dt per step).
    na2 = noise["accel_noise_density"] ** 2 / dt
    ng2 = noise["gyro_noise_density"] ** 2 / dt
    Q = np.zeros((N_ERROR, N_ERROR))
    # R n R^T = n I for isotropic n: the world-frame blocks need no R.
    Q[0:3, 0:3] = eye * na2 * 0.25 * dt**4
    Q[0:3, 3:6] = Q[3:6, 0:3] = eye * na2 * 0.5 * dt**3
    Q[3:6, 3:6] = eye * na2 * dt * dt
    Q[6:9, 6:9] = eye * ng2 * dt * dt
    Q[9:12, 9:12] = eye * noise["accel_random_walk"] ** 2 * dt
    Q[12:15, 12:15] = eye * noise["gyro_random_walk"] ** 2 * dt
    P_next = F @ P @ F.T + Q
    return x_next, 0.5 * (P_next + P_next.T)


def mocap_update(x, P, z, noise, gate=0.0) -> tuple[np.ndarray, np.ndarray, float, bool]:
    """Fuses one mocap fix z (7: position [m], quaternion (w, x, y, z)) into x, P (§15.3).

    Returns (x, P, d2, fused): d2 the innovation's squared Mahalanobis distance; with
    gate > 0 a fix with d2 > gate is not fused (x, P returned unchanged)."""
    p, q = x[0:3], x[6:10]
    residual = np.concatenate(
        [z[0:3] - p, quaternion_log(quaternion_product(q * [1, -1, -1, -1], z[3:7]))]
    )
    H = np.zeros((6, N_ERROR))
    H[0:3, 0:3] = np.eye(3)
    H[3:6, 6:9] = np.eye(3)
    Rm = np.diag([noise["position_std"] ** 2] * 3 + [noise["attitude_std"] ** 2] * 3)
    S = H @ P @ H.T + Rm
    S_inv = np.linalg.inv(0.5 * (S + S.T))
    d2 = float(residual @ S_inv @ residual)
    if gate > 0 and d2 > gate:
        return x, P, d2, False
    K = P @ H.T @ S_inv
    dx = K @ residual
    A = np.eye(N_ERROR) - K @ H
    P = A @ P @ A.T + K @ Rm @ K.T  # Joseph form
    dtheta = dx[6:9]
    q_new = quaternion_product(q, quaternion_exp(dtheta))
    x = np.concatenate(
        [
            x[0:3] + dx[0:3],
            x[3:6] + dx[3:6],
            q_new / np.linalg.norm(q_new),
            x[10:13] + dx[9:12],
            x[13:16] + dx[12:15],
        ]
    )
    # The reset: the error is now about the corrected nominal attitude (Sola 2017, §7.2).
    G = np.eye(N_ERROR)
    G[6:9, 6:9] -= skew(0.5 * dtheta)
    P = G @ P @ G.T
    return x, 0.5 * (P + P.T), d2, True


class ErrorStateEkf(LeafSystem):
    """An error-state EKF: IMU propagation, mocap position and attitude updates, biases.

    .. pydrake_system::

        name: ErrorStateEkf
        input_ports:
        - imu
        - mocap
        output_ports:
        - estimated_state
        - estimate
        - covariance_diagonal
        - covariance
        - estimate_time
        - specific_force

    - imu (6): ImuSensor's output: specific force [m/s^2] then body rates [rad/s] (body).
    - mocap (8): MocapSensor's output: position [m], quaternion (w, x, y, z), valid (0/1).
    - estimated_state (12): the Euler 12-state the controllers read [p (m), (roll, pitch,
      yaw) (rad, ZYX, from q; yaw unwrapped, continuous), v (m/s), Euler rates (rad/s)]; the
      rates are W(eta) (gyro - b_g) (laws.rotation.euler_rates) from the latest IMU sample
      (direct feedthrough from imu), and the estimate of the last IMU tick t_k is carried
      to the context's time t (< t_k + 1/rate) on that sample: p + v dt + a dt^2 / 2,
      v + a dt, q Exp(omega dt), with a = R (f - b_a) - g e_z (the rates stay the
      sample's: nothing measures the angular acceleration).
    - estimate (16): the nominal state, ESTIMATE_NAMES: p [m], v [m/s], q (w, x, y, z)
      world-from-body, b_a [m/s^2], b_g [rad/s].
    - covariance_diagonal (15): diag P, the variances of ERROR_STATE_NAMES (m^2, (m/s)^2,
      rad^2 (body frame), (m/s^2)^2, (rad/s)^2).
    - covariance (225): P itself, row-major.
    - estimate_time (1): the time [s] the estimate is of (the last IMU tick).
    - specific_force (3): the latest accelerometer sample less the estimated bias b_a
      [m/s^2] (body): what the drag-aware observer (equations.md §16) reads.

    Discrete state: the nominal state (16), P (225), a history of the last IMU ticks (each:
    time, nominal state, P, and the IMU sample that carried it to the next tick) long enough
    to reach back to the oldest mocap fix in flight, and counters (_META). Two periodic
    updates, both offset 0:

    - every 1/imu.rate s: propagation with the IMU sample held since the previous tick (the
      pre-update output Drake hands every update at t_k is the sample taken at t_{k-1}:
      exactly the one that spans [t_{k-1}, t_k]); the first tick, at t = 0, only starts.
    - every 1/mocap.rate s: when the mocap reads valid, the fix it holds was taken
      (latency x rate + 1) mocap periods earlier (latency, then one period of hold); it is
      fused into the history's entry of that time and the later entries are re-propagated
      through their stored IMU samples (delayed fusion by re-propagation: the result is
      the filter that had the fix on time). A fix older than the history is dropped.

    Before the first fix the filter dead-reckons from its initial state on the IMU alone.
    """

    def __init__(
        self,
        config: EstimatorConfig,
        imu: ImuConfig,
        mocap: MocapConfig,
        gravity: float,
        initial_state,
    ):
        LeafSystem.__init__(self)
        self.config = config.validate()
        self.imu_config = imu.validate()
        self.mocap_config = mocap.validate()
        check_positive("estimator", "gravity", gravity)
        self.gravity = float(gravity)
        x0 = np.asarray(initial_state, float)
        if x0.shape != (12,) or not np.all(np.isfinite(x0)):
            raise ConfigError(
                f"estimator initial_state = {initial_state!r}: must be 12 "
                f"finite numbers (the Euler 12-state)"
            )
        self.noise = self.config.noise(imu, mocap)
        self.dt = 1.0 / imu.rate
        self.mocap_period = 1.0 / mocap.rate
        self.delay = int(round(mocap.latency * mocap.rate))
        #: How old a fix is when the filter reads it [s].
        self.fix_age = (self.delay + 1) * self.mocap_period
        self.history_length = int(math.ceil(self.fix_age / self.dt + 1e-9)) + 2
        self._entry = 2 + N_ESTIMATE + N_ERROR * N_ERROR + 12
        c = self.config
        q0 = np.array(rotation.quaternion_from_euler(*x0[3:6]), float)
        nominal = np.concatenate([x0[0:3], x0[6:9], q0, np.zeros(6)])
        sd = np.array(
            [c.initial_position_std] * 3
            + [c.initial_velocity_std] * 3
            + [c.initial_attitude_std] * 3
            + [c.initial_accel_bias_std] * 3
            + [c.initial_gyro_bias_std] * 3
        )
        P0 = np.diag(sd * sd)
        history = np.zeros(self.history_length * self._entry)
        history[: self._entry] = self._pack(0.0, nominal, P0, None, np.zeros(6))
        meta = np.array([0.0, 1.0, 0.0, 0.0, 0.0, x0[5], 0.0])
        self._x = self.DeclareDiscreteState(BasicVector(nominal))
        self._P = self.DeclareDiscreteState(BasicVector(P0.ravel()))
        self._history = self.DeclareDiscreteState(BasicVector(history))
        self._meta = self.DeclareDiscreteState(BasicVector(meta))
        # Declaration order is the order Drake runs simultaneous updates in; each reads
        # what the other wrote (the handlers read the discrete_state they write, not the
        # context), so either order would give the same result.
        self.DeclarePeriodicDiscreteUpdateEvent(self.dt, 0.0, self._on_imu)
        self.DeclarePeriodicDiscreteUpdateEvent(self.mocap_period, 0.0, self._on_mocap)
        self.imu_input_port = self.DeclareVectorInputPort("imu", 6)
        self.mocap_input_port = self.DeclareVectorInputPort("mocap", 8)
        state = {self.xd_ticket()}
        self._rates = bind(rotation.euler_rates, "drake")
        self.estimated_state_output_port = self.DeclareVectorOutputPort(
            "estimated_state",
            12,
            self._calc_estimated_state,
            {self.xd_ticket(), self.imu_input_port.ticket(), self.time_ticket()},
        )
        self.estimate_output_port = self.DeclareVectorOutputPort(
            "estimate",
            N_ESTIMATE,
            lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._x).CopyToVector()
            ),
            state,
        )
        self.covariance_diagonal_output_port = self.DeclareVectorOutputPort(
            "covariance_diagonal",
            N_ERROR,
            lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._P).CopyToVector()[:: N_ERROR + 1]
            ),
            state,
        )
        self.covariance_output_port = self.DeclareVectorOutputPort(
            "covariance",
            N_ERROR * N_ERROR,
            lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._P).CopyToVector()
            ),
            state,
        )
        self.specific_force_output_port = self.DeclareVectorOutputPort(
            "specific_force",
            3,
            lambda context, out: out.SetFromVector(
                np.asarray(self.imu_input_port.Eval(context), float)[0:3]
                - context.get_discrete_state(self._x).CopyToVector()[10:13]
            ),
            {self.xd_ticket(), self.imu_input_port.ticket()},
        )
        self.estimate_time_output_port = self.DeclareVectorOutputPort(
            "estimate_time",
            1,
            lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._meta).CopyToVector()[6:7]
            ),
            state,
        )

    # -- the history: entries oldest first, `entries` of them in use --------------------------

    # An entry: [t, has u_in, x (16), P (225), u_in (6), u_out (6)]: u_in the sample taken at
    # the previous tick (which carried that entry here), u_out the one taken at t (which
    # carries this entry to the next; zeros until that tick).

    @staticmethod
    def _pack(t, x, P, u_in, u_out) -> np.ndarray:
        return np.concatenate(
            [
                [t, 0.0 if u_in is None else 1.0],
                x,
                np.asarray(P).ravel(),
                np.zeros(6) if u_in is None else u_in,
                u_out,
            ]
        )

    def _unpack(self, history, i):
        e = history[i * self._entry : (i + 1) * self._entry]
        n, a = N_ERROR * N_ERROR, 2 + N_ESTIMATE
        return (
            e[0],
            e[2:a].copy(),
            e[a : a + n].reshape(N_ERROR, N_ERROR).copy(),
            e[a + n : a + n + 6].copy() if e[1] == 1.0 else None,
            e[a + n + 6 :].copy(),
        )

    def _store(self, discrete_state, history, meta):
        n = int(meta[1])
        _, x, P, _, _ = self._unpack(history, n - 1)
        meta[5] = self._unwrapped_yaw(x[6:10], meta[5])
        meta[6] = history[(n - 1) * self._entry]
        discrete_state.get_mutable_vector(self._x).SetFromVector(x)
        discrete_state.get_mutable_vector(self._P).SetFromVector(P.ravel())
        discrete_state.get_mutable_vector(self._history).SetFromVector(history)
        discrete_state.get_mutable_vector(self._meta).SetFromVector(meta)

    def _on_imu(self, context, discrete_state):
        history = discrete_state.get_vector(self._history).CopyToVector()
        meta = discrete_state.get_vector(self._meta).CopyToVector()
        ticks = int(meta[0])
        meta[0] = ticks + 1
        if ticks == 0:  # t = 0: no sample spans [t_-1, t_0]
            discrete_state.get_mutable_vector(self._meta).SetFromVector(meta)
            return
        u = np.array(self.imu_input_port.Eval(context), float)
        n, E = int(meta[1]), self._entry
        t, x, P, u_in, _ = self._unpack(history, n - 1)
        history[n * E - 6 : n * E] = u  # the sample that carries entry n-1 on
        x_next, P_next = propagate(x, P, u, self.dt, self.gravity, self.noise, u_in)
        if n == self.history_length:  # drop the oldest
            history[:-E] = history[E:].copy()
            n -= 1
        history[n * E : (n + 1) * E] = self._pack(ticks * self.dt, x_next, P_next, u, np.zeros(6))
        meta[1] = n + 1
        self._store(discrete_state, history, meta)

    def _on_mocap(self, context, discrete_state):
        z = np.array(self.mocap_input_port.Eval(context), float)
        if context.get_time() <= 0.0:
            return  # nothing delivered before the first sample
        meta = discrete_state.get_vector(self._meta).CopyToVector()
        if z[7] != 1.0:
            meta[4] += 1
            discrete_state.get_mutable_vector(self._meta).SetFromVector(meta)
            return
        history = discrete_state.get_vector(self._history).CopyToVector()
        n, E = int(meta[1]), self._entry
        times = history[0 : n * E : E]
        taken = context.get_time() - self.fix_age
        i = int(np.argmin(np.abs(times - taken)))
        if abs(times[i] - taken) > 0.5 * self.dt + 1e-9:
            meta[3] += 1  # older than the history (or not on it): not fused
            discrete_state.get_mutable_vector(self._meta).SetFromVector(meta)
            return
        t, x, P, u_in, u = self._unpack(history, i)
        x, P, _, fused = mocap_update(x, P, z[0:7], self.noise, self.config.innovation_gate)
        if not fused:
            meta[3] += 1
            discrete_state.get_mutable_vector(self._meta).SetFromVector(meta)
            return
        meta[2] += 1
        history[i * E : (i + 1) * E] = self._pack(t, x, P, u_in, u)
        for j in range(i + 1, n):  # re-propagate the later ticks through their samples
            x, P = propagate(x, P, u, self.dt, self.gravity, self.noise, u_in)
            t_j, _, _, u_in, u = self._unpack(history, j)
            history[j * E : (j + 1) * E] = self._pack(t_j, x, P, u_in, u)
        self._store(discrete_state, history, meta)

    @staticmethod
    def _unwrapped_yaw(q, previous: float) -> float:
        return _unwrapped(float(_EULER(_ROTATION(*q))[2]), previous)

    def _calc_estimated_state(self, context, output):
        x = context.get_discrete_state(self._x).CopyToVector()
        meta = context.get_discrete_state(self._meta).CopyToVector()
        u = np.array(self.imu_input_port.Eval(context), float)
        omega = u[3:6] - x[13:16]
        # The estimate is of the last IMU tick; the controller asks at t, up to one IMU
        # period later (3 m/s x 5 ms = 1.5 cm): carried to t on the latest sample.
        dt = max(context.get_time() - meta[6], 0.0)
        now, _, _ = _nominal_step(x, u[0:3] - x[10:13], omega, dt, self.gravity)
        roll, pitch, yaw = _EULER(_ROTATION(*now[6:10]))
        rates = self._rates(roll, pitch, *omega)
        output.SetFromVector(
            np.array(
                [*now[0:3], roll, pitch, _unwrapped(float(yaw), meta[5]), *now[3:6], *rates], float
            )
        )

    def counters(self, context) -> dict:
        """The filter's counters in ``context`` (its own): IMU ticks, history entries, fixes
        fused, rejected (gate or too old), lost (valid 0)."""
        meta = context.get_discrete_state(self._meta).CopyToVector()
        return {name: meta[i] for i, name in enumerate(_META)}
