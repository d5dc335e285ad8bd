"""Recording a simulation at the integrator's own steps, sampled afterwards at any period.

Periodic loggers (LogVectorOutput) publish at fixed times, and the simulator
must end a step at each of them: with 10 ms logging the paper mission takes
6071 steps instead of the 3584 that error control asks for. A StepRecorder
instead keeps, after every step the integrator chose (from the simulator's
monitor), the time, the diagram's continuous state and its discrete state.
``sample(times)`` then gives the logged signals at any times: the continuous
state from a cubic through the four nearest recorded steps (Lagrange form,
interpolation error O(h^4) for steps of length h, like the cubic Hermite
dense output of Drake's integrators), the discrete state that was in effect,
and every logged output port evaluated exactly there.

A cubic never spans a discrete update (sensor samples, the edges of a force
pulse: the points where the derivative jumps); near one it takes its four
points from one side, or fewer where fewer steps lie between two updates.

Why neither IntegratorBase.StartDenseIntegration nor the derivative at each
step end: with pydrake 1.51.1 and an error-controlled RK3, after a rejected
step the cached value of a DeclareStateOutputPort (the plant's state) no
longer matched the context's state, so the controller read a stale plant
state (paper mission: 3930 steps instead of 3584, rotor speeds off by up to
1.7 rad/s at the restored state). And a derivative evaluated in the monitor
is not reused by the next step's first stage: it costs one more evaluation
per step, a third more on RK3.
"""

from __future__ import annotations

import numpy as np

from quad_drake.kinds import RECORDINGS

__all__ = ["RECORDINGS", "StepRecorder", "piecewise_cubic", "state_indices"]


def piecewise_cubic(
    times: np.ndarray, values: np.ndarray, at: np.ndarray, starts: np.ndarray | None = None
) -> np.ndarray:
    """Interpolates ``values`` (rows, N) at times[k] to the times ``at``: (rows, len(at)).

    On each interval [times[k], times[k+1]] a cubic through four recorded
    points, times[k-1..k+2], moved inward so that it stays within its piece.
    starts: record indices where a new piece begins (a point can end one piece
    and start the next); a piece of fewer than four points gets a polynomial
    through all of them. ``at`` must lie within [times[0], times[-1]].
    """
    times, at = np.asarray(times, float), np.asarray(at, float)
    n = len(times)
    if n == 1:
        return np.repeat(values[:, :1], len(at), axis=1)
    k = np.clip(np.searchsorted(times, at, side="right") - 1, 0, n - 2)
    bounds = np.unique(np.concatenate([[0], [] if starts is None else starts, [n - 1]])).astype(int)
    piece = np.searchsorted(bounds, k, side="right") - 1
    lo, hi = bounds[piece], bounds[piece + 1]  # the piece's first and last record
    count = np.minimum(4, hi - lo + 1)
    first = np.clip(k - 1, lo, hi - count + 1)
    out = np.empty((values.shape[0], len(at)))
    for m in np.unique(count):
        sel = np.nonzero(count == m)[0]
        nodes = first[sel, None] + np.arange(m)  # (S, m) record indices
        tn = times[nodes]
        weights = np.ones((len(sel), m))
        for j in range(m):
            for i in range(m):
                if i != j:
                    weights[:, j] *= (at[sel] - tn[:, i]) / (tn[:, j] - tn[:, i])
        out[:, sel] = np.einsum("rsm,sm->rs", values[:, nodes], weights)
    return out


def state_indices(diagram, system, size: int | None = None) -> slice:
    """Where ``system``'s continuous state (its first ``size`` entries) sits in ``diagram``'s
    continuous state vector; RuntimeError when those entries are not contiguous."""
    probe = diagram.CreateDefaultContext()
    probe.SetContinuousState(np.arange(probe.num_continuous_states(), dtype=float))
    index = system.GetMyContextFromRoot(probe).get_continuous_state_vector().CopyToVector()
    index = index[:size] if size is not None else index
    first = int(index[0])
    if not np.array_equal(index, np.arange(first, first + len(index))):
        raise RuntimeError(
            f"the state of {system.get_name()} is not contiguous in the diagram's state vector"
        )
    return slice(first, first + len(index))


