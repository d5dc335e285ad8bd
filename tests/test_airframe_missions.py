"""Every airframe flies its own paper forest and holds the 1 m step envelope with its gains.

The missions are paper_forest scaled to each vehicle (quad_drake.airframes.missions);
the gains are the ones ``quad-drake tune --vehicle NAME`` wrote for it
(quad_drake/gains/tuned_NAME.yaml).
"""

import math

import numpy as np
import pytest

from quad_drake.airframes import AIRFRAMES, load_airframe, missions
from quad_drake.config import load_validated
from quad_drake.controller.gains import BacksteppingGains, bundled_gains_path
from quad_drake.envelope import envelope_rows
from quad_drake.mission import fly
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.tuning.config import TuningConfig


def test_the_shipped_missions_are_the_generators_output():
    assert missions.main([]) == 0


@pytest.mark.parametrize("name", missions.SCALED_AIRFRAMES)
def test_a_mission_is_the_paper_forest_scaled_by_the_vehicle_radius(name):
    base = load_scenario(bundled_scenario_path("paper_forest"))
    scaled = load_scenario(bundled_scenario_path(missions.mission_name(name)))
    s = load_airframe(name).vehicle_radius / load_airframe("os4").vehicle_radius
    assert missions.mission_scale(name) == pytest.approx(s)
    rel = 1e-5  # the files keep six significant digits
    np.testing.assert_allclose(scaled.goal, np.multiply(base.goal, s), rtol=rel)
    np.testing.assert_allclose(
        scaled.world.bounds.max, np.multiply(base.world.bounds.max, s), rtol=rel
    )
    for a, b in zip(scaled.world.trees, base.world.trees):
        assert (a.x, a.y, a.radius) == pytest.approx((b.x * s, b.y * s, b.radius * s), rel=rel)
    # The tree line's gaps stay narrower than the vehicle, relative to its size.
    assert scaled.planner.resolution == pytest.approx(base.planner.resolution * s, rel=rel)
    assert scaled.trajectory.average_speed == pytest.approx(
        base.trajectory.average_speed * math.sqrt(s), rel=rel
    )
    assert scaled.trajectory.max_acceleration == base.trajectory.max_acceleration
    assert scaled.vehicle == load_airframe(name)
    assert scaled.controller == load_validated(
        BacksteppingGains, bundled_gains_path(missions.tuned_gains_name(name))
    )


@pytest.mark.parametrize("name", AIRFRAMES)
def test_tune_with_a_vehicle_flies_its_own_mission(name):
    config = TuningConfig(vehicle=name).validate()
    assert config.mission == missions.mission_name(name)
    assert TuningConfig().mission == "paper_forest"


@pytest.mark.parametrize("name", missions.SCALED_AIRFRAMES)
def test_the_shipped_gains_were_tuned_for_the_vehicle(name):
    header = bundled_gains_path(missions.tuned_gains_name(name)).read_text()
    assert f"--vehicle {name} " in header and "smoke test" not in header
    assert f"bundled scenario {missions.mission_name(name)}" in header


@pytest.mark.parametrize("name", AIRFRAMES)
def test_each_airframe_flies_its_paper_forest(name):
    result = fly(load_scenario(bundled_scenario_path(missions.mission_name(name))))
    m = result.metrics
    assert not m["collision"] and m["min_clearance_m"] > 0
    # Sub-millimetre tracking, as OS4's tuned gains do on paper_forest (0.36 mm).
    radius = load_airframe(name).vehicle_radius
    assert m["max_position_error_m"] < 2e-3 * radius / 0.382 + 1e-3, m["max_position_error_m"]
    assert m["final_position_error_m"] < 1e-3


@pytest.mark.slow
@pytest.mark.parametrize("name", AIRFRAMES)
def test_each_airframe_holds_the_1_m_step_envelope_with_its_gains(name):
    gains = load_validated(BacksteppingGains, bundled_gains_path(missions.tuned_gains_name(name)))
    # With the integrator of the airframe's missions (and tuning): at envelope.py's default
    # accuracy 1e-4 the Crazyflie's 1 m x step stalls RK3's error control at the rotor
    # limits (steps of 3e-5 s), which 1e-5 and below do not.
    scenario = load_scenario(bundled_scenario_path(missions.mission_name(name)))
    # Converged within 10 s (the documented table gives them 20 s), with no and with a large
    # yaw step (the table, examples/airframe_missions.py, has 30 deg too): a third of the
    # flying, for the suite's time budget.
    rows = envelope_rows(
        gains,
        sizes=[1.0],
        yaw_steps_deg=[0.0, 90.0],
        params=load_airframe(name),
        config=scenario.simulator,
        duration=10.0,
    )
    for row in rows:
        assert row["holds"], row
