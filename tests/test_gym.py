"""quad_drake.gym: the Gymnasium environments over the vehicle's Drake diagram.

Gymnasium's own checker on every id and action level; seeded episodes; the physics from
first principles (hover, a thrust step, a body-rate step); the endings (a trunk, the goal,
the ground, the bounds, the time limit); the argument errors; the vector environments;
the random-actions example's quick mode.
"""

import dataclasses
import importlib
import importlib.util
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import quad_drake.gym  # noqa: E402
from quad_drake.campaign.draw import draw_scenario  # noqa: E402
from quad_drake.disturbances.config import MotorConfig  # noqa: E402
from quad_drake.gym import (  # noqa: E402
    ACTION_LEVELS,
    ENV_IDS,
    BodyRateGains,
    QuadrotorNavigationEnv,
    RewardConfig,
    default_campaign,
    make_vector_env,
)
from quad_drake.gym.observation import fill_observation  # noqa: E402
from quad_drake.planning.random_forest import ForestConfig  # noqa: E402
from quad_drake.planning.world import Tree, World  # noqa: E402
from quad_drake.scenario import bundled_scenario_path, load_scenario  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "gym_random_actions.py"
BACKENDS = ("fused", "modular")


def _scenario(*, start, goal, trees=()):
    """The random_forest map with the given start, goal [m] and trunks, nothing random."""
    base = load_scenario(bundled_scenario_path("random_forest"))
    world = World(bounds=base.world.bounds, trees=list(trees))
    return dataclasses.replace(
        base, world=world, forest=ForestConfig(kind="scenario"), start=start, goal=goal
    )


def _command(env, command):
    """The normalised action of a physical command (quad_drake.gym.actions)."""
    return env.action_scaling.to_action(command)


def _vehicle(env):
    return env.sampler.base.vehicle


def _fly(env, actions):
    """Steps the actions (stopping at an ending); returns observations, rewards, last step."""
    observations, rewards, last = [], [], None
    for a in actions:
        last = env.step(a)
        observations.append(last[0])
        rewards.append(last[1])
        if last[2] or last[3]:
            break
    return np.array(observations), np.array(rewards), last


# ---- Gymnasium's checker ----------------------------------------------------------------


@pytest.mark.parametrize("level", ACTION_LEVELS)
@pytest.mark.parametrize("env_id", list(ENV_IDS))
def test_check_env_passes_without_warnings(env_id, level):
    env = gymnasium.make(env_id, action_level=level)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not caught, [str(w.message) for w in caught]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    # Checking a wrapped environment always says that it is wrapped; nothing else.
    assert all("different from the unwrapped" in str(w.message) for w in caught), [
        str(w.message) for w in caught
    ]
    assert env.action_space.shape == (4,)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert env.observation_space.shape == (15,)
    assert np.all(np.isfinite(env.observation_space.low))


def test_ids_are_registered_on_import_and_again_is_harmless():
    quad_drake.gym.register_envs()
    for env_id, task in ENV_IDS.items():
        assert gymnasium.spec(env_id).kwargs == {"task": task}
    env = gymnasium.make("quad_drake.gym:quad_drake/Forest-v0", render_mode="ansi")
    env.reset(seed=0)
    assert env.render().startswith("t = 0.00 s")
    # DrakeGymEnv writes its render modes into the metadata: the instance's, not the class's.
    assert QuadrotorNavigationEnv.metadata["render_modes"] == ["ansi"]
    assert env.metadata == {"render_modes": ["ansi"], "render_fps": 100.0}


def test_importing_quad_drake_does_not_import_gymnasium():
    code = "import sys, quad_drake; assert 'gymnasium' not in sys.modules, 'imported'"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


def test_without_gymnasium_the_import_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # an import of it fails
    for name in [
        m for m in sys.modules if m == "quad_drake.gym" or m.startswith("quad_drake.gym.")
    ]:
        monkeypatch.delitem(sys.modules, name)
    with pytest.raises(ImportError, match=r"pip install 'quad-drake\[gym\]'"):
        importlib.import_module("quad_drake.gym")


# ---- seeding ------------------------------------------------------------------------


def _trees(env):
    return [(t.x, t.y, t.radius, t.height) for t in env.scenario.world.trees]


