"""BatchedQuadrotorLoops: N closed loops, each with its own mission, in one LeafSystem."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.laws import batch as lb
from quad_drake.laws import bind, warm_up
from quad_drake.laws.closed_loop import N_OUTPUTS, P_QUATERNION, P_TAU
from quad_drake.plant import euler_states, state_size

__all__ = ["MissionArrays", "BatchedQuadrotorLoops", "pack_missions"]


@dataclass
class MissionArrays:
    """One mission's inputs to the batch, in the units of FusedQuadrotorLoop's ports.

    x0: the initial state (FusedQuadrotorLoop's layout); end_time [s];
    breaks (S + 1,) and coefficients (S, 3, d + 1): the position reference
    as PiecewisePolynomial stores it; yaw [rad]; parameters: the controller's
    and the simulated vehicle's, packed as the fused loop packs them
    (quad_drake.fused.loop_parameters); constant (6) [N, N m]; wind_k [kg/m]
    and air (3, M) [m/s] every air_period [s] (M = 0: no wind); push_force (3)
    [N] on [push_start, push_end) [s]; bias (12) and noise (K, 12) held every
    noise_period [s] (K = 0: no sensor); needs_jerk_snap, needs_crackle: the
    controller reads the reference's jerk and snap, and its crackle.
    """

    x0: np.ndarray
    end_time: float
    breaks: np.ndarray
    coefficients: np.ndarray
    yaw: float
    parameters: np.ndarray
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
    needs_jerk_snap: bool = False
    needs_crackle: bool = False


def pack_missions(missions: list[MissionArrays]) -> dict:
    """The kernel's arrays (quad_drake.laws.batch) for ``missions``."""
    count = len(missions)
    degree = max(m.coefficients.shape[2] for m in missions)
    floats, ints = np.zeros((count, lb.N_FLOATS)), np.zeros((count, lb.N_INTS), dtype=np.int64)
    breaks, coefficients, first, air_first = [], [], 0, 0
    noise = np.zeros((count, max(1, max(len(m.noise) for m in missions)), 12))
    for i, m in enumerate(missions):
        segments = m.coefficients.shape[0]
        padded = np.zeros((segments + 1, 3, degree))  # + 1: a mission's last break has no segment
        padded[:segments, :, : m.coefficients.shape[2]] = m.coefficients
        breaks.append(m.breaks)
        coefficients.append(padded)
        ints[i, lb.I_SEGMENTS : lb.I_SEGMENTS + 2] = first, first + segments
        first += segments + 1
        ints[i, lb.I_AIR_FIRST], ints[i, lb.I_AIR_COUNT] = air_first, m.air.shape[1]
        air_first += m.air.shape[1]
        floats[i, lb.F_YAW] = m.yaw
        floats[i, lb.F_LOOP : lb.F_CONSTANT] = m.parameters
        floats[i, lb.F_CONSTANT : lb.F_CONSTANT + 6] = m.constant
        floats[i, lb.F_WIND_K], floats[i, lb.F_AIR_PERIOD] = m.wind_k, m.air_period
        floats[i, lb.F_PUSH : lb.F_PUSH + 3] = m.push_force
        floats[i, lb.F_BIAS : lb.F_BIAS + 12] = m.bias
        noise[i, : len(m.noise)] = m.noise
    air = [m.air for m in missions if m.air.shape[1]]
    return dict(
        floats=floats,
        ints=ints,
        breaks=np.ascontiguousarray(np.concatenate(breaks)),
        coefficients=np.ascontiguousarray(np.concatenate(coefficients)),
        air=np.ascontiguousarray(np.concatenate(air, axis=1) if air else np.zeros((3, 1))),
        noise=noise,
    )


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

    Discrete state (one group): the push flags (N; switched at the start of
    every step, as PushForce does), then the held noise sample indices (N;
    refreshed every noise period from t = 0, as SensorNoise does; -1
    without a sensor).
    state (output): the whole continuous state (N n).
    """

    def __init__(self, missions: list[MissionArrays]):
        LeafSystem.__init__(self)
        if not missions:
            raise ValueError("BatchedQuadrotorLoops needs at least one mission")
        sizes = {m.x0.size for m in missions}
        if len(sizes) != 1:
            raise ValueError(
                f"BatchedQuadrotorLoops: the missions' state sizes differ "
                f"({sorted(sizes)}); batch missions of one layout together"
            )
        models = {bool(m.parameters[P_QUATERNION]) for m in missions}
        if len(models) != 1:
            raise ValueError(
                "BatchedQuadrotorLoops: the missions mix the quaternion plant "
                "with the Euler ones; batch missions of one plant together"
            )
        self.missions = missions
        self.count, self.n = len(missions), sizes.pop()
        #: The plant's coordinates: "quaternion" or the Euler ones ("newton_euler" stands
        #: for both Euler models, whose states read alike).
        self.plant_model = "quaternion" if models.pop() else "newton_euler"
        # Jerk and snap when a mission reads them (backstepping's flatness or a peer's), and
        # the crackle for a rotor-speed loop.
        self.orders = (
            6
            if any(m.needs_crackle for m in missions)
            else 5
            if any(m.needs_jerk_snap for m in missions)
            else 3
        )
        self.arrays = pack_missions(missions)
        self.active = np.ones(self.count, dtype=np.int64)
        self._kernel = bind(lb.batch_derivatives, "numba")
        self._outputs = bind(lb.mission_outputs, "numba")
        x0 = np.concatenate([m.x0 for m in missions])
        self.DeclareContinuousState(BasicVector(x0))
        self._push = np.array([(m.push_start, m.push_end) for m in missions])
        self._noise_period = np.array([m.noise_period for m in missions])
        self._noise_last = np.array([len(m.noise) - 1 for m in missions], dtype=float)
        held = np.concatenate([np.zeros(self.count), np.where(self._noise_last >= 0, 0.0, -1.0)])
        self.held_group = self.DeclareDiscreteState(BasicVector(held))
        if np.any(self._push[:, 1] > self._push[:, 0]):
            self.DeclarePerStepDiscreteUpdateEvent(self._switch_pushes)
        for period in sorted({m.noise_period for m in missions if len(m.noise)}):
            self.DeclarePeriodicDiscreteUpdateEvent(
                period, 0.0, lambda context, state, p=period: self._refresh(context, state, p)
            )
        self.state_output_port = self.DeclareVectorOutputPort(
            "state", self.count * self.n, self._calc_state, prerequisites_of_calc={self.xc_ticket()}
        )
        # Compile (or load from the cache) now rather than inside the first step.
        self._derivatives(0.0, x0, held)
        a = self.arrays
        warm_up(
            self._outputs,
            np.zeros(1),
            x0[None, : self.n].copy(),
            a["floats"][0],
            a["ints"][0],
            self.orders,
            np.zeros(1, dtype=np.int64),
            np.zeros(1, dtype=np.int64),
            a["breaks"],
            a["coefficients"],
            a["air"],
            a["noise"][0],
            np.empty((1, 9)),
            np.empty((1, 12)),
            np.empty((1, N_OUTPUTS)),
        )

    # Both updates read the value being built, not the context's: when they fall on the
    # same step, the second must keep what the first wrote.
    def _switch_pushes(self, context, discrete_state):
        t = context.get_time()
        held = discrete_state.get_mutable_vector(self.held_group).CopyToVector()
        held[: self.count] = (self._push[:, 0] <= t) & (t < self._push[:, 1])
        discrete_state.get_mutable_vector(self.held_group).SetFromVector(held)

    def _refresh(self, context, discrete_state, period):
        t = context.get_time()
        held = discrete_state.get_mutable_vector(self.held_group).CopyToVector()
        mine = (self._noise_period == period) & (self._noise_last >= 0)
        index = held[self.count :]
        index[mine] = np.minimum(round(t / period), self._noise_last[mine])
        discrete_state.get_mutable_vector(self.held_group).SetFromVector(held)

    def _derivatives(self, t, x, held):
        a = self.arrays
        xdot = np.empty_like(x)
        self._kernel(
            t,
            x,
            xdot,
            self.n,
            self.orders,
            self.active,
            held,
            a["floats"],
            a["ints"],
            a["breaks"],
            a["coefficients"],
            a["air"],
            a["noise"],
        )
        return xdot

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(
            self._derivatives(
                context.get_time(),
                context.get_continuous_state_vector().CopyToVector(),
                context.get_discrete_state(self.held_group).CopyToVector(),
            )
        )

    def _calc_state(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    def mission_signals(self, i: int, times, states, push_on, noise_index) -> dict:
        """Mission i's logged signals at ``times`` (N,) from its states (n, N) and the
        push flags and noise indices in effect there (N,): TrackingLogs' fields."""
        a = self.arrays
        count = len(times)
        refs, measured = np.empty((count, 9)), np.empty((count, 12))
        outputs = np.empty((count, N_OUTPUTS))
        self._outputs(
            np.ascontiguousarray(times, dtype=float),
            np.ascontiguousarray(states.T),
            a["floats"][i],
            a["ints"][i],
            self.orders,
            np.ascontiguousarray(push_on, dtype=np.int64),
            np.ascontiguousarray(noise_index, dtype=np.int64),
            a["breaks"],
            a["coefficients"],
            a["air"],
            a["noise"][i],
            refs,
            measured,
            outputs,
        )
        m = self.missions[i]
        data = {
            "time": np.asarray(times, float),
            "state": euler_states(states[: state_size(self.plant_model)], self.plant_model),
            "reference": refs.T,
            "rotor_speeds": outputs[:, 0:4].T,
            "thrust_and_torques": outputs[:, 4:8].T,
            "attitude_reference": outputs[:, 8:11].T,
        }
        if m.parameters[P_TAU] > 0:
            data["actual_rotor_speeds"] = states[self.n - 4 :]
        if len(m.noise):
            data["measured_state"] = measured.T
        return data
