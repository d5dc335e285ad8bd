"""The step recorder's discrete state, under error control, against closed forms.

A counter adds 1 to its discrete state n every T = 0.125 s (at t = 0, T, 2T,
...), and its continuous state follows x0' = n, x1' = -x1. In Drake's
simulation loop the update at t_k comes at the start of the step that
leaves t_k, so a periodic logger at t_k publishes the value from before it:
n(t) = ceil(t / T) (0 at t = 0). Then, with c = ceil(t / T) >= 1,
x0(t) = T c (c - 1) / 2 + c (t - (c - 1) T) (piecewise linear, kinked at
each update) and x1(t) = exp(-t). T is a power of two, so k T is exact and
the samples can sit on the update times themselves.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem

from quad_drake.recording import StepRecorder

T = 0.125  # s, the counter's update period


class Counter(LeafSystem):
    """Discrete n (+1 every T s from t = 0), continuous (x0' = n, x1' = -x1); output n."""

    def __init__(self):
        super().__init__()
        self.DeclareContinuousState(2)
        self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._update)
        self.count_output_port = self.DeclareVectorOutputPort(
            "count",
            1,
            lambda context, out: out.SetFromVector(context.get_discrete_state(0).get_value()),
        )

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(0).SetFromVector(
            context.get_discrete_state(0).get_value() + 1.0
        )

    def DoCalcTimeDerivatives(self, context, derivatives):
        x1 = context.get_continuous_state_vector()[1]
        n = context.get_discrete_state(0).get_value()[0]
        derivatives.get_mutable_vector().SetFromVector([n, -x1])


def recorded_counter(duration, accuracy, max_step_size, stops=()):
    """(recorder, simulator context) after an error-controlled RK3 run of the counter."""
    builder = DiagramBuilder()
    counter = builder.AddSystem(Counter())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(
        SimulatorConfig(
            integration_scheme="runge_kutta3", accuracy=accuracy, max_step_size=max_step_size
        ),
        simulator,
    )
    simulator.get_mutable_context().SetContinuousState([0.0, 1.0])
    recorder = StepRecorder(
        diagram, {"count": counter.count_output_port}, state_system=counter, state_size=2
    )

    def monitor(root_context):
        recorder.record(root_context, root_context.get_continuous_state_vector().CopyToVector())
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.Initialize()
    for stop in sorted({*stops, duration}):
        simulator.AdvanceTo(stop)
    return recorder, simulator.get_context()


def expected(times):
    """(n, x0, x1) of the module docstring at ``times`` [s]."""
    c = np.ceil(times / T)
    x0 = np.where(c > 0, T * c * (c - 1) / 2 + c * (times - (c - 1) * T), 0.0)
    return c, x0, np.exp(-times)


# Error control on x1 chooses the steps (x0 is integrated exactly): one per update
# period at accuracy 1e-3, about six at 1e-6, and 12.5 with 10 ms steps at most.
@pytest.mark.parametrize("accuracy, max_step_size", [(1e-3, 0.5), (1e-6, 0.5), (1e-6, 0.01)])
def test_recorded_discrete_state_is_the_one_in_effect_at_and_after_each_update(
    accuracy, max_step_size
):
    duration = 2.0
    recorder, context = recorded_counter(duration, accuracy, max_step_size)
    updates = T * np.arange(int(duration / T) + 1)  # exact: T is a power of two
    times = np.unique(
        np.concatenate(
            [
                np.arange(321) / 160.0,  # every 6.25 ms, on each update time among them
                updates[:-1] + 1e-9,
                updates[1:] - 1e-9,  # either side of each update
                updates[:-1] + 0.3 * T,
            ]
        )
    )
    data = recorder.sample(times, context)
    n, x0, x1 = expected(times)
    np.testing.assert_array_equal(data["count"][0], n)
    np.testing.assert_allclose(data["state"][0], x0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(data["state"][1], x1, rtol=0, atol=10 * accuracy)


def test_breakpoint_stops_do_not_shift_the_recorded_discrete_state():
    # Extra stops (the way breakpoints reach the simulator) on, near and off the updates.
    recorder, context = recorded_counter(1.0, 1e-6, 0.05, stops=(0.25, 0.3, 0.375 - 1e-7, 0.6))
    times = np.arange(161) / 160.0
    data = recorder.sample(times, context)
    n, x0, _ = expected(times)
    np.testing.assert_array_equal(data["count"][0], n)
    np.testing.assert_allclose(data["state"][0], x0, rtol=0, atol=1e-12)