def test_a_seed_gives_its_campaign_run_and_another_seed_another():
    env = QuadrotorNavigationEnv("forest")
    first, info = env.reset(seed=7)
    trees, start = _trees(env), list(env.scenario.start)
    other, _ = env.reset(seed=8)
    assert not np.array_equal(first, other) and _trees(env) != trees
    again, again_info = env.reset(seed=7)
    np.testing.assert_array_equal(again, first)
    assert _trees(env) == trees and again_info == info and info["episode_seed"] == 7
    fresh = QuadrotorNavigationEnv("forest")
    np.testing.assert_array_equal(fresh.reset(seed=7)[0], first)
    assert _trees(fresh) == trees
    # The episode is the campaign's run with that seed.
    campaign = default_campaign("forest")
    run = draw_scenario(campaign.config, campaign.scenario, 7).resolved()
    assert (
        list(run.start) == start
        and [(t.x, t.y, t.radius, t.height) for t in run.world.trees] == trees
    )
    assert 10 <= len(trees) <= 20
    np.testing.assert_array_equal(first[:3], start)
    np.testing.assert_array_equal(first[12:15], np.subtract(run.goal, start))


def test_the_same_seed_and_actions_fly_the_same_after_the_simulator_was_reused():
    env = QuadrotorNavigationEnv("waypoint")
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, (40, 4)) + env.hover_action

    def flight():
        env.reset(seed=3)
        return _fly(env, actions)[:2]

    first = flight()
    env.reset(seed=11)
    _fly(env, -np.ones((30, 4)))  # an episode that falls to the ground
    second = flight()
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    # One integrator step per control period, in every episode.
    assert env.simulator.get_integrator().get_num_steps_taken() == len(second[0])


# ---- physics from first principles -----------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("level", ACTION_LEVELS)
def test_the_hover_action_holds_altitude_and_a_thrust_step_accelerates_at_t_minus_mg(
    level, backend
):
    env = QuadrotorNavigationEnv("waypoint", action_level=level, backend=backend)
    v = _vehicle(env)
    m, g = v.mass, v.gravity
    hover = (
        _command(env, [m * g, 0, 0, 0])
        if level == "thrust_rates"
        else _command(env, [math.sqrt(m * g / (4 * v.Kf))] * 4)
    )
    np.testing.assert_allclose(hover, env.hover_action, rtol=0, atol=1e-15)
    start, _ = env.reset(seed=2)
    observations, rewards, _ = _fly(env, [hover] * 100)  # 1 s
    assert len(observations) == 100
    assert np.max(np.abs(observations[:, :12] - start[:12])) < 1e-9
    assert np.max(np.abs(rewards)) < 1e-12  # no progress, no rates, no departure from hover
    thrust = 1.5 * m * g
    step = (
        _command(env, [thrust, 0, 0, 0])
        if level == "thrust_rates"
        else _command(env, [math.sqrt(thrust / (4 * v.Kf))] * 4)
    )
    start, _ = env.reset(seed=2)
    observations, _, _ = _fly(env, [step] * 50)  # 0.5 s
    acceleration, t = (thrust - m * g) / m, 0.5
    z, vz = observations[-1, 2] - start[2], observations[-1, 8]
    assert z == pytest.approx(0.5 * acceleration * t * t, rel=1e-9)
    assert vz == pytest.approx(acceleration * t, rel=1e-9)
    assert np.max(np.abs(observations[:, :2] - start[:2])) < 1e-9  # straight up
    assert np.max(np.abs(observations[:, [3, 4, 5, 6, 7, 9, 10, 11]])) < 1e-9


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_roll_rate_command_is_followed_as_a_first_order_lag(backend):
    env = QuadrotorNavigationEnv("waypoint", backend=backend)
    v = _vehicle(env)
    gain = env.rate_gains.roll
    command = _command(env, [v.mass * v.gravity, 1.0, 0.0, 0.0])  # p = 1 rad/s
    env.reset(seed=2)
    vehicle = env.vehicle_systems
    for t_end in (0.1, 0.3):
        now = env.simulator.get_context().get_time()
        _fly(env, [command] * round((t_end - now) / env.time_step))
        rates = vehicle.kinematics_output_port.Eval(
            vehicle.plant.GetMyContextFromRoot(env.simulator.get_context())
        )[15:18]
        assert rates[0] == pytest.approx(1.0 - math.exp(-gain * t_end), abs=1e-3)
        assert np.max(np.abs(rates[1:])) < 1e-3
    # Settled: 6 time constants.
    assert rates[0] == pytest.approx(1.0, abs=5e-3)


