"""What the agent observes: the plant state, the goal's offset and (optionally) a range ring.

Observation layout (``observation_names``), float64:

=======  ==========================================================  =====
entries  meaning                                                     unit
=======  ==========================================================  =====
0-2      position x, y, z (world frame, z up)                        m
3-5      roll, pitch, yaw (ZYX Euler angles; roll and yaw wrapped    rad
         into [-pi, pi])
6-8      velocity xdot, ydot, zdot (world frame)                     m/s
9-11     Euler-angle rates rolldot, pitchdot, yawdot                 rad/s
12-14    goal - position, world frame (when goal_in_observation)     m
15-      the ranges of ``range_rays`` horizontal rays (when > 0),    m
         at azimuths 2 pi i / range_rays from the heading
=======  ==========================================================  =====

Entries 0-11 are the plant's ``state`` output (QuadrotorPlant, docs/equations.md §1.1),
with the two unbounded angles wrapped. Every entry is clipped into the observation space
(a non-finite one is first made 0 or finite), whose bounds lie beyond the termination
envelope (the world's bounds, MAX_SPEED, MAX_EULER_RATE, MAX_PITCH): a flight that has
not ended is never clipped.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.plant import STATE_NAMES
from quad_drake.sensors.range import cast_rays
from quad_drake.simulation import MAX_PITCH

__all__ = [
    "NavigationObservation",
    "observation_names",
    "observation_bounds",
    "MAX_SPEED",
    "MAX_EULER_RATE",
    "MAX_PITCH",
    "POSITION_MARGIN",
]

#: The termination envelope [m/s, rad/s]: a flight faster than MAX_SPEED, with an Euler
#: rate above MAX_EULER_RATE, or with |pitch| > MAX_PITCH (the Euler angles' singularity
#: is at 90 deg) has lost control (quad_drake.gym.task).
MAX_SPEED, MAX_EULER_RATE = 20.0, 40.0
#: How far [m] the observation space's positions reach beyond the world's bounds.
POSITION_MARGIN = 1.0


def observation_names(goal_in_observation: bool, range_rays: int) -> tuple[str, ...]:
    """The observation's entries, in order (see the module docstring)."""
    names = list(STATE_NAMES)
    if goal_in_observation:
        names += ["goal_dx", "goal_dy", "goal_dz"]
    names += [f"range_{i}" for i in range(range_rays)]
    return tuple(names)


