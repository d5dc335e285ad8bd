"""Flight envelope: combined position and yaw steps from hover.

Property: from hover, any position step up to 2 m in any direction together
with any yaw step up to +-180 deg converges to < 1 cm and < 1 deg within 20 s,
and the tilt (angle between body z and world z) never exceeds the tilt limit
by more than 3 deg. Hypothesis draws the steps from a fixed seed
(derandomize), so CI flies the same cases every time; the explicit examples
are the cases that flipped the vehicle before the desaturating mixer and the
measured-heading attitude reference.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from quad_drake.controller import BacksteppingGains
from quad_drake.envelope import fly_combined_step

GAINS = BacksteppingGains()
TILT_SLACK_DEG = 3.0


def _check(outcome, step, yaw):
    assert outcome.failure is None, outcome.failure
    logs = outcome.logs
    s = logs.state
    target = np.array([0.0, 0.0, 5.0]) + np.asarray(step)
    assert logs.time[-1] == pytest.approx(20.0)
    # The tilt from the rotation matrix: body z = R e_z, its angle to world z.
    body_z_up = np.cos(s[3]) * np.cos(s[4])
    tilt = np.degrees(np.arccos(np.clip(body_z_up, -1, 1)))
    assert tilt.max() <= GAINS.tilt_limit_deg + TILT_SLACK_DEG, (
        f"step {step} m, yaw {math.degrees(yaw):.1f} deg: tilt {tilt.max():.2f} deg"
    )
    error = np.linalg.norm(s[:3, -1] - target)
    yaw_error = abs(math.degrees(math.remainder(s[5, -1] - yaw, 2 * math.pi)))
    assert error < 0.01, f"step {step} m, yaw {math.degrees(yaw):.1f} deg: {100 * error:.3f} cm"
    assert yaw_error < 1.0, f"step {step} m, yaw {math.degrees(yaw):.1f} deg: {yaw_error:.3f} deg"


@st.composite
def combined_steps(draw):
    direction = np.array([draw(st.floats(-1, 1)) for _ in range(3)])
    norm = np.linalg.norm(direction)
    size = draw(st.floats(0.0, 2.0))
    step = tuple(direction / norm * size) if norm > 1e-3 else (0.0, 0.0, 0.0)
    yaw = math.radians(draw(st.floats(-180.0, 180.0)))
    return step, yaw


@pytest.mark.slow
@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(combined_steps())
@example(((0.0, 1.0, 0.0), math.radians(30)))  # tilted past 130 deg and crashed
@example(((0.5, 0.5, 0.0), math.radians(30)))  # crashed
@example(((1.0, 0.0, 0.0), math.radians(15)))  # tilted to 42 deg
@example(((1.155, -1.155, -1.155), math.radians(-179.9)))  # paper_faithful diverges here
def test_combined_steps_converge_and_respect_the_tilt_limit(case):
    step, yaw = case
    _check(fly_combined_step(step, yaw, gains=GAINS), step, yaw)


@pytest.mark.slow
def test_paper_faithful_law_breaks_where_documented():
    """The documented envelope note: the paper's law (per-rotor clipping, roll and
    pitch solved at the yaw reference) leaves the Euler envelope on a 2 m
    diagonal step down with a 180 deg turn, which the default law flies."""
    step, yaw = (1.155, -1.155, -1.155), math.radians(-179.9)
    paper = fly_combined_step(step, yaw, gains=BacksteppingGains(paper_faithful=True))
    assert paper.failure is not None and "pitch reached" in paper.failure, paper.failure