def test_the_backends_agree_to_the_bit_with_a_motor_lag_and_the_lag_starts_at_hover():
    campaign = default_campaign("waypoint")
    lagged = dataclasses.replace(
        campaign, scenario=dataclasses.replace(campaign.scenario, motor=MotorConfig(0.1196))
    )
    actions = np.random.default_rng(1).uniform(-0.05, 0.05, (60, 4))
    for level in ACTION_LEVELS:
        flights = []
        for backend in BACKENDS:
            env = QuadrotorNavigationEnv(campaign=lagged, action_level=level, backend=backend)
            start, _ = env.reset(seed=4)
            hover, _, _ = _fly(env, [env.hover_action] * 20)
            assert np.max(np.abs(hover[:, :12] - start[:12])) < 1e-9
            env.reset(seed=4)
            flights.append(_fly(env, env.hover_action + actions)[0])
        np.testing.assert_array_equal(flights[0], flights[1])


def test_a_rotor_speed_step_acts_through_the_motor_lag():
    """omega(t) = omega_c + (omega_h - omega_c) e^(-t/tau): the thrust, so the climb rate,
    builds up with the lag; z_dot(t) = a_c t - a_c tau (1 - e^(-t/tau)) to first order."""
    campaign = default_campaign("waypoint")
    tau = 0.1196
    lagged = dataclasses.replace(
        campaign, scenario=dataclasses.replace(campaign.scenario, motor=MotorConfig(tau))
    )
    env = QuadrotorNavigationEnv(campaign=lagged, action_level="rotor_speeds")
    v = _vehicle(env)
    hover = v.hover_rotor_speed()
    env.reset(seed=0)
    observations, _, _ = _fly(env, [_command(env, [hover * 1.01] * 4)] * 30)  # 0.3 s
    t = 0.3
    # Small step: thrust ~ m g (1 + 2 delta (1 - e^(-t/tau))), delta = 0.01.
    climb = 2 * 0.01 * v.gravity * (t - tau * (1 - math.exp(-t / tau)))
    assert observations[-1, 8] == pytest.approx(climb, rel=0.02)
    no_lag = 2 * 0.01 * v.gravity * t
    assert observations[-1, 8] < 0.7 * no_lag  # 0.63 of it


# ---- endings and reward -------------------------------------------------------------


def test_a_flight_into_a_trunk_ends_with_the_crash_flag():
    tree = Tree(x=5.0, y=3.0, radius=0.3, height=10.0)
    scenario = _scenario(start=[3.0, 3.0, 2.0], goal=[13.0, 3.0, 2.0], trees=[tree])
    env = QuadrotorNavigationEnv(campaign=scenario)
    obs, info = env.reset(seed=0)
    radius = _vehicle(env).vehicle_radius
    assert info["clearance"] == pytest.approx(2.0 - tree.radius - radius)
    v = _vehicle(env)
    m, g = v.mass, v.gravity
    tilt = _command(env, [m * g, 0.0, 1.0, 0.0])  # pitch nose-down at 1 rad/s: toward +x
    for k in range(400):
        level = _command(env, [m * g / math.cos(obs[4]), 0.0, 0.0, 0.0])
        before = obs
        obs, reward, terminated, truncated, info = env.step(tilt if k < 10 else level)
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["outcome"] == "crash" and info["is_crash"] and not info["is_success"]
    assert info["crash_reason"] == "obstacle"
    assert -0.1 < info["clearance"] < 0.0
    # The swept clearance of the last step (one integrator step), as World computes it.
    swept = env.scenario.world.segment_clearance(before[:3], obs[:3]) - radius
    assert info["clearance"] == pytest.approx(swept, abs=1e-12)
    assert env.scenario.world.point_clearance(before[:3]) - radius > 0.0
    distance = math.hypot(obs[0] - tree.x, obs[1] - tree.y) - tree.radius
    assert distance == pytest.approx(radius, abs=0.05)
    assert reward < -env.reward_config.crash + 0.1


