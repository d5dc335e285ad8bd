"""The envelope's verdicts on hand-made step outcomes (no flights).

``StepOutcome.holds`` must fail a step on any one criterion (a failure, the
tilt beyond limit + slack, the final position error, the final yaw error),
and a row of ``envelope_rows`` holds only when every direction of its cell
holds; its other columns are the worst case over the cell.
"""

import dataclasses
import math

import numpy as np
import pytest

from quad_drake import envelope
from quad_drake.controller import BacksteppingGains
from quad_drake.envelope import StepOutcome, envelope_rows

LIMIT = 35.0  # deg, tilt limit the outcomes are judged against

GOOD = StepOutcome(
    position_step=(1.0, 0.0, 0.0),
    yaw_step_deg=30.0,
    max_tilt_deg=LIMIT + 2.0,
    final_position_error_m=0.004,
    final_yaw_error_deg=0.3,
    failure=None,
    logs=None,
)


def test_a_converged_step_within_the_tilt_slack_holds():
    assert GOOD.holds(tilt_limit_deg=LIMIT)
    assert dataclasses.replace(GOOD, max_tilt_deg=LIMIT + 3.0).holds(tilt_limit_deg=LIMIT)


@pytest.mark.parametrize(
    "change",
    [
        {"final_yaw_error_deg": 1.5},  # heading 1.5 deg off, the rest converged
        {"final_yaw_error_deg": 179.0},
        {"final_position_error_m": 0.02},
        {"max_tilt_deg": LIMIT + 3.5},
        {"failure": "simulation diverged at t = 3.2 s"},
    ],
    ids=["yaw", "yaw_reversed", "position", "tilt", "failure"],
)
def test_one_criterion_missed_fails_the_step(change):
    assert not dataclasses.replace(GOOD, **change).holds(tilt_limit_deg=LIMIT)


def test_tolerances_are_those_given():
    off = dataclasses.replace(GOOD, final_yaw_error_deg=1.5, final_position_error_m=0.02)
    assert off.holds(tilt_limit_deg=LIMIT, yaw_tolerance_deg=2.0, position_tolerance_m=0.03)
    assert not off.holds(tilt_limit_deg=LIMIT, yaw_tolerance_deg=1.0, position_tolerance_m=0.03)
    assert not off.holds(tilt_limit_deg=LIMIT, yaw_tolerance_deg=2.0, position_tolerance_m=0.01)


DIRECTIONS = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, -1.0]))


def fake_step(position_step, yaw_step, **_):
    """Hand-made outcomes: steps of 2 m fail downwards (position error 5 cm), a 90 deg
    yaw step ends 4 deg off along y; everything else converges, tilts growing with size."""
    size = float(np.linalg.norm(position_step))
    yaw_deg = math.degrees(yaw_step)
    down, along_y = position_step[2] < 0, position_step[1] > 0
    return StepOutcome(
        position_step=tuple(position_step),
        yaw_step_deg=yaw_deg,
        max_tilt_deg=10.0 * size + (1.0 if along_y else 0.0),
        final_position_error_m=0.05 if size == 2.0 and down else 0.001 * size,
        final_yaw_error_deg=4.0 if yaw_deg == 90.0 and along_y else 0.1,
        failure=None,
        logs=None,
    )


def test_a_row_holds_only_when_every_direction_holds(monkeypatch):
    monkeypatch.setattr(envelope, "fly_combined_step", fake_step)
    gains = BacksteppingGains(tilt_limit_deg=LIMIT)
    rows = envelope_rows(gains, sizes=[1.0, 2.0], yaw_steps_deg=[0.0, 90.0], directions=DIRECTIONS)
    # Worked out from fake_step: (size, yaw) -> holds, max tilt, max errors.
    expected = [
        (1.0, 0.0, True, 11.0, 0.001, 0.1),
        (1.0, 90.0, False, 11.0, 0.001, 4.0),  # y direction 4 deg off
        (2.0, 0.0, False, 21.0, 0.05, 0.1),  # downwards 5 cm off
        (2.0, 90.0, False, 21.0, 0.05, 4.0),
    ]
    assert [(r["size_m"], r["yaw_deg"], r["holds"]) for r in rows] == [e[:3] for e in expected]
    for row, (*_, tilt, position, yaw) in zip(rows, expected):
        assert row["max_tilt_deg"] == pytest.approx(tilt)
        assert row["max_final_position_error_m"] == pytest.approx(position)
        assert row["max_final_yaw_error_deg"] == pytest.approx(yaw)
        assert row["failures"] == 0


def test_a_failed_direction_is_counted_and_fails_the_row(monkeypatch):
    def one_diverges(position_step, yaw_step, **options):
        out = fake_step(position_step, yaw_step, **options)
        if position_step[0] > 0:
            out.failure = "simulation diverged at t = 1.0 s"
        return out

    monkeypatch.setattr(envelope, "fly_combined_step", one_diverges)
    rows = envelope_rows(
        BacksteppingGains(tilt_limit_deg=LIMIT),
        sizes=[1.0],
        yaw_steps_deg=[0.0],
        directions=DIRECTIONS,
    )
    assert [(r["holds"], r["failures"]) for r in rows] == [(False, 1)]
