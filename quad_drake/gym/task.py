"""Navigation to a goal: the reward, when an episode ends, and what the info dict says.

Termination (judged by a Drake Simulator monitor after every integrator step, so an
episode ends inside the step where it happens, and DrakeGymEnv reports ``terminated``):

* crash, ``crash_reason``:

  - "ground": the vehicle's centre below the ground plane z = 0;
  - "out_of_bounds": the centre outside the world's bounds (world.bounds);
  - "obstacle": the vehicle's bounding sphere (radius arm_length + propeller_radius)
    touched a trunk or box anywhere along the straight path of the integrator step: the
    exact swept clearance of the project's World.segment_clearance (its kernel,
    clearance_kernels.segment_minima, on the world's cached obstacle arrays), less the
    vehicle radius (CLEARANCE_DEFINITION), is below 0;
  - "lost_control": the state is not finite, the speed exceeds MAX_SPEED, an Euler rate
    MAX_EULER_RATE, or the pitch's magnitude MAX_PITCH (quad_drake.gym.observation);

* success: the centre within ``goal_radius`` of the goal at the end of an integrator
  step (a pass through the goal's ball between two step ends is not counted: at the
  default 10 ms steps that needs more than 2 goal_radius / 10 ms = 100 m/s, far beyond
  MAX_SPEED).

The checks run in that order, after a first one: a state that is not finite is
"lost_control" at once. Truncation (the time limit) is the environment's.

Reward of a step that took dt [s] (RewardConfig's weights)::

    r = progress * (d_before - d_after)                     d: distance to the goal [m]
        - rate * |Omega|^2 dt                               Omega: body rates [rad/s]
        - action * |a - a_hover|^2 dt                       a: the normalised action
        + success  (on reaching the goal)   - crash  (on a crash)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import EventStatus

from quad_drake.gym.observation import MAX_EULER_RATE, MAX_PITCH, MAX_SPEED
from quad_drake.laws import bind
from quad_drake.laws.rotation import inverse_euler_rate_map
from quad_drake.planning.clearance_kernels import segment_minima

__all__ = ["RewardConfig", "NavigationTask", "OUTCOMES", "CRASH_REASONS"]

# Eq. 8 inverted on plain floats (its body is arithmetic only).
_inverse_euler_rate_map = bind(inverse_euler_rate_map, "drake")

#: An episode's outcome so far (info["outcome"]).
OUTCOMES = ("flying", "success", "crash")
#: Why a crash ended the episode (info["crash_reason"]; None otherwise).
CRASH_REASONS = ("ground", "out_of_bounds", "obstacle", "lost_control")


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the step reward (module docstring); each a finite number >= 0."""

    progress: float = 1.0  # per m of distance to the goal gained
    rate: float = 0.01  # per (rad/s)^2 s of squared body rate
    action: float = 0.01  # per s of squared departure of the normalised action from hover
    success: float = 10.0  # once, on reaching the goal
    crash: float = 10.0  # once, on a crash

    def validate(self, *, owner: str = "RewardConfig") -> RewardConfig:
        """Raises ValueError naming the first weight that is not a finite number >= 0."""
        for name in ("progress", "rate", "action", "success", "crash"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
                or value < 0
            ):
                raise ValueError(f"{owner}.{name} = {value!r}: must be a finite number >= 0")
        return self