def test_reaching_the_goal_ends_with_success_and_the_reward_counts_the_progress():
    scenario = _scenario(start=[3.0, 3.0, 2.0], goal=[3.0, 3.0, 3.0])
    env = QuadrotorNavigationEnv(campaign=scenario, goal_radius=0.5)
    obs, info = env.reset(seed=0)
    assert info["distance_to_goal"] == pytest.approx(1.0)
    v = _vehicle(env)
    climb = _command(env, [1.2 * v.mass * v.gravity, 0, 0, 0])
    departure = float(np.sum((climb - env.hover_action) ** 2))
    observations, rewards, (_, _, terminated, truncated, info) = _fly(env, [climb] * 200)
    assert terminated and not truncated
    assert info["outcome"] == "success" and info["is_success"] and info["crash_reason"] is None
    assert info["distance_to_goal"] <= 0.5 < 1.0 - (observations[-2, 2] - 2.0)
    w = env.reward_config
    progress = 1.0 - info["distance_to_goal"]
    penalty = w.action * departure * env.time_step * len(rewards)
    assert np.sum(rewards) == pytest.approx(w.progress * progress - penalty + w.success)


@pytest.mark.parametrize(
    "thrust_factor, reason",
    [(0.0, "ground"), (1.6, "out_of_bounds")],
)
def test_the_ground_and_the_bounds_end_with_a_crash(thrust_factor, reason):
    scenario = _scenario(start=[3.0, 3.0, 2.0], goal=[13.0, 9.0, 2.0])
    env = QuadrotorNavigationEnv(campaign=scenario)
    env.reset(seed=0)
    v = _vehicle(env)
    action = _command(env, [thrust_factor * v.mass * v.gravity, 0, 0, 0])
    observations, _, (_, _, terminated, _, info) = _fly(env, [action] * 500)
    assert terminated and info["crash_reason"] == reason
    assert observations[-1, 2] < 0.0 if reason == "ground" else observations[-1, 2] > 6.0


def test_the_time_limit_truncates():
    env = QuadrotorNavigationEnv("waypoint", max_episode_time=0.05)
    env.reset(seed=0)
    _, _, (_, _, terminated, truncated, info) = _fly(env, [env.hover_action] * 10)
    assert truncated and not terminated and info["time"] == pytest.approx(0.05)


