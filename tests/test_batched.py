"""The batched backend (quad_drake.batched): many missions integrated together, each judged
as if it had flown alone.

A batch's integrator takes the union of the steps its missions need, so each
mission is integrated at least as finely as alone: its metrics equal the
solo flight's (mission.fly, fused backend) to within the integration
tolerance, not to rounding.
"""

import dataclasses

import numpy as np
import pytest
from campaign_runs import drawn_runs

from quad_drake import mission
from quad_drake.batched import fly_batch
from quad_drake.campaign.runner import batches
from quad_drake.controller import BacksteppingGains
from quad_drake.disturbances import PushConfig, SensorNoiseConfig, WindConfig
from quad_drake.planning import NoPathError
from quad_drake.simulation import SimulationDiverged, SimulationStalled

# Metric -> largest difference allowed between the batch and the solo flight. The
# scenarios integrate at accuracy 1e-4 with RK3. Measured worst on the 50 missions of the
# slow test: 3.6e-6 m (max error), 1.1e-6 m (clearance), 4.5e-5 deg, 2.0e-4 rad/s.
TOLERANCES = {
    "max_position_error_m": 1e-4,
    "rms_position_error_m": 1e-4,
    "final_position_error_m": 1e-4,
    "min_clearance_m": 1e-4,
    "max_tilt_deg": 1e-2,
    "rotor_speed_max_rad_s": 1e-2,
    "rotor_speed_min_rad_s": 1e-2,
}


def _drawn(count, first=0):
    return drawn_runs("campaign_lag_limited", count, first)[1]


def _compare(batched, scenario):
    """The largest |batch - alone| per metric, after checking the verdicts agree."""
    try:
        alone = mission.fly(dataclasses.replace(scenario, backend="fused"))
    except NoPathError:
        assert isinstance(batched.error, NoPathError), batched.error
        return {}
    assert batched.error is None, batched.error
    got = batched.result.metrics
    assert got["collision"] == alone.metrics["collision"]
    assert got["simulated_time_s"] == alone.metrics["simulated_time_s"]
    return {
        key: abs(got[key] - alone.metrics[key])
        for key in TOLERANCES
        if alone.metrics[key] is not None
    }


def _check(differences):
    for key, limit in TOLERANCES.items():
        worst = max((d.get(key, 0.0) for d in differences), default=0.0)
        assert worst <= limit, (key, worst)


@pytest.mark.slow
def test_fifty_drawn_missions_flown_together_equal_flying_each_alone():
    scenarios = _drawn(50)
    outcomes = fly_batch(scenarios)
    differences = [_compare(o, s) for o, s in zip(outcomes, scenarios)]
    assert sum(1 for d in differences if d) >= 45  # flown, not just planned
    _check(differences)
    # Not a comparison of identical computations: the batch steps differently.
    assert max(d.get("max_position_error_m", 0.0) for d in differences) > 0


def test_a_diverging_mission_stops_alone_and_the_others_fly_on():
    scenarios = _drawn(3, first=1)
    pushed = scenarios[1]
    # 30 N s down in 0.1 s: about 57 m/s toward the ground, out of the map within 0.2 s.
    pushed.push = PushConfig(impulse=[0.0, 0.0, -30.0], time=3.0, duration=0.1)
    outcomes = fly_batch(scenarios)
    assert isinstance(outcomes[1].error, SimulationDiverged), outcomes[1].error
    assert "left the box" in str(outcomes[1].error)
    logs = outcomes[1].error.logs
    assert 3.0 < logs.time[-1] < 3.3 and logs.state[2, -1] < -5.0  # below the map
    with pytest.raises(SimulationDiverged, match="left the box"):
        mission.fly(dataclasses.replace(pushed, backend="fused"))
    _check([_compare(outcomes[i], scenarios[i]) for i in (0, 2)])


def test_a_stiff_mission_stalls_the_batch_and_every_mission_gets_its_own_verdict():
    """Gains of 1e7 make one loop too stiff for the integrator: the batch's steps collapse,
    the watchdog stops it, and the missions still flying fly again alone."""
    scenarios = _drawn(3, first=10)
    for s in scenarios:  # calm and ideal: such gains then stall the integrator, not diverge
        s.motor = dataclasses.replace(s.motor, time_constant=0.0)
        s.sensor_noise, s.wind = SensorNoiseConfig(), WindConfig()
    stiff = {f"c{i}": 1e7 for i in range(1, 13)}
    scenarios[2].controller = BacksteppingGains(**stiff)
    outcomes = fly_batch(scenarios)
    assert isinstance(outcomes[2].error, SimulationStalled), outcomes[2].error
    _check([_compare(outcomes[i], scenarios[i]) for i in (0, 1)])


