"""QuadrotorNavigationEnv: a Gymnasium environment over the vehicle's Drake diagram.

A ``pydrake.gym.DrakeGymEnv``: each ``step`` fixes the diagram's "action" input and
advances Drake's Simulator by ``time_step``; the observation is the diagram's
"observation" output (quad_drake.gym.observation), the reward and the termination come
from the episode's NavigationTask (quad_drake.gym.task). ``reset(seed=...)`` draws the
episode from the campaign (quad_drake.gym.episodes), sets the vehicle at rest, level, at
the start with the scenario's yaw, and reuses the Simulator (a new one is built only when
an episode's vehicle differs from the last one's).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces
from pydrake.gym import DrakeGymEnv
from pydrake.systems.analysis import SimulatorConfig

from quad_drake.gym.actions import (
    ACTION_LEVELS,
    DEFAULT_MAX_BODY_RATES,
    ActionScaling,
    action_scaling,
    check_max_body_rates,
)
from quad_drake.gym.diagram import EnvSimulation, build_simulation, default_simulator_config
from quad_drake.gym.episodes import TASKS, EpisodeSampler, default_campaign
from quad_drake.gym.observation import observation_bounds, observation_names
from quad_drake.gym.rate_controller import BodyRateGains
from quad_drake.gym.task import RewardConfig
from quad_drake.gym.vehicle import VEHICLE_BACKENDS, VehicleBuild
from quad_drake.scenario import integration_schemes

__all__ = ["QuadrotorNavigationEnv", "MAX_TIME_STEP", "MAX_RANGE_RAYS"]

#: The longest control period [s] an environment accepts.
MAX_TIME_STEP = 0.1
#: The most range rays an observation may carry.
MAX_RANGE_RAYS = 360
_OWNER = "QuadrotorNavigationEnv"


def _check_number(name: str, value, *, positive: bool = True, unit: str = "") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{_OWNER}.{name} = {value!r}: must be a finite number{unit}")
    if positive and value <= 0:
        raise ValueError(f"{_OWNER}.{name} = {value!r}: must be > 0{unit}")
    return float(value)


def _check_choice(name: str, value, choices) -> str:
    if value not in choices:
        raise ValueError(f"{_OWNER}.{name} = {value!r}: valid values are {', '.join(choices)}")
    return value


class QuadrotorNavigationEnv(DrakeGymEnv):
    """Fly a quadrotor to a goal, in open space ("waypoint") or through a forest ("forest").

    Spaces: the action is ``Box(-1, 1, (4,), float64)`` at ``action_level``
    "thrust_rates" (collective thrust and body rates) or "rotor_speeds", mapped to physical
    units by ``action_scaling`` (quad_drake.gym.actions); actions outside [-1, 1] are
    clipped, non-finite ones refused. The observation (quad_drake.gym.observation) is the
    plant's 12-state, then goal - position [m] (``goal_in_observation``) and
    ``range_rays`` horizontal ranges [m]; float64, bounded.

    Arguments (keyword-only after ``task``):

    - ``task``: "waypoint" or "forest": which default campaign the episodes come from.
    - ``action_level``: "thrust_rates" or "rotor_speeds" (ACTION_LEVELS).
    - ``campaign``: where episodes come from instead of the task's default: a campaign
      file (quad_drake.campaign), a Campaign, or a Scenario (every episode flies it).
    - ``time_step``: the control period [s], in (0, 0.1].
    - ``max_episode_time``: the time limit [s]; the step that ends nearest it truncates.
    - ``goal_radius``: how near the goal [m] counts as reaching it.
    - ``reward``: the step reward's weights (RewardConfig).
    - ``rate_gains``: the body-rate loop's bandwidths (BodyRateGains; "thrust_rates").
    - ``max_body_rates``: the body-rate commands of a = +-1, (roll, pitch, yaw) [rad/s].
    - ``goal_in_observation``: whether the observation ends with goal - position.
    - ``range_rays``: horizontal range rays in the observation (0: none), each reading up
      to ``max_range`` [m].
    - ``backend``: "fused" (one compiled system, the fast path) or "modular" (the
      project's separate systems: BodyRateController, RotorMixer, MotorDynamics,
      QuadrotorPlant).
    - ``simulator_config``: Drake's SimulatorConfig (default: default_simulator_config).
    - ``render_mode``: None or "ansi" (a line of text per render()).

    Bad arguments raise ValueError naming the argument and the value.
    """

    metadata: dict[str, Any] = {"render_modes": ["ansi"], "render_fps": 100}

    def __init__(
        self,
        task: str = "waypoint",
        *,
        action_level: str = "thrust_rates",
        campaign=None,
        time_step: float = 0.01,
        max_episode_time: float = 15.0,
        goal_radius: float = 0.5,
        reward: RewardConfig | None = None,
        rate_gains: BodyRateGains | None = None,
        max_body_rates=DEFAULT_MAX_BODY_RATES,
        goal_in_observation: bool = True,
        range_rays: int = 0,
        max_range: float = 5.0,
        backend: str = "fused",
        simulator_config: SimulatorConfig | None = None,
        render_mode: str | None = None,
    ):
        self.task = _check_choice("task", task, TASKS)
        self.action_level = _check_choice("action_level", action_level, ACTION_LEVELS)
        self.backend = _check_choice("backend", backend, VEHICLE_BACKENDS)
        time_step = _check_number("time_step", time_step, unit=" (s)")
        if time_step > MAX_TIME_STEP:
            raise ValueError(
                f"{_OWNER}.time_step = {time_step!r}: must be <= {MAX_TIME_STEP} s (a "
                f"control period)"
            )
        self.max_episode_time = _check_number("max_episode_time", max_episode_time, unit=" (s)")
        if self.max_episode_time < time_step:
            raise ValueError(
                f"{_OWNER}.max_episode_time = {max_episode_time!r}: must be at least one "
                f"time_step ({time_step!r} s)"
            )
        self.goal_radius = _check_number("goal_radius", goal_radius, unit=" (m)")
        self.max_range = _check_number("max_range", max_range, unit=" (m)")
        if (
            isinstance(range_rays, bool)
            or not isinstance(range_rays, (int, np.integer))
            or not 0 <= range_rays <= MAX_RANGE_RAYS
        ):
            raise ValueError(
                f"{_OWNER}.range_rays = {range_rays!r}: must be an integer in 0..{MAX_RANGE_RAYS}"
            )
        self.range_rays = int(range_rays)
        if not isinstance(goal_in_observation, bool):
            raise ValueError(
                f"{_OWNER}.goal_in_observation = {goal_in_observation!r}: must be True or False"
            )
        self.goal_in_observation = goal_in_observation
        if reward is not None and not isinstance(reward, RewardConfig):
            raise ValueError(f"{_OWNER}.reward = {reward!r}: must be a RewardConfig or None")
        self.reward_config = (reward or RewardConfig()).validate(owner=f"{_OWNER}.reward")
        if rate_gains is not None and not isinstance(rate_gains, BodyRateGains):
            raise ValueError(
                f"{_OWNER}.rate_gains = {rate_gains!r}: must be a BodyRateGains or None"
            )
        self.rate_gains = (rate_gains or BodyRateGains()).validate(owner=f"{_OWNER}.rate_gains")
        self.max_body_rates = check_max_body_rates(max_body_rates)
        if simulator_config is not None and not isinstance(simulator_config, SimulatorConfig):
            raise ValueError(
                f"{_OWNER}.simulator_config = {simulator_config!r}: must be a "
                f"pydrake SimulatorConfig or None"
            )
        self.simulator_config = simulator_config or default_simulator_config(time_step)
        scheme = self.simulator_config.integration_scheme
        if scheme not in integration_schemes():
            raise ValueError(
                f"{_OWNER}.simulator_config.integration_scheme = {scheme!r}: valid schemes "
                f"are {', '.join(integration_schemes())}"
            )
        self._check_rate_gains()
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"{_OWNER}.render_mode = {render_mode!r}: valid modes are None, "
                f"{', '.join(self.metadata['render_modes'])}"
            )
        self.sampler = EpisodeSampler(default_campaign(task) if campaign is None else campaign)
        base = self.sampler.base
        self.action_scaling: ActionScaling = action_scaling(
            self.action_level, base.vehicle, self.max_body_rates
        )
        self._bounds = base.world.bounds
        low, high = observation_bounds(
            self._bounds, self.goal_in_observation, self.range_rays, self.max_range
        )
        self.observation_names = observation_names(self.goal_in_observation, self.range_rays)
        self._sim: EnvSimulation | None = None
        self._reset_seed: int | None = None
        self._episode_seed = -1
        self.scenario = None
        # DrakeGymEnv writes its own render modes into self.metadata: give it a copy.
        self.metadata = dict(type(self).metadata)
        super().__init__(
            simulator=self._simulator_for_episode,
            time_step=time_step,
            action_space=spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float64),
            observation_space=spaces.Box(low, high, dtype=np.float64),
            reward=self._reward,
            action_port_id="action",
            observation_port_id="observation",
            render_mode=render_mode,
            reset_handler=self._reset_handler,
        )
        self.metadata = {"render_modes": ["ansi"], "render_fps": 1.0 / time_step}
        # DrakeGymEnv's constructor does not keep an info handler: set it here.
        self.info_handler = self._info

    # ---- checks ----------------------------------------------------------------------
    def _check_rate_gains(self) -> None:
        """The body-rate loop must be well inside the fixed-step integrator's stability."""
        if self.action_level != "thrust_rates":
            return
        step = self.simulator_config.max_step_size
        fastest = max(self.rate_gains.roll, self.rate_gains.pitch, self.rate_gains.yaw)
        if fastest * step > 1.0:
            raise ValueError(
                f"{_OWNER}.rate_gains = {self.rate_gains!r}: a bandwidth of {fastest:g} 1/s "
                f"with integrator steps of {step:.4g} s (simulator_config.max_step_size) "
                f"gives K h = {fastest * step:.3g} > 1; lower the gains or the step"
            )

    # ---- the episode -----------------------------------------------------------------
    def _build(self, scenario) -> VehicleBuild:
        motor = scenario.motor.time_constant if scenario.motor.is_active else 0.0
        return VehicleBuild(
            level=self.action_level,
            backend=self.backend,
            params=scenario.vehicle,
            plant_params=scenario.simulated_vehicle,
            model=scenario.plant_model,
            motor_time_constant=float(motor),
            rate_gains=self.rate_gains,
            disturbance=tuple(scenario.disturbance.as_vector()),
        )

    def _check_episode(self, scenario, seed: int) -> None:
        b = scenario.world.bounds
        if list(b.min) != list(self._bounds.min) or list(b.max) != list(self._bounds.max):
            raise ValueError(
                f"episode seed {seed}: world.bounds (min {list(b.min)}, max {list(b.max)}) "
                f"differ from the base scenario's, which the observation space is drawn "
                f"from (min {list(self._bounds.min)}, max {list(self._bounds.max)}): the "
                f"campaign must not vary world.bounds"
            )
        if scenario.vehicle != self.sampler.base.vehicle:
            raise ValueError(
                f"episode seed {seed}: the campaign varies the vehicle, which the action "
                f"scaling is drawn from; vary model_error instead (the simulated vehicle)"
            )

    def _simulator_for_episode(self, generator):
        """DrakeGymEnv's simulator factory: draws the episode, reuses or builds the Simulator."""
        if self._reset_seed is not None:
            seed = self._reset_seed
        else:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        scenario = self.sampler.draw(seed)
        self._check_episode(scenario, seed)
        build = self._build(scenario)
        if self._sim is None or self._sim.build != build:
            low, high = self.observation_space.low, self.observation_space.high
            self._sim = build_simulation(
                build,
                self.action_scaling,
                observation_low=low,
                observation_high=high,
                goal_in_observation=self.goal_in_observation,
                range_rays=self.range_rays,
                max_range=self.max_range,
                goal_radius=self.goal_radius,
                reward=self.reward_config,
                simulator_config=self.simulator_config,
            )
        self._sim.task.suspend()
        self.scenario, self._episode_seed = scenario, seed
        return self._sim.simulator

    def _reset_handler(self, simulator, context, seed=None) -> None:
        """DrakeGymEnv's reset handler: the episode's initial state, goal and obstacles."""
        sim, scenario = self._sim, self.scenario
        assert sim is not None and scenario is not None
        x0 = np.zeros(12)
        x0[:3] = scenario.start
        x0[5] = scenario.yaw
        sim.vehicle.set_initial_state(context, x0)
        sim.observation.set_episode(
            sim.observation.GetMyMutableContextFromRoot(context), scenario.goal, scenario.world
        )
        sim.action_port.FixValue(context, sim.task.hover_action)
        sim.task.begin(scenario, context, self._episode_seed)
        # Again, now on this episode's state: the integrator and the monitor start here.
        simulator.Initialize()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Starts an episode: the campaign's run with ``seed`` (an integer >= 0), or, without
        one, with a seed drawn from the environment's generator. ``options`` must be None
        or empty. Returns (observation, info)."""
        if options:
            raise ValueError(f"{_OWNER}.reset: options = {options!r}: no options are supported")
        if seed is not None and (
            isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0
        ):
            raise ValueError(f"{_OWNER}.reset: seed = {seed!r}: must be an integer >= 0 or None")
        self._reset_seed = None if seed is None else int(seed)
        return super().reset(seed=self._reset_seed)

    def step(self, action):
        """Holds ``action`` (4, clipped into [-1, 1]) for time_step; returns (observation,
        reward, terminated, truncated, info)."""
        sim = self._sim
        if sim is None:
            raise RuntimeError(f"{_OWNER}.step: call reset() first")
        try:
            a = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            a = np.full(1, np.nan)  # not numbers: refused below, naming the action
        if a.shape != (4,) or not np.isfinite(a).all():
            raise ValueError(
                f"{_OWNER}.step: action = {action!r}: must be 4 finite numbers "
                f"(normalised, in [-1, 1])"
            )
        a = a.clip(-1.0, 1.0)
        sim.task.action = a
        observation, reward, terminated, truncated, info = super().step(a)
        if not info:  # the Simulator raised: DrakeGymEnv truncates, with an empty info
            info = sim.task.info()
            info["simulation_error"] = True
        elif not terminated and sim.task.time > self.max_episode_time - 0.5 * self.time_step:
            truncated = True
        return observation, float(reward), bool(terminated), bool(truncated), info

    def _reward(self, system, context) -> float:
        assert self._sim is not None
        return self._sim.task.reward(system, context)

    def _info(self, simulator) -> dict:
        assert self._sim is not None
        return self._sim.task.info()

    def render(self):
        """render_mode "ansi": one line (time, position, distance to the goal, outcome)."""
        if self.render_mode != "ansi":
            return None
        if self._sim is None:
            return "not reset yet"
        t = self._sim.task
        x = self._sim.vehicle.state_output_port.Eval(
            self._sim.vehicle.plant.GetMyContextFromRoot(self.simulator.get_context())
        )
        reason = f" ({t.crash_reason})" if t.crash_reason else ""
        return (
            f"t = {t.time:.2f} s  p = ({x[0]:.2f}, {x[1]:.2f}, {x[2]:.2f}) m  "
            f"|goal - p| = {t.distance:.2f} m  {t.outcome}{reason}"
        )

    # ---- conveniences ----------------------------------------------------------------
    @property
    def hover_action(self) -> np.ndarray:
        """The normalised action that holds the controller-side vehicle still: thrust m g
        and zero rates, or every rotor at sqrt(m g / (4 Kf))."""
        vehicle = self.sampler.base.vehicle
        if self.action_level == "thrust_rates":
            return self.action_scaling.to_action([vehicle.mass * vehicle.gravity, 0, 0, 0])
        return self.action_scaling.to_action([vehicle.hover_rotor_speed()] * 4)

    @property
    def episode_seed(self) -> int:
        """The campaign seed of the current episode (-1 before the first reset)."""
        return self._episode_seed

    @property
    def vehicle_systems(self):
        """The current diagram's VehicleSystems (None before the first reset)."""
        return None if self._sim is None else self._sim.vehicle

    def plant_state(self) -> np.ndarray:
        """The plant's Euler 12-state now (unwrapped angles; see quad_drake.plant)."""
        if self._sim is None:
            raise RuntimeError(f"{_OWNER}.plant_state: call reset() first")
        v = self._sim.vehicle
        return v.state_output_port.Eval(v.plant.GetMyContextFromRoot(self.simulator.get_context()))