def test_actions_are_clipped_and_non_finite_ones_refused():
    env = QuadrotorNavigationEnv("waypoint")
    env.reset(seed=0)
    a = env.step(np.full(4, 5.0))[0]
    env.reset(seed=0)
    np.testing.assert_array_equal(env.step(np.ones(4))[0], a)
    with pytest.raises(ValueError, match=r"action = .*nan.*4 finite numbers"):
        env.step([0.0, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"action = \[0\.0, 0\.0\]"):
        env.step([0.0, 0.0])
    with pytest.raises(ValueError, match=r"action = \['a', 'b', 'c', 'd'\]"):
        env.step(["a", "b", "c", "d"])
    env.reset(seed=0)  # huge but finite: clipped like any other
    np.testing.assert_array_equal(env.step([1e308, 1e308, 1.0, 1.0])[0], a)
    with pytest.raises(ValueError, match=r"max_body_rates = \(True, True, True\)"):
        QuadrotorNavigationEnv("waypoint", max_body_rates=(True, True, True))


def test_a_simulator_failure_truncates_every_flight_in_the_batch(monkeypatch):
    """As DrakeGymEnv does for one: the episodes in flight end truncated, with
    info["simulation_error"], and the next step starts them again."""
    from quad_drake.gym import BatchedNavigationVectorEnv

    envs = BatchedNavigationVectorEnv("waypoint", 2)
    envs.reset(seed=1)
    hover = np.tile(envs.hover_action, (2, 1))
    envs.step(hover)

    class Failing:  # the Simulator, whose next step fails
        def __init__(self, simulator):
            self.simulator = simulator

        def AdvanceTo(self, t):
            raise RuntimeError("integrator failed")

        def __getattr__(self, name):
            return getattr(self.simulator, name)

    with monkeypatch.context() as m:
        m.setattr(envs, "simulator", Failing(envs.simulator))
        _, _, terminated, truncated, info = envs.step(hover)
    assert truncated.all() and not terminated.any()
    assert info["simulation_error"].all()
    observations, _, terminated, truncated, _ = envs.step(hover)  # the restarts
    assert not (terminated.any() or truncated.any()) and np.isfinite(observations).all()


# ---- observation ----------------------------------------------------------------------


def test_the_observation_wraps_the_angles_and_the_rays_read_the_trunks():
    x = np.zeros(12)
    x[3], x[5], x[2] = 4.0, -7.0, 1.0
    low, high = np.full(15, -50.0), np.full(15, 50.0)
    out = np.empty(15)
    fill_observation(x, np.array([1.0, 2.0, 3.0]), True, low, high, out)
    assert out[3] == pytest.approx(4.0 - 2 * math.pi) and out[5] == pytest.approx(
        -7.0 + 2 * math.pi
    )
    np.testing.assert_allclose(out[12:], [1.0, 2.0, 2.0])
    tree = Tree(x=5.0, y=3.0, radius=0.3, height=10.0)
    scenario = _scenario(start=[3.0, 3.0, 2.0], goal=[13.0, 9.0, 2.0], trees=[tree])
    env = QuadrotorNavigationEnv(campaign=scenario, range_rays=4, max_range=5.0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.shape == (19,) and env.observation_names[-1] == "range_3"
    # Ahead (+x) the trunk's surface at 1.7 m; left, behind and right nothing within 5 m.
    np.testing.assert_allclose(obs[15:], [1.7, 5.0, 5.0, 5.0])
    bare = QuadrotorNavigationEnv("waypoint", goal_in_observation=False)
    assert bare.observation_space.shape == (12,) and bare.reset(seed=0)[0].shape == (12,)


# ---- arguments ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"task": "maze"}, r"task = 'maze': valid values are waypoint, forest"),
        ({"action_level": "torques"}, r"action_level = 'torques'"),
        ({"backend": "batched"}, r"backend = 'batched'"),
        ({"time_step": 0.0}, r"time_step = 0\.0: must be > 0"),
        ({"time_step": 0.5}, r"time_step = 0\.5: must be <= 0\.1 s"),
        ({"time_step": "0.01"}, r"time_step = '0\.01': must be a finite number"),
        ({"max_episode_time": 0.001}, r"max_episode_time = 0\.001: must be at least one"),
        ({"goal_radius": -1.0}, r"goal_radius = -1\.0: must be > 0"),
        ({"max_range": math.inf}, r"max_range = inf: must be a finite number"),
        ({"range_rays": -1}, r"range_rays = -1: must be an integer"),
        ({"goal_in_observation": 1}, r"goal_in_observation = 1: must be True or False"),
        ({"max_body_rates": (1.0, 2.0)}, r"max_body_rates = \(1\.0, 2\.0\): must be 3"),
        ({"reward": RewardConfig(progress=math.nan)}, r"reward\.progress = nan"),
        ({"reward": {"progress": 1.0}}, r"reward = \{'progress': 1\.0\}: must be a RewardConfig"),
        ({"rate_gains": BodyRateGains(roll=-2.0)}, r"rate_gains\.roll = -2\.0: must be a finite"),
        ({"rate_gains": BodyRateGains(roll=500.0)}, r"rate_gains = .*500.*K h = 5 > 1"),
        ({"campaign": 42}, r"campaign = 42: must be None, a campaign file's path"),
        ({"campaign": "/no/such/campaign.yaml"}, r"campaign = '/no/such/campaign.yaml': no such"),
        ({"render_mode": "human"}, r"render_mode = 'human': valid modes are None, ansi"),
    ],
)
def test_bad_arguments_name_the_argument_and_the_value(kwargs, message):
    with pytest.raises(ValueError, match=message):
        QuadrotorNavigationEnv(**kwargs)


def test_bad_campaigns_and_resets_name_the_field():
    windy = _scenario(start=[3.0, 3.0, 2.0], goal=[13.0, 9.0, 2.0])
    windy.wind.mean_velocity = [2.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"wind is set"):
        QuadrotorNavigationEnv(campaign=windy)
    close = _scenario(start=[3.0, 3.0, 2.0], goal=[3.0, 3.0, 2.2])
    env = QuadrotorNavigationEnv(campaign=close)
    with pytest.raises(ValueError, match=r"0\.2 m apart, within goal_radius = 0\.5"):
        env.reset(seed=0)
    env = QuadrotorNavigationEnv("waypoint")
    with pytest.raises(ValueError, match=r"seed = -3: must be an integer >= 0"):
        env.reset(seed=-3)
    with pytest.raises(ValueError, match=r"options = \{'x': 1\}"):
        env.reset(options={"x": 1})
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        QuadrotorNavigationEnv("waypoint").step(np.zeros(4))