class StepRecorder:
    """Records a diagram after every integrator step; samples the record afterwards.

    diagram: the simulated Diagram; ports: name -> OutputPort (of any
    subsystem) to log; state_system: the system whose first ``state_size``
    continuous states are logged as "state" (the plant's), read from the
    diagram's state vector directly and, with ``state_view``, mapped by
    state_view(states (state_size, N)) (the quaternion plant's Euler view). Call ``record(root_context, x)`` from the
    simulator's monitor (Drake also calls it after Initialize: t = 0).
    """

    def __init__(
        self,
        diagram,
        ports: dict,
        *,
        state_system,
        state_size: int = 12,
        batch=None,
        state_view=None,
    ):
        self.diagram = diagram
        self._ports = [(name, port, port.get_system()) for name, port in ports.items()]
        self._state_system = state_system
        self._state_size = state_size
        self._state_view = state_view
        # (system, f): f(times, that system's continuous states (n, N)) -> {name: (rows, N)}
        # gives some of the ports' values at once; the rest are evaluated point by point.
        self._batch = batch
        self._times: list[float] = []
        self._states: list[np.ndarray] = []
        self._discrete: list[list[np.ndarray]] = []
        self._state_slice: slice | None = None
        self._batch_slice: slice | None = None
        self._num_groups = 0

    def state_slice(self, root_context) -> slice:
        """The state system's indices in the diagram's continuous state vector."""
        if self._state_slice is None:
            if root_context.num_abstract_states():
                raise NotImplementedError("StepRecorder: abstract state is not recorded")
            self._state_slice = state_indices(self.diagram, self._state_system, self._state_size)
            if self._batch is not None:
                self._batch_slice = state_indices(self.diagram, self._batch[0])
            self._num_groups = root_context.num_discrete_state_groups()
        return self._state_slice

    def record(self, root_context, x: np.ndarray) -> None:
        """Keeps ``root_context``'s time, its continuous state ``x`` (the caller's copy of
        the context's vector) and its discrete state."""
        self.state_slice(root_context)
        t = root_context.get_time()
        discrete = [
            root_context.get_discrete_state(i).CopyToVector() for i in range(self._num_groups)
        ]
        if self._times and t == self._times[-1]:
            # The same instant again (a stop time): keep the latest reading.
            self._times.pop(), self._states.pop(), self._discrete.pop()
        self._times.append(t)
        self._states.append(x)
        self._discrete.append(discrete)

    @property
    def empty(self) -> bool:
        """Whether nothing has been recorded yet."""
        return not self._times

    @property
    def end_time(self) -> float:
        """The last recorded time [s]."""
        return self._times[-1]

    def _update_starts(self) -> np.ndarray:
        """Record indices after which the discrete state changed (a derivative jump)."""
        d = self._discrete
        return np.array(
            [
                k
                for k in range(len(d) - 1)
                if any(not np.array_equal(a, b) for a, b in zip(d[k], d[k + 1]))
            ],
            dtype=int,
        )

    def sample(self, times, context_from) -> dict[str, np.ndarray]:
        """The logged signals at ``times`` [s] (within the recorded span): name -> (rows, N).

        context_from: a context of the diagram (e.g. the simulator's) whose
        parameters the evaluation context copies. The discrete state at a
        time is the one in effect during the step that reaches it (what a
        periodic logger publishes there). Also "state" and "time" (N,).
        """
        record_times = np.array(self._times)
        times = np.asarray(times, float)
        if times.size and (times[0] < record_times[0] or times[-1] > record_times[-1]):
            raise ValueError(
                f"sample times {times[0]:g}..{times[-1]:g} s lie outside the "
                f"recorded {record_times[0]:g}..{record_times[-1]:g} s"
            )
        x = piecewise_cubic(record_times, np.array(self._states).T, times, self._update_starts())
        data, ports = {}, self._ports
        if self._batch is not None:
            data = self._batch[1](times, x[self._batch_slice])
            ports = [entry for entry in ports if entry[0] not in data]
        if ports:
            data.update(self._evaluate_ports(ports, times, x, record_times, context_from))
        data["state"] = (
            x[self._state_slice]
            if self._state_view is None
            else self._state_view(x[self._state_slice])
        )
        data["time"] = times
        return data

    def _evaluate_ports(self, ports, times, x, record_times, context_from):
        step_end = np.searchsorted(record_times, times, side="left")
        context = self.diagram.CreateDefaultContext()
        context.SetTimeStateAndParametersFrom(context_from)
        subcontexts = [system.GetMyContextFromRoot(context) for _, _, system in ports]
        columns = [np.empty((port.size(), len(times))) for _, port, _ in ports]
        for j, t in enumerate(times.tolist()):
            context.SetTimeAndContinuousState(t, x[:, j])
            for i, value in enumerate(self._discrete[step_end[j]]):
                context.SetDiscreteState(i, value)
            for (_, port, _), sub, column in zip(ports, subcontexts, columns):
                column[:, j] = port.Eval(sub)
        return {name: column for (name, _, _), column in zip(ports, columns)}