def observation_bounds(
    bounds, goal_in_observation: bool, range_rays: int, max_range: float
) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation space for the world ``bounds`` (a Bounds) [m]."""
    lo = np.asarray(bounds.min, float) - POSITION_MARGIN
    hi = np.asarray(bounds.max, float) + POSITION_MARGIN
    speed, rate = 2.0 * MAX_SPEED, 2.0 * MAX_EULER_RATE
    low = [*lo, -math.pi, -0.5 * math.pi, -math.pi, -speed, -speed, -speed, -rate, -rate, -rate]
    high = [*hi, math.pi, 0.5 * math.pi, math.pi, speed, speed, speed, rate, rate, rate]
    if goal_in_observation:
        span = hi - lo
        low += list(-span)
        high += list(span)
    low += [0.0] * range_rays
    high += [float(max_range)] * range_rays
    return np.array(low), np.array(high)


@njit(cache=True, nogil=True)
def fill_observation(x, goal, with_goal, low, high, out):
    """The state and goal entries of the observation (module docstring) into out[:12]
    (out[:15] with_goal); every entry of out then made finite (NaN: 0) and clipped into
    [low, high]. The ranges, if any, must be in out already."""
    for i in range(12):
        out[i] = x[i]
    two_pi = 2.0 * math.pi
    for i in (3, 5):  # roll and yaw into [-pi, pi]
        out[i] = x[i] - two_pi * math.floor((x[i] + math.pi) / two_pi)
    if with_goal:
        for i in range(3):
            out[12 + i] = goal[i] - x[i]
    for i in range(out.shape[0]):
        v = out[i]
        if v != v:
            v = 0.0
        out[i] = min(max(v, low[i]), high[i])


class NavigationObservation(LeafSystem):
    """The observation vector of the module docstring, from the plant state.

    .. pydrake_system::

        name: NavigationObservation
        input_ports:
        - state
        output_ports:
        - observation

    - state (12): the plant's Euler 12-state (m, rad, m/s, rad/s).
    - observation (12 + 3 goal_in_observation + range_rays): see the module docstring;
      clipped into [low, high] (observation_bounds).

    Parameters (set per episode): ``goal`` (numeric, 3) [m], the goal position; the
    world's obstacles (abstract: the trunks (n, 4) and boxes (m, 6) arrays of
    World.obstacle_arrays) that the rays hit. The ranges come from the project's lidar
    ray caster (quad_drake.sensors.range.cast_rays): each ray leaves the vehicle's centre
    horizontally, at azimuth yaw + 2 pi i / range_rays, and reads the distance to the
    first trunk or box surface [m], max_range where nothing is nearer. No state; direct
    feedthrough from state.
    """

    def __init__(
        self,
        low,
        high,
        *,
        goal_in_observation: bool = True,
        range_rays: int = 0,
        max_range: float = 5.0,
    ):
        LeafSystem.__init__(self)
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.goal_in_observation = bool(goal_in_observation)
        self.range_rays, self.max_range = int(range_rays), float(max_range)
        self.size = 12 + 3 * self.goal_in_observation + self.range_rays
        if self.low.shape != (self.size,) or self.high.shape != (self.size,):
            raise ValueError(
                f"NavigationObservation: low and high must have {self.size} entries, got "
                f"{self.low.shape} and {self.high.shape}"
            )
        azimuths = 2.0 * math.pi * np.arange(self.range_rays) / max(self.range_rays, 1)
        self._azimuths = azimuths
        self.state_input_port = self.DeclareVectorInputPort("state", 12)
        self._goal_index = self.DeclareNumericParameter(BasicVector(np.zeros(3)))
        self._obstacles_index = self.DeclareAbstractParameter(
            AbstractValue.Make((np.zeros((0, 4)), np.zeros((0, 6))))
        )
        self.observation_output_port = self.DeclareVectorOutputPort(
            "observation", self.size, self._calc_observation
        )
        # Compiled (or loaded from numba's cache) now, not in the first step.
        fill_observation(
            np.zeros(12),
            np.zeros(3),
            self.goal_in_observation,
            self.low,
            self.high,
            np.empty(self.size),
        )

    def set_episode(self, context, goal, world) -> None:
        """Sets the goal [m] and the obstacles (a World) in this system's ``context``."""
        context.get_mutable_numeric_parameter(self._goal_index).SetFromVector(
            np.asarray(goal, float)
        )
        trees, boxes = world.obstacle_arrays()[:2]
        context.get_mutable_abstract_parameter(self._obstacles_index).set_value(
            (np.ascontiguousarray(trees), np.ascontiguousarray(boxes))
        )

    def ray_directions(self, yaw: float) -> np.ndarray:
        """The rays' unit directions (range_rays, 3) in the world frame at heading ``yaw``."""
        a = yaw + self._azimuths
        return np.ascontiguousarray(np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1))

    def _calc_observation(self, context, output):
        trees, boxes = context.get_abstract_parameter(self._obstacles_index).get_value()
        goal = context.get_numeric_parameter(self._goal_index).get_value()
        output.SetFromVector(self.observe(self.state_input_port.Eval(context), goal, trees, boxes))

    def observe(self, x, goal, trees, boxes) -> np.ndarray:
        """The observation of the Euler 12-state ``x`` for the ``goal`` [m] and the
        obstacles (the trunks and boxes arrays of World.obstacle_arrays), as the output
        port computes it (for callers without a context: the batched vector environment)."""
        obs = np.empty(self.size)
        if self.range_rays:
            ranges = cast_rays(x[:3], self.ray_directions(x[5]), self.max_range, trees, boxes)
            obs[self.size - self.range_rays :] = ranges
        # A state gone non-finite (the flight has then ended) still gives a valid vector.
        fill_observation(x, goal, self.goal_in_observation, self.low, self.high, obs)
        return obs