# ---- vector environments ---------------------------------------------------------------


def test_vector_environments_step_many_seeded_copies():
    envs = gymnasium.make_vec("quad_drake/Forest-v0", num_envs=2, vectorization_mode="sync")
    obs, infos = envs.reset(seed=5)
    assert obs.shape == (2, 15) and list(infos["episode_seed"]) == [5, 6]
    single = QuadrotorNavigationEnv("forest")
    np.testing.assert_array_equal(obs[1], single.reset(seed=6)[0])
    envs.action_space.seed(0)
    for _ in range(150):  # random actions: episodes end and restart on their own
        obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
        assert obs.shape == (2, 15) and np.all(np.isfinite(rewards))
    envs.close()
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda: QuadrotorNavigationEnv("waypoint", action_level="rotor_speeds")] * 2
    )
    assert sync.reset(seed=0)[0].shape == (2, 15)
    assert sync.step(np.zeros((2, 4)))[0].shape == (2, 15)
    sync.close()
    helper = make_vector_env("quad_drake/Waypoint-v0", 3)
    assert helper.num_envs == 3
    helper.close()
    with pytest.raises(ValueError, match=r"num_envs = 0: must be an integer >= 1"):
        make_vector_env("quad_drake/Waypoint-v0", 0)
    with pytest.raises(ValueError, match=r"env_id = 'CartPole-v1'"):
        make_vector_env("CartPole-v1", 2)


# ---- the example ------------------------------------------------------------------------


def test_the_random_actions_example_quick_mode_says_it_is_quick(capsys):
    spec = importlib.util.spec_from_file_location("example_gym_random_actions", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--quick"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("quick smoke test: ")
    rows = [line for line in lines if line.startswith("| ") and "---" not in line]
    assert len(rows) == 1 + len(ACTION_LEVELS)
    for row in rows[1:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[0] in ACTION_LEVELS and int(cells[1]) == module.QUICK_STEPS


# ---- the batched vector environment ----------------------------------------------------


ENV_IDS_BY_TASK = {task: env_id for env_id, task in ENV_IDS.items()}


def _compare_infos(batched, sync, k):
    assert batched.keys() == sync.keys(), k
    for key, theirs in sync.items():
        mine = batched[key]
        if key in ("final_obs", "final_info"):
            continue
        if theirs.dtype.kind == "f":
            np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-9, err_msg=f"{k} {key}")
        else:
            assert list(mine) == list(theirs), (k, key, mine, theirs)


@pytest.mark.parametrize(
    "task, level, mode",
    [
        ("forest", "thrust_rates", "next_step"),
        ("waypoint", "rotor_speeds", "same_step"),
    ],
)
def test_the_batched_vector_env_agrees_with_sync_vector_env_through_autoresets(task, level, mode):
    from quad_drake.gym import BatchedNavigationVectorEnv

    modes = {
        "next_step": gymnasium.vector.AutoresetMode.NEXT_STEP,
        "same_step": gymnasium.vector.AutoresetMode.SAME_STEP,
    }
    n = 3
    batched = gymnasium.make_vec(
        ENV_IDS_BY_TASK[task],
        num_envs=n,
        vectorization_mode="vector_entry_point",
        action_level=level,
        autoreset_mode=mode,
    )
    assert isinstance(batched, BatchedNavigationVectorEnv)
    assert batched.metadata["autoreset_mode"] == modes[mode]
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda: QuadrotorNavigationEnv(task, action_level=level)] * n,
        autoreset_mode=modes[mode],
    )
    obs_b, info_b = batched.reset(seed=11)
    obs_s, info_s = sync.reset(seed=11)
    np.testing.assert_array_equal(obs_b, obs_s)
    _compare_infos(info_b, info_s, "reset")
    assert list(info_b["episode_seed"]) == [11, 12, 13]
    rng = np.random.default_rng(2)
    worst, worst_first, worst_reward, endings, restarted = 0.0, 0.0, 0.0, 0, np.zeros(n, bool)
    for k in range(200):
        actions = rng.uniform(-1.0, 1.0, (n, 4))
        b = batched.step(actions)
        s = sync.step(actions)
        np.testing.assert_array_equal(b[2], s[2], err_msg=f"terminated, step {k}")
        np.testing.assert_array_equal(b[3], s[3], err_msg=f"truncated, step {k}")
        difference = np.max(np.abs(b[0] - s[0]), axis=1)
        worst = max(worst, float(difference.max()))
        # Until a vehicle's first new episode its clock is the single environment's: bitwise.
        worst_first = max(worst_first, float(difference[~restarted].max(initial=0.0)))
        worst_reward = max(worst_reward, float(np.max(np.abs(b[1] - s[1]))))
        _compare_infos(b[4], s[4], k)
        if mode == "same_step":
            for i in np.flatnonzero(b[2] | b[3]):
                np.testing.assert_allclose(
                    b[4]["final_obs"][i], s[4]["final_obs"][i], rtol=0, atol=1e-9
                )
        endings += int(np.count_nonzero(b[2] | b[3]))
        restarted |= b[2] | b[3]
        assert b[0].dtype == np.float64 and b[1].dtype == np.float64
        assert b[2].dtype == np.bool_ and b[3].dtype == np.bool_
        assert batched.observation_space.contains(b[0])
    assert endings >= 2 and restarted.any()
    assert worst_first == 0.0
    assert worst < 1e-9 and worst_reward < 1e-10
    assert list(batched.episode_seeds) == [e.unwrapped.episode_seed for e in sync.envs]
    batched.close()
    sync.close()


