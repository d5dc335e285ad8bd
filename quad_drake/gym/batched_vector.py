"""BatchedNavigationVectorEnv: N navigation episodes on one BatchedVehicle and one Simulator.

A ``gymnasium.vector.VectorEnv`` whose ``num_envs`` vehicles are one BatchedVehicle
(quad_drake.gym.batched_vehicle): a step holds the N actions for ``time_step`` and
advances one Drake Simulator, so the N vehicles' dynamics are one compiled derivative per
integrator stage. Everything else is the single environment's (QuadrotorNavigationEnv),
called per vehicle: the arguments and their checks, the spaces and the action scaling, the
episodes (EpisodeSampler), the judging of each integrator step, the reward and the info
(NavigationTask: the same crash, obstacle and success tests on the project's world
queries, each vehicle against its own episode's forest) and the observation
(NavigationObservation.observe).

Agreement with ``gymnasium.vector.SyncVectorEnv`` over QuadrotorNavigationEnv: the same
seeds and actions give the same episodes, terminations and truncations, and observations
and rewards equal to rounding (tests/test_gym.py bounds them by 1e-12): the one Simulator
clock runs on across the vehicles' episodes, so an episode that began at t0 > 0 has
integrator steps (t0 + k dt + dt) - (t0 + k dt) that differ from a single environment's in
the last bits.

Seeding (as SyncVectorEnv's): ``reset(seed=s)`` gives vehicle i the episode of seed s + i
and seeds vehicle i's generator with s + i; a list gives each vehicle its own (None: left
as it is); every later episode of vehicle i (an autoreset) has a seed drawn from that
generator, as QuadrotorNavigationEnv.reset() without a seed draws one.

Autoreset (``autoreset_mode``):

* "next_step" (AutoresetMode.NEXT_STEP, Gymnasium's default): the step after a vehicle's
  episode ended starts its next episode; that step ignores the vehicle's action and
  returns its first observation, reward 0, terminated and truncated False, and the new
  episode's info.
* "same_step" (AutoresetMode.SAME_STEP): the step that ends an episode starts the next
  one at once; the ending's observation and info are in ``info["final_obs"]`` and
  ``info["final_info"]``.

A vehicle's new episode writes only its slice of the continuous state
(BatchedVehicle.set_vehicle_states) and its own task, goal and obstacles; the others fly
on. A vehicle whose episode ends inside a control period (several integrator steps) is no
longer judged, and its observation is the state it was judged in, as a single
environment stops its Simulator there.

Limitations: the N vehicles share the action level and the simulated vehicle
(VehicleBuild: vehicle, model_error, plant model, motor lag, constant disturbance): a
campaign whose episodes differ in it is refused when such an episode is drawn (use
``vectorization_mode="sync"``); the integration must have fixed steps
(``use_error_control=False``, the default), since one vehicle's error would set every
vehicle's step; ``backend`` is "fused" only (the batched laws are the fused vehicle's);
no ``render_mode``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus

from quad_drake.gym.batched_vehicle import MAX_VEHICLES, BatchedVehicle
from quad_drake.gym.env import QuadrotorNavigationEnv
from quad_drake.gym.observation import NavigationObservation
from quad_drake.gym.task import NavigationTask

__all__ = ["BatchedNavigationVectorEnv", "AUTORESET_MODES", "REBASE_TIME"]

#: The autoreset modes BatchedNavigationVectorEnv supports.
AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
#: Simulated time [s] after which the shared clock is set back to 0 between two steps
#: (the episodes' own clocks are kept), so that its rounding stays far below a step.
REBASE_TIME = 1000.0
_SNAKE_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}
_OWNER = "BatchedNavigationVectorEnv"
_MAX_SEED = 2**63 - 1


class BatchedNavigationVectorEnv(VectorEnv):
    """``num_envs`` QuadrotorNavigationEnv episodes flown together on one BatchedVehicle.

    Arguments: ``task`` and every keyword argument of QuadrotorNavigationEnv
    (``action_level``, ``campaign``, ``time_step`` [s], ``max_episode_time`` [s],
    ``goal_radius`` [m], ``reward``, ``rate_gains``, ``max_body_rates`` [rad/s],
    ``goal_in_observation``, ``range_rays``, ``max_range`` [m], ``simulator_config``),
    checked as it checks them; ``backend`` must be "fused" and ``render_mode`` None.
    ``num_envs``: the number of vehicles, 1..MAX_VEHICLES. ``autoreset_mode``: AutoresetMode.NEXT_STEP
    (default; or "next_step", "NextStep") or AutoresetMode.SAME_STEP ("same_step",
    "SameStep") (module docstring).

    Spaces: ``single_observation_space`` and ``single_action_space`` are the single
    environment's; ``observation_space`` is Box (num_envs, size) float64 and
    ``action_space`` Box(-1, 1, (num_envs, 4), float64). ``step`` returns the observations
    (num_envs, size), rewards (num_envs,) float64, terminations and truncations
    (num_envs,) bool, and the infos merged as SyncVectorEnv merges them (a key's array and
    its "_key" mask). Bad arguments raise ValueError naming the argument and the value.
    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        task: str = "waypoint",
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        backend: str = "fused",
        render_mode: str | None = None,
        **env_kwargs,
    ):
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or not 1 <= num_envs <= MAX_VEHICLES
        ):
            raise ValueError(
                f"{_OWNER}.num_envs = {num_envs!r}: must be an integer in 1..{MAX_VEHICLES}"
            )
        mode = _SNAKE_MODES.get(autoreset_mode) if isinstance(autoreset_mode, str) else None
        if mode is None:
            try:
                mode = AutoresetMode(autoreset_mode)
            except ValueError:
                mode = None
        if mode not in AUTORESET_MODES:
            raise ValueError(
                f"{_OWNER}.autoreset_mode = {autoreset_mode!r}: valid modes are "
                f"{', '.join(f'{m.value} ({name!r})' for name, m in _SNAKE_MODES.items())}"
            )
        if backend != "fused":
            raise ValueError(
                f"{_OWNER}.backend = {backend!r}: the batched vehicle is the fused one, "
                f"backend 'fused' only (vectorization_mode='sync' for the others)"
            )
        if render_mode is not None:
            raise ValueError(f"{_OWNER}.render_mode = {render_mode!r}: only None is supported")
        #: The single environment this one batches: its checked arguments, spaces, action
        #: scaling, episode sampler and checks (never reset).
        self.single_env = single = QuadrotorNavigationEnv(task, **env_kwargs)
        config = single.simulator_config
        if config.use_error_control:
            raise ValueError(
                f"{_OWNER}.simulator_config.use_error_control = True: the batched vehicles "
                f"share one integrator, whose step must be fixed (one vehicle's error "
                f"would set every vehicle's step)"
            )
        self.num_envs = n = int(num_envs)
        self.autoreset_mode = mode
        self.render_mode = None
        self.metadata = {"render_modes": [], "autoreset_mode": mode}
        self.time_step = single.time_step
        self.max_episode_time = single.max_episode_time
        self.action_scaling = single.action_scaling
        self.hover_action = single.hover_action
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._offset = np.asarray(self.action_scaling.offset, float)
        self._scale = np.asarray(self.action_scaling.scale, float)
        low, high = single.observation_space.low, single.observation_space.high
        self._observer = NavigationObservation(
            low,
            high,
            goal_in_observation=single.goal_in_observation,
            range_rays=single.range_rays,
            max_range=single.max_range,
        )
        self._tasks = [
            NavigationTask(
                None,
                goal_radius=single.goal_radius,
                reward=single.reward_config,
                hover_action=self.hover_action,
            )
            for _ in range(n)
        ]
        # The batch's vehicle: the one of the campaign's first seed (every episode must
        # fly the same; _draw checks).
        first = single.sampler.draw(0)
        single._check_episode(first, 0)
        self.build = build = single._build(first)
        self.vehicle = BatchedVehicle(
            n,
            build.level,
            build.params,
            plant_params=build.plant_params,
            model=build.model,
            motor_time_constant=build.motor_time_constant,
            rate_gains=build.rate_gains,
        )
        # In a Diagram, as the single environment's vehicle is: Drake's integrators update
        # a diagram's state with other floating-point operations than a leaf system's, and
        # the same ones give the same rounding.
        builder = DiagramBuilder()
        builder.AddNamedSystem("batched_vehicle", self.vehicle)
        builder.ExportInput(self.vehicle.commands_input_port, "commands")
        builder.ExportInput(self.vehicle.disturbances_input_port, "disturbances")
        self.diagram = builder.Build()
        self.diagram.set_name(f"quad_drake_gym_batched_{build.level}")
        self.simulator = Simulator(self.diagram)
        ApplySimulatorConfig(config, self.simulator)
        self._root = root = self.simulator.get_mutable_context()
        self._context = self.vehicle.GetMyMutableContextFromRoot(root)
        self._commands = self.diagram.GetInputPort("commands").FixValue(
            root, np.tile(self.action_scaling.to_command(self.hover_action), n)
        )
        self.diagram.GetInputPort("disturbances").FixValue(
            root, np.tile(np.asarray(build.disturbance, float), n)
        )
        self.simulator.set_monitor(self._monitor)
        self._succeeded = EventStatus.Succeeded()
        self._advancing = False
        self._judging = np.zeros(n, dtype=bool)
        self._autoreset = np.zeros(n, dtype=bool)
        self._t0 = np.zeros(n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._goals: list[Any] = [None] * n
        self._obstacles: list[Any] = [None] * n
        #: Each vehicle's episode (a resolved Scenario; None before the first reset).
        self.scenarios: list[Any] = [None] * n
        #: Each vehicle's episode seed (-1 before the first reset).
        self.episode_seeds = np.full(n, -1, dtype=np.int64)
        self._observations = np.zeros((n, self._observer.size))
        self._is_reset = False
        self.closed = False

    # ---- episodes ---------------------------------------------------------------------
    def _draw(self, i: int, seed: int | None):
        """Vehicle i's next episode: the scenario of ``seed`` or of a seed from its generator."""
        if seed is None:
            rng = self._rngs[i]
            assert rng is not None
            seed = int(rng.integers(0, _MAX_SEED))
        single = self.single_env
        scenario = single.sampler.draw(seed)
        single._check_episode(scenario, seed)
        if single._build(scenario) != self.build:
            raise ValueError(
                f"episode seed {seed}: the campaign draws a simulated vehicle (model_error, "
                f"plant model, motor lag or constant disturbance) other than the batch's "
                f"(seed 0's), but {_OWNER}'s vehicles share one: make the vector "
                f"environment with vectorization_mode='sync'"
            )
        return seed, scenario

    def _begin(self, indices, drawn) -> None:
        """Sets the vehicles ``indices`` at the start of their ``drawn`` (seed, scenario),
        as the single environment's reset does; their episode clocks start now."""
        if not indices:
            return
        euler = []
        for _, scenario in drawn:
            x0 = np.zeros(12)
            x0[:3] = scenario.start
            x0[5] = scenario.yaw
            euler.append(x0)
        self.vehicle.set_vehicle_states(self._context, indices, euler)
        states = self.vehicle.states_output_port.Eval(self._context)
        now = self._context.get_time()
        for i, (seed, scenario) in zip(indices, drawn, strict=True):
            task = self._tasks[i]
            task.begin_at(scenario, 0.0, seed)
            # The single environment's Simulator.Initialize() calls the monitor once on
            # the initial state: so does this.
            self._judging[i] = task.judge(states[12 * i : 12 * i + 12].tolist(), 0.0) == "flying"
            self._t0[i] = now
            trees, boxes = scenario.world.obstacle_arrays()[:2]
            self._obstacles[i] = (np.ascontiguousarray(trees), np.ascontiguousarray(boxes))
            self._goals[i] = np.asarray(scenario.goal, float)
            self.scenarios[i] = scenario
            self.episode_seeds[i] = seed
            self._observations[i] = self._observe(i)

    def _rest_state(self, i: int) -> np.ndarray:
        """An Euler 12-state at rest where vehicle i is (at the origin if that is not finite)."""
        x = np.zeros(12)
        position = np.asarray(self._tasks[i].judged_state[:3], float)
        if np.isfinite(position).all():
            x[:3] = position
        return x

    def _observe(self, i: int) -> np.ndarray:
        trees, boxes = self._obstacles[i]
        return self._observer.observe(
            np.array(self._tasks[i].judged_state), self._goals[i], trees, boxes
        )

    def _monitor(self, context):
        """Judges every vehicle still flying after each integrator step of a step()."""
        if self._advancing:
            t = context.get_time()
            states = self.vehicle.states_output_port.Eval(self._context)
            t0, tasks = self._t0, self._tasks
            for i in np.flatnonzero(self._judging).tolist():
                if tasks[i].judge(states[12 * i : 12 * i + 12].tolist(), t - t0[i]) != "flying":
                    self._judging[i] = False
        return self._succeeded

    # ---- the VectorEnv API ----------------------------------------------------------------
    def _seeds(self, seed) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds: list = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)) and len(seed) == n:
            seeds = list(seed)
        else:
            raise ValueError(
                f"{_OWNER}.reset: seed = {seed!r}: must be None, an integer >= 0 or a list "
                f"of {n} (num_envs) integers >= 0 or None"
            )
        for s in seeds:
            if s is not None and (
                isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 0
            ):
                raise ValueError(
                    f"{_OWNER}.reset: seed = {seed!r}: the seeds must be integers >= 0 or None"
                )
        return [None if s is None else int(s) for s in seeds]

    def reset(self, *, seed=None, options: dict | None = None) -> tuple:
        """Starts every vehicle's episode (module docstring: seeding). ``options`` must be
        None or empty. Returns (observations (num_envs, size), infos)."""
        if options:
            raise ValueError(f"{_OWNER}.reset: options = {options!r}: no options are supported")
        seeds = self._seeds(seed)
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(s)[0]
        self._root.SetTime(0.0)
        self._advancing = False
        self.simulator.Initialize()
        drawn = [self._draw(i, s) for i, s in enumerate(seeds)]
        indices = list(range(self.num_envs))
        self._begin(indices, drawn)
        self._autoreset[:] = False
        self._is_reset = True
        infos: dict[str, Any] = {}
        for i in indices:
            infos = self._add_info(infos, self._tasks[i].info(), i)
        return self._observations.copy(), infos

    def _check_actions(self, actions, stepping) -> np.ndarray:
        try:
            a = np.asarray(actions, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"{_OWNER}.step: actions = {actions!r}: must be numbers, shape "
                f"({self.num_envs}, 4) (num_envs, 4), normalised, in [-1, 1]"
            ) from None
        if a.shape != (self.num_envs, 4):
            raise ValueError(
                f"{_OWNER}.step: actions of shape {a.shape}: must be ({self.num_envs}, 4) "
                f"(num_envs, 4), normalised, in [-1, 1]"
            )
        bad = np.flatnonzero(stepping & ~np.isfinite(a).all(axis=1))
        if bad.size:
            i = int(bad[0])
            raise ValueError(
                f"{_OWNER}.step: actions[{i}] = {a[i].tolist()!r}: must be 4 finite numbers "
                f"(normalised, in [-1, 1])"
            )
        return a.clip(-1.0, 1.0)

    def step(self, actions) -> tuple:
        """Holds ``actions`` (num_envs, 4; each clipped into [-1, 1]) for time_step on every
        vehicle whose episode goes on, starts the next episode of those whose episode
        ended (autoreset_mode), and returns (observations, rewards, terminations,
        truncations, infos)."""
        if not self._is_reset:
            raise RuntimeError(f"{_OWNER}.step: call reset() first")
        n = self.num_envs
        stepping = ~self._autoreset
        a = self._check_actions(actions, stepping)
        pending = np.flatnonzero(self._autoreset).tolist()
        if pending:
            # A vehicle whose episode ended last step is restarted after this period and
            # its action ignored; until then it must stay harmless for the shared
            # integrator (an ended state may be non-finite or tumbling): at rest, hovering.
            a[pending] = self.hover_action
            self.vehicle.set_vehicle_states(
                self._context, pending, [self._rest_state(i) for i in pending]
            )
        commands = self._offset + self._scale * a
        tasks = self._tasks
        for i in np.flatnonzero(stepping).tolist():
            tasks[i].action = a[i]
        self._commands.GetMutableData().get_mutable_value().SetFromVector(commands.reshape(-1))
        self._judging &= stepping
        context = self._root
        time = context.get_time()
        if time > REBASE_TIME:
            self._t0 -= time
            context.SetTime(0.0)
            self.simulator.Initialize()
            time = 0.0
        self._advancing = True
        failed = False
        try:
            self.simulator.AdvanceTo(time + self.time_step)
        except RuntimeError:
            # As the single environment (DrakeGymEnv) does: the episodes in flight are
            # truncated, with info["simulation_error"], and start again.
            failed = True
            self.simulator.Initialize()
        finally:
            self._advancing = False
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        infos: dict[str, Any] = {}
        limit = self.max_episode_time - 0.5 * self.time_step
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        ended: list[int] = []
        for i in np.flatnonzero(stepping).tolist():
            task = tasks[i]
            self._observations[i] = self._observe(i)
            rewards[i] = task.reward(None, None)
            terminated[i] = task.outcome != "flying"
            truncated[i] = not terminated[i] and (failed or task.time > limit)
            info = task.info()
            if failed:
                info["simulation_error"] = True
            if terminated[i] or truncated[i]:
                ended.append(i)
                if same_step:
                    infos = self._add_info(
                        infos,
                        {"final_obs": self._observations[i].copy(), "final_info": info},
                        i,
                    )
                    continue
            infos = self._add_info(infos, info, i)
        restart = ended if same_step else np.flatnonzero(self._autoreset).tolist()
        self._begin(restart, [self._draw(i, None) for i in restart])
        for i in restart:
            infos = self._add_info(infos, tasks[i].info(), i)
        self._autoreset = (terminated | truncated) & (not same_step)
        return self._observations.copy(), rewards, terminated, truncated, infos

    def close_extras(self, **kwargs) -> None:
        """Nothing to release (one process, no files)."""