def test_missions_of_different_layouts_fly_in_one_call():
    """A filter-mode mission (4 more states), one without motor lag and a default one."""
    scenarios = _drawn(3, first=4)
    scenarios[0].controller = dataclasses.replace(
        scenarios[0].controller, attitude_derivatives="filter"
    )
    scenarios[1].motor = dataclasses.replace(scenarios[1].motor, time_constant=0.0)
    outcomes = fly_batch(scenarios)
    _check([_compare(o, s) for o, s in zip(outcomes, scenarios)])


def test_a_bad_mission_is_its_own_outcome():
    scenarios = _drawn(2, first=7)
    scenarios[0].output = dataclasses.replace(scenarios[0].output, log_period=1e-9)
    outcomes = fly_batch(scenarios)
    assert "log" in str(outcomes[0].error) and outcomes[1].error is None


def test_campaign_batches_are_whole_and_skip_finished_ones():
    assert list(batches(10, 4, set())) == [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9]]
    # A batch with one missing run flies whole (its finished rows are not rewritten).
    assert list(batches(10, 4, {0, 1, 2, 3, 4, 6, 7})) == [[4, 5, 6, 7], [8, 9]]
    assert list(batches(3, 1, {1})) == [[0], [2]]
    first = next(batches(10**12, 32, set()))  # lazy: a trillion runs start at once
    assert first == list(range(32))


def test_a_batch_that_drake_stops_flies_each_unfinished_mission_alone(monkeypatch):
    """Drake ending the batch's integration (say, error control below its minimum step) is
    one mission's trouble: the missions still flying are flown again alone."""
    from quad_drake.batched.system import BatchedQuadrotorLoops

    scenarios = _drawn(2, first=12)
    real, calls = BatchedQuadrotorLoops._derivatives, []

    def failing(self, t, x, held):
        calls.append(t)
        if len(calls) > 200:
            raise RuntimeError("Error control wants to select step smaller than minimum")
        return real(self, t, x, held)

    monkeypatch.setattr(BatchedQuadrotorLoops, "_derivatives", failing)
    outcomes = fly_batch(scenarios)
    monkeypatch.setattr(BatchedQuadrotorLoops, "_derivatives", real)
    for outcome, scenario in zip(outcomes, scenarios):
        alone = mission.fly(dataclasses.replace(scenario, backend="fused"))
        assert outcome.error is None, outcome.error
        assert (
            outcome.result.metrics["max_position_error_m"] == alone.metrics["max_position_error_m"]
        )  # flown alone: the same flight


def test_the_batch_reference_is_drakes_piecewise_polynomial():
    """laws.reference against PiecewisePolynomial (position to acceleration, held past the
    ends) and simulation._jerk_and_snap (jerk and snap, zero from the end on), at breaks,
    inside segments, before the start and past the end, with no hold segment."""
    from pydrake.trajectories import PiecewisePolynomial

    from quad_drake.batched.run import _coefficients
    from quad_drake.laws import bind
    from quad_drake.laws.reference import reference_derivatives
    from quad_drake.simulation import _jerk_and_snap

    rng = np.random.default_rng(3)
    times = np.cumsum(rng.uniform(0.5, 2.0, 5)) - 0.5
    trajectory = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        times, rng.normal(size=(3, 5)), np.zeros(3), np.zeros(3)
    )
    jerk = _jerk_and_snap(trajectory)
    breaks, coefficients = _coefficients(trajectory)
    evaluate = bind(reference_derivatives, "numba")
    out = np.empty((5, 3))
    for t in [times[0] - 1.0, *times, *(0.5 * (times[1:] + times[:-1])), times[-1] + 1.0]:
        evaluate(breaks, coefficients, 0, len(breaks) - 1, t, 5, out)
        expected = [
            trajectory.value(t),
            trajectory.EvalDerivative(t, 1),
            trajectory.EvalDerivative(t, 2),
            jerk.value(t),
            jerk.EvalDerivative(t, 1),
        ]
        np.testing.assert_allclose(
            out, np.hstack(expected).T, rtol=1e-12, atol=1e-12, err_msg=f"t = {t}"
        )


def test_quaternion_missions_fly_together_as_each_alone():
    """The quaternion plant in the batch kernel: its 13 states, the Euler view the controller,
    the sensor and the logs read, the velocity the wind's drag reads."""
    scenarios = [dataclasses.replace(s, plant_model="quaternion") for s in _drawn(2, first=4)]
    outcomes = fly_batch(scenarios)
    differences = [_compare(o, s) for o, s in zip(outcomes, scenarios)]
    assert all(differences)  # both flown
    _check(differences)
    for o, s in zip(outcomes, scenarios):
        euler = mission.fly(dataclasses.replace(s, backend="fused", plant_model="newton_euler"))
        assert o.result.metrics["max_position_error_m"] == pytest.approx(
            euler.metrics["max_position_error_m"], abs=1e-3
        )