def test_the_batched_vector_env_has_the_batched_spaces_and_shapes():
    envs = gymnasium.make_vec("quad_drake/Waypoint-v0", num_envs=4, range_rays=2)
    from quad_drake.gym import BatchedNavigationVectorEnv

    assert isinstance(envs, BatchedNavigationVectorEnv)  # the ids' vector entry point
    single = QuadrotorNavigationEnv("waypoint", range_rays=2)
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space.shape == (4, 17) and envs.action_space.shape == (4, 4)
    assert envs.observation_space.dtype == np.float64
    np.testing.assert_array_equal(envs.action_space.low, -np.ones((4, 4)))
    obs, infos = envs.reset(seed=[5, None, 7, 8])
    assert obs.shape == (4, 17) and obs.dtype == np.float64
    assert envs.observation_space.contains(obs)
    assert infos["episode_seed"][0] == 5 and infos["episode_seed"][2] == 7
    assert infos["_episode_seed"].all()
    envs.action_space.seed(1)
    obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
    assert obs.shape == (4, 17) and rewards.shape == (4,) and terminated.shape == (4,)
    assert truncated.dtype == np.bool_ and envs.observation_space.contains(obs)
    # A vehicle's own state is written alone: the others are left as they were.
    vehicle = envs.vehicle
    before = vehicle.vehicle_state(envs._context, 1)
    vehicle.set_vehicle_state(envs._context, 0, np.zeros(12))
    np.testing.assert_array_equal(vehicle.vehicle_state(envs._context, 1), before)
    np.testing.assert_array_equal(vehicle.vehicle_state(envs._context, 0), np.zeros(12))
    helper = make_vector_env("quad_drake/Forest-v0", 2)
    assert isinstance(helper, BatchedNavigationVectorEnv) and helper.num_envs == 2
    assert make_vector_env("quad_drake/Forest-v0", 2, vectorization_mode="sync").num_envs == 2


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"num_envs": 0}, r"num_envs = 0: must be an integer in 1\.\."),
        ({"num_envs": 2.0}, r"num_envs = 2\.0: must be an integer"),
        ({"autoreset_mode": "disabled"}, r"autoreset_mode = 'disabled': valid modes are"),
        ({"backend": "modular"}, r"backend = 'modular': the batched vehicle is the fused"),
        ({"render_mode": "ansi"}, r"render_mode = 'ansi': only None"),
        ({"time_step": 0.5}, r"time_step = 0\.5: must be <= 0\.1 s"),
        ({"task": "maze"}, r"task = 'maze'"),
    ],
)
def test_the_batched_vector_env_names_bad_arguments(kwargs, message):
    from quad_drake.gym import BatchedNavigationVectorEnv

    kwargs = {"task": "waypoint", "num_envs": 2, **kwargs}
    with pytest.raises(ValueError, match=message):
        BatchedNavigationVectorEnv(**kwargs)