class NavigationTask:
    """The episode's goal, its termination monitor, reward and info (module docstring).

    vehicle: the diagram's VehicleSystems (its state and kinematics ports are read);
    goal_radius [m]; reward: RewardConfig; hover_action: the normalised action that holds
    the vehicle still (the action penalty's zero).
    """

    def __init__(self, vehicle, *, goal_radius: float, reward: RewardConfig, hover_action):
        self.vehicle = vehicle
        self.goal_radius = float(goal_radius)
        self.weights = reward
        self.hover_action = np.asarray(hover_action, float)
        self._hover = self.hover_action.tolist()
        self.action = self.hover_action.copy()
        self._succeeded = EventStatus.Succeeded()
        self._active = False
        self.outcome: str = "flying"
        self.crash_reason: str | None = None
        self.seed = -1
        self._segment = (np.empty((1, 3)), np.empty((1, 3)))

    # ---- the episode -----------------------------------------------------------------
    def suspend(self) -> None:
        """Stops judging until begin(): the context still holds the last episode's state."""
        self._active = False

    def begin(self, scenario, root_context, seed: int) -> None:
        """Starts judging the episode of ``scenario`` (resolved) whose state is set in
        ``root_context``; ``seed`` is reported in the info."""
        self.begin_at(scenario, root_context.get_time(), seed)

    def begin_at(self, scenario, time: float, seed: int) -> None:
        """begin() without a context: the episode starts at ``time`` [s] of this task's
        clock (the batched vector environment's per-vehicle episode time)."""
        self.goal = tuple(float(v) for v in scenario.goal)
        start = np.asarray(scenario.start, float)
        apart = float(np.linalg.norm(start - self.goal))
        if apart <= self.goal_radius:
            raise ValueError(
                f"episode seed {seed}: start {list(scenario.start)} and goal "
                f"{list(scenario.goal)} are {apart:.4g} m apart, within goal_radius = "
                f"{self.goal_radius!r} m: the episode would be over before it began"
            )
        self.world = scenario.world
        self._obstacles = bool(self.world.obstacle_names)
        # World.segment_clearance's own kernel on the world's cached obstacle arrays: the
        # same exact value, without re-deriving the arrays at every integrator step.
        self._obstacle_arrays = self.world.obstacle_arrays()
        self.radius = scenario.vehicle.vehicle_radius
        self.lo, self.hi = tuple(self.world.bounds.min), tuple(self.world.bounds.max)
        self.seed = int(seed)
        self.outcome, self.crash_reason = "flying", None
        self.action = self.hover_action.copy()
        self._previous = tuple(float(v) for v in start)
        self._x = [*self._previous, 0.0, 0.0, float(scenario.yaw), *[0.0] * 6]
        self.clearance = (
            self.world.point_clearance(start) - self.radius if self._obstacles else math.inf
        )
        self.distance = apart
        self.time = float(time)
        self._reward_distance, self._reward_time = self.distance, self.time
        self._active = True

    # ---- termination -----------------------------------------------------------------
    def _state(self, root_context) -> list[float]:
        plant = self.vehicle.plant.GetMyContextFromRoot(root_context)
        return self.vehicle.state_output_port.Eval(plant).tolist()

    def _judge(self, x: list[float]) -> tuple[str, str | None]:
        px, py, pz = x[0], x[1], x[2]
        if not math.isfinite(sum(x)):
            return "crash", "lost_control"
        if pz < 0.0:
            return "crash", "ground"
        lo, hi = self.lo, self.hi
        if not (lo[0] <= px <= hi[0] and lo[1] <= py <= hi[1] and lo[2] <= pz <= hi[2]):
            return "crash", "out_of_bounds"
        if self._obstacles:
            a, b = self._segment
            a[0, 0], a[0, 1], a[0, 2] = self._previous
            b[0, 0], b[0, 1], b[0, 2] = px, py, pz
            self.clearance = float(segment_minima(a, b, *self._obstacle_arrays)[0][0]) - self.radius
            if self.clearance < 0.0:
                return "crash", "obstacle"
        vx, vy, vz = x[6], x[7], x[8]
        if (
            vx * vx + vy * vy + vz * vz > MAX_SPEED * MAX_SPEED
            or max(abs(x[9]), abs(x[10]), abs(x[11])) > MAX_EULER_RATE
            or abs(x[4]) > MAX_PITCH
        ):
            return "crash", "lost_control"
        if self.distance <= self.goal_radius:
            return "success", None
        return "flying", None

    def monitor(self, root_context):
        """The Simulator monitor: ReachedTermination once the episode has ended."""
        if not self._active:
            return self._succeeded
        if self.judge(self._state(root_context), root_context.get_time()) == "flying":
            return self._succeeded
        return EventStatus.ReachedTermination(None, f"{self.outcome} {self.crash_reason or ''}")

    def judge(self, x: list[float], time: float) -> str:
        """Judges the Euler 12-state ``x`` (a list) at ``time`` [s], as the monitor does
        after an integrator step; returns the outcome (OUTCOMES)."""
        self._x = x
        gx, gy, gz = self.goal
        self.distance = math.sqrt((x[0] - gx) ** 2 + (x[1] - gy) ** 2 + (x[2] - gz) ** 2)
        self.time = time
        self.outcome, self.crash_reason = self._judge(x)
        self._previous = (x[0], x[1], x[2])
        return self.outcome

    @property
    def judged_state(self) -> list[float]:
        """The Euler 12-state judged last (the episode's start before the first judgement)."""
        return self._x

    # ---- reward and info -------------------------------------------------------------
    def _body_rates(self) -> tuple[float, float, float]:
        """Omega = W(eta)^-1 eta_dot [rad/s] of the state the monitor judged last (Eq. 8)."""
        x = self._x
        cf, sf, ct, st = math.cos(x[3]), math.sin(x[3]), math.cos(x[4]), math.sin(x[4])
        return _inverse_euler_rate_map(cf, sf, ct, st, x[9], x[10], x[11])

    def reward(self, system, root_context) -> float:
        """The reward of the step that has just ended (module docstring)."""
        w = self.weights
        dt = self.time - self._reward_time
        p, q, s = self._body_rates()
        departure = sum((a - h) ** 2 for a, h in zip(self.action.tolist(), self._hover))
        r = (
            w.progress * (self._reward_distance - self.distance)
            - w.rate * (p * p + q * q + s * s) * dt
            - w.action * departure * dt
        )
        if self.outcome == "success":
            r += w.success
        elif self.outcome == "crash":
            r -= w.crash
        self._reward_distance, self._reward_time = self.distance, self.time
        # A state gone non-finite (a crash) must not make the reward so.
        return float(r) if math.isfinite(r) else -float(w.crash)

    def info(self, simulator=None) -> dict:
        """A new info dict: outcome, is_success, is_crash, crash_reason, distance_to_goal [m],
        clearance [m] (beyond the vehicle radius; inf without obstacles), time [s],
        episode_seed."""
        return {
            "outcome": self.outcome,
            "is_success": self.outcome == "success",
            "is_crash": self.outcome == "crash",
            "crash_reason": self.crash_reason,
            "distance_to_goal": float(self.distance),
            "clearance": float(self.clearance),
            "time": float(self.time),
            "episode_seed": self.seed,
        }
