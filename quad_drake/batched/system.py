"""BatchedQuadrotorLoops: N closed loops, each with its own mission, in one LeafSystem."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.laws import batch, bind
from quad_drake.laws.batch import mission_outputs
from quad_drake.laws.closed_loop import N_OUTPUTS

__all__ = ["MissionArrays", "BatchedQuadrotorLoops", "pack_missions"]


@dataclass
class MissionArrays:
    """One mission's inputs to the batch, in the units of FusedQuadrotorLoop's ports.

    x0: the initial state (FusedQuadrotorLoop's layout); end_time [s];
    breaks (S + 1,) and coefficients (S, 3, d + 1): the position reference
    as PiecewisePolynomial stores it; yaw [rad]; cv, gv, sw, pv: the
    controller's vehicle, gain and switch vectors and the simulated vehicle
    (quad_drake.laws.layout); paper_plant; motor_tau [s] (0: none);
    constant (6) [N, N m]; wind_k [kg/m] and air (3, M) [m/s] every
    air_period [s] (M = 0: no wind); push_force (3) [N] on [push_start,
    push_end) [s]; bias (12) and noise (K, 12) held every noise_period [s]
    (K = 0: no sensor).
    """

    x0: np.ndarray
    end_time: float
    breaks: np.ndarray
    coefficients: np.ndarray
    yaw: float
    cv: np.ndarray
    gv: np.ndarray
    sw: np.ndarray
    pv: np.ndarray
    paper_plant: bool
    motor_tau: float
    constant: np.ndarray
    wind_k: float
    air: np.ndarray
    air_period: float
    push_force: np.ndarray
    push_start: float
    push_end: float
    bias: np.ndarray
    noise: np.ndarray
    noise_period: float


def _stack(rows, dtype=float):
    return np.ascontiguousarray(np.array(rows, dtype=dtype))


def pack_missions(missions: list[MissionArrays], orders: int) -> dict:
    """The kernel's arrays (quad_drake.laws.batch) for ``missions``, reference to ``orders``."""
    degree = max(m.coefficients.shape[2] for m in missions)
    segments, breaks, coefficients, start = [], [], [], 0
    for m in missions:
        count = m.coefficients.shape[0]
        # Each mission's breaks follow the previous one's; its first segment index is start.
        segments.append((start + len(segments), start + len(segments) + count))
        padded = np.zeros((count, 3, degree))
        padded[:, :, :m.coefficients.shape[2]] = m.coefficients
        breaks.append(m.breaks)
        coefficients.append(np.concatenate([padded, np.zeros((1, 3, degree))]))
        start += count
    air_counts = [m.air.shape[1] for m in missions]
    air_first = np.cumsum([0] + air_counts[:-1])
    noise_count = max(1, max(len(m.noise) for m in missions))
    noise = np.zeros((len(missions), noise_count, 12))
    for i, m in enumerate(missions):
        noise[i, :len(m.noise)] = m.noise
    return dict(
        breaks=np.ascontiguousarray(np.concatenate(breaks)),
        coefficients=np.ascontiguousarray(np.concatenate(coefficients)),
        segments=_stack(segments, np.int64), orders=int(orders),
        yaw=_stack([m.yaw for m in missions]), cv=_stack([m.cv for m in missions]),
        gv=_stack([m.gv for m in missions]), sw=_stack([m.sw for m in missions], np.int64),
        pv=_stack([m.pv for m in missions]),
        paper_plant=_stack([m.paper_plant for m in missions], np.int64),
        motor_tau=_stack([m.motor_tau for m in missions]),
        constant=_stack([m.constant for m in missions]),
        wind_k=_stack([m.wind_k for m in missions]),
        air=np.ascontiguousarray(np.concatenate([m.air for m in missions], axis=1)
                                 if sum(air_counts) else np.zeros((3, 1))),
        air_first=_stack(air_first, np.int64), air_count=_stack(air_counts, np.int64),
        air_period=_stack([m.air_period for m in missions]),
        push_force=_stack([m.push_force for m in missions]),
        bias=_stack([m.bias for m in missions]), noise=noise)


class BatchedQuadrotorLoops(LeafSystem):
    """N missions' closed loops (plant and integral backstepping controller) in one system.

    .. pydrake_system::

        name: BatchedQuadrotorLoops
        output_ports:
        - state

    Continuous state: the N missions' FusedQuadrotorLoop states one after the
    other (n each: every mission of a batch has the same layout). Each
    mission reads its own reference, yaw, vehicle, gains, wind, push, sensor
    noise and constant disturbance (MissionArrays), as the fused loop with
    its sources would; the derivative is quad_drake.laws.batch.
    batch_derivatives, compiled with numba. Mission i is integrated while
    ``active[i]`` is 1; the caller clears it at the mission's end time (a
    stop of the integrator) or when the mission fails, and its state then
    stays where it was.

    Discrete state: the push flags (N; switched at the start of every step,
    as PushForce does) and the held noise sample indices (N; refreshed
    every noise period from t = 0, as SensorNoise does; -1 without a sensor).
    state (output): the whole continuous state (N n).
    """

    def __init__(self, missions: list[MissionArrays]):
        LeafSystem.__init__(self)
        if not missions:
            raise ValueError("BatchedQuadrotorLoops needs at least one mission")
        sizes = {m.x0.size for m in missions}
        if len(sizes) != 1:
            raise ValueError(f"BatchedQuadrotorLoops: the missions' state sizes differ "
                             f"({sorted(sizes)}); batch missions of one layout together")
        self.missions = missions
        self.count, self.n = len(missions), sizes.pop()
        flatness = any(m.sw[1] == 2 for m in missions)
        self.arrays = pack_missions(missions, 5 if flatness else 3)
        self.active = np.ones(self.count, dtype=np.int64)
        self._kernel = bind(batch.batch_derivatives, "numba")
        self._outputs = bind(mission_outputs, "numba")
        x0 = np.concatenate([m.x0 for m in missions])
        self.DeclareContinuousState(BasicVector(x0))
        self._push = np.array([(m.push_start, m.push_end) for m in missions])
        self.push_group = self.DeclareDiscreteState(BasicVector(np.zeros(self.count)))
        if np.any(self._push[:, 1] > self._push[:, 0]):
            self.DeclarePerStepDiscreteUpdateEvent(self._switch_pushes)
        noise_index = np.array([0.0 if len(m.noise) else -1.0 for m in missions])
        self.noise_group = self.DeclareDiscreteState(BasicVector(noise_index))
        for period in sorted({m.noise_period for m in missions if len(m.noise)}):
            self.DeclarePeriodicDiscreteUpdateEvent(
                period, 0.0, lambda context, state, p=period: self._refresh(context, state, p))
        self.state_output_port = self.DeclareVectorOutputPort(
            "state", self.count * self.n, self._calc_state,
            prerequisites_of_calc={self.xc_ticket()})
        # Compile (or load from the cache) now rather than inside the first step.
        self._derivatives(0.0, x0, np.zeros(self.count), noise_index.astype(np.int64))

    def _switch_pushes(self, context, discrete_state):
        t = context.get_time()
        on = ((self._push[:, 0] <= t) & (t < self._push[:, 1])).astype(float)
        discrete_state.get_mutable_vector(self.push_group).SetFromVector(on)

    def _refresh(self, context, discrete_state, period):
        t = context.get_time()
        index = context.get_discrete_state(self.noise_group).CopyToVector()
        for i, m in enumerate(self.missions):
            if len(m.noise) and m.noise_period == period:
                index[i] = min(round(t / period), len(m.noise) - 1)
        discrete_state.get_mutable_vector(self.noise_group).SetFromVector(index)

    def _derivatives(self, t, x, push_on, noise_index):
        a = self.arrays
        xdot = np.empty_like(x)
        self._kernel(t, x, xdot, self.n, self.active, a["breaks"], a["coefficients"],
                     a["segments"], a["orders"], a["yaw"], a["cv"], a["gv"], a["sw"], a["pv"],
                     a["paper_plant"], a["motor_tau"], a["constant"], a["wind_k"], a["air"],
                     a["air_first"], a["air_count"], a["air_period"], a["push_force"],
                     push_on.astype(np.int64), a["bias"], a["noise"], noise_index)
        return xdot

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = context.get_continuous_state_vector().CopyToVector()
        push_on = context.get_discrete_state(self.push_group).CopyToVector()
        noise_index = context.get_discrete_state(self.noise_group).CopyToVector()
        derivatives.get_mutable_vector().SetFromVector(self._derivatives(
            context.get_time(), x, push_on, noise_index.astype(np.int64)))

    def _calc_state(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    def mission_signals(self, i: int, times, states, push_on, noise_index) -> dict:
        """Mission i's logged signals at ``times`` (N,) from its states (n, N) and the push
        flags and noise indices in effect there (N,): TrackingLogs' fields."""
        a = self.arrays
        count = len(times)
        rows = np.ascontiguousarray(states.T)
        refs, measured = np.empty((count, 9)), np.empty((count, 12))
        outputs = np.empty((count, N_OUTPUTS))
        self._outputs(i, np.ascontiguousarray(times, dtype=float), rows, a["breaks"],
                      a["coefficients"], a["segments"], a["orders"], a["yaw"], a["cv"], a["gv"],
                      a["sw"], a["pv"], a["paper_plant"], a["motor_tau"], a["constant"],
                      a["wind_k"], a["air"], a["air_first"], a["air_count"], a["air_period"],
                      a["push_force"], np.ascontiguousarray(push_on, dtype=np.int64), a["bias"],
                      a["noise"], np.ascontiguousarray(noise_index, dtype=np.int64), refs,
                      measured, outputs)
        m = self.missions[i]
        data = {"time": np.asarray(times, float), "state": states[:12],
                "reference": refs.T, "rotor_speeds": outputs[:, 0:4].T,
                "thrust_and_torques": outputs[:, 4:8].T,
                "attitude_reference": outputs[:, 8:11].T}
        if m.motor_tau > 0:
            data["actual_rotor_speeds"] = states[self.n - 4:]
        if len(m.noise):
            data["measured_state"] = measured.T
        return data