def test_the_batched_vector_env_names_bad_calls_and_campaigns():
    from pydrake.systems.analysis import SimulatorConfig

    from quad_drake.gym import BatchedNavigationVectorEnv

    envs = BatchedNavigationVectorEnv("waypoint", 2)
    with pytest.raises(RuntimeError, match=r"call reset\(\) first"):
        envs.step(np.zeros((2, 4)))
    with pytest.raises(ValueError, match=r"seed = \[1\]: must be None, an integer"):
        envs.reset(seed=[1])
    with pytest.raises(ValueError, match=r"seed = -1: the seeds must be integers >= 0"):
        envs.reset(seed=-1)
    with pytest.raises(ValueError, match=r"options = \{'x': 1\}"):
        envs.reset(options={"x": 1})
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions of shape \(4,\): must be \(2, 4\)"):
        envs.step(np.zeros(4))
    with pytest.raises(ValueError, match=r"actions\[1\] = \[0\.0, nan, 0\.0, 0\.0\]"):
        envs.step([[0.0] * 4, [0.0, np.nan, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"use_error_control = True"):
        BatchedNavigationVectorEnv(
            "waypoint",
            2,
            simulator_config=SimulatorConfig(
                integration_scheme="runge_kutta3", max_step_size=0.01, use_error_control=True
            ),
        )
    with pytest.raises(ValueError, match=r"vehicle index = 2: must be an integer in 0\.\.1"):
        envs.vehicle.set_vehicle_state(envs._context, 2, np.zeros(12))


def test_the_random_actions_example_steps_the_vector_environments(capsys):
    spec = importlib.util.spec_from_file_location("example_gym_random_actions", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--quick", "--vector", "2", "--sync", "2", "--level", "rotor_speeds"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("quick smoke test: ")
    rows = [line for line in lines if line.startswith("| ") and "---" not in line]
    assert [r.split("|")[1].strip() for r in rows[1:]] == ["batched", "SyncVectorEnv"]
    for row in rows[1:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == "rotor_speeds" and int(cells[4]) == module.QUICK_STEPS


def test_an_ended_vehicle_waits_harmlessly_for_its_restart():
    """In next_step mode an ended vehicle's action is ignored: even a NaN one under an
    implicit scheme (whose Newton solve spans every vehicle) leaves the others' flights
    and its own restart exactly as with the hover action."""
    from pydrake.systems.analysis import SimulatorConfig

    from quad_drake.gym import BatchedNavigationVectorEnv

    def fly(pending_action):
        envs = BatchedNavigationVectorEnv(
            "waypoint",
            2,
            simulator_config=SimulatorConfig(
                integration_scheme="implicit_euler", max_step_size=0.01, use_error_control=False
            ),
        )
        envs.reset(seed=5)
        hover = envs.hover_action
        fall = hover.copy()
        fall[0] = -1.0  # no thrust: vehicle 0 falls to the ground
        for _ in range(400):
            _, _, terminated, _, info = envs.step(np.array([fall, hover]))
            if terminated[0]:
                break
        assert terminated[0] and info["crash_reason"][0] == "ground"
        actions = np.array([pending_action, hover])
        observations, _, terminated, truncated, _ = envs.step(actions)
        assert not terminated.any() and not truncated.any()
        return observations

    with_nan = fly(np.full(4, np.nan))
    with_hover = fly(np.array([0.23, 0.0, 0.0, 0.0]))
    assert np.isfinite(with_nan).all()
    np.testing.assert_array_equal(with_nan, with_hover)


@pytest.mark.parametrize("system", ["FusedVehicle", "BatchedVehicle"])
@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(level="thrust"), r"level = 'thrust': valid levels"),
        (dict(model="euler"), r"model = 'euler': valid models"),
        (dict(motor_time_constant=True), r"motor_time_constant = True: must be a finite"),
        (dict(motor_time_constant="0.1"), r"motor_time_constant = '0.1': must be a finite"),
        (dict(motor_time_constant=-0.1), r"motor_time_constant = -0.1: must be a finite"),
    ],
)
def test_both_vehicle_systems_check_their_configuration_alike(system, kwargs, message):
    import quad_drake.gym as qg

    args = {"level": "thrust_rates", **kwargs}
    with pytest.raises(ValueError, match=rf"^{system} {message}"):
        if system == "BatchedVehicle":
            qg.BatchedVehicle(2, **args)
        else:
            qg.FusedVehicle(**args)
