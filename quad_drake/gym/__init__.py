"""Gymnasium environments over the quadrotor's Drake diagram (docs/guide/gym.md).

Importing this package needs Gymnasium, the optional ``gym`` extra
(``pip install 'quad-drake[gym]'``), and registers the ids ``quad_drake/Waypoint-v0``
and ``quad_drake/Forest-v0`` (quad_drake.gym.registration)::

    import gymnasium
    import quad_drake.gym  # noqa: F401 (registers the ids)

    env = gymnasium.make("quad_drake/Forest-v0", action_level="thrust_rates")
    observation, info = env.reset(seed=3)

The environment (QuadrotorNavigationEnv, a pydrake.gym.DrakeGymEnv) steps Drake's
Simulator over a diagram of the vehicle: a normalised action is scaled to a collective
thrust and body rates (then a body-rate loop and the project's rotor mixer) or to rotor
speeds, which drive the project's plant (through its motor lag when the scenario has
one). Episodes are runs of a campaign (quad_drake.campaign): ``reset(seed=s)`` draws the
start, the goal and the forest of seed s.

The modules, one job each:

* ``actions``: the action levels and their scaling to physical units;
* ``laws``: the body-rate loop and the fused vehicle's equations;
* ``rate_controller``: BodyRateController, the body-rate loop as a Drake system;
* ``vehicle_model``: the configuration FusedVehicle and BatchedVehicle share;
* ``fused_vehicle``: FusedVehicle, loop, mixer, motor lag and plant in one system;
* ``batched_vehicle``: BatchedVehicle, N fused vehicles stacked in one system, one kernel;
* ``vehicle``: the vehicle wired into a diagram, fused or modular;
* ``observation``: the observation vector and its space;
* ``task``: reward, termination and info of goal navigation;
* ``episodes``: episodes drawn from a campaign;
* ``diagram``: the whole diagram and its Simulator;
* ``env``: QuadrotorNavigationEnv;
* ``batched_vector``: BatchedNavigationVectorEnv, N episodes on one BatchedVehicle and one
  Simulator (a gymnasium.vector.VectorEnv);
* ``registration``: the Gymnasium ids (with BatchedNavigationVectorEnv as their
  ``vector_entry_point``);
* ``vector``: make_vector_env, the vector environments of every vectorization mode.

``gymnasium.make_vec("quad_drake/Forest-v0", num_envs=64)`` (vectorization_mode
"vector_entry_point", the default for these ids) makes a BatchedNavigationVectorEnv: one
Simulator integrates the 64 vehicles with one compiled derivative, and each vehicle is
judged, rewarded, observed and restarted with the single environment's functions;
"sync" and "async" make Gymnasium's SyncVectorEnv and AsyncVectorEnv over
QuadrotorNavigationEnv.
"""

try:
    import gymnasium  # noqa: F401
except ImportError as error:
    raise ImportError(
        "quad_drake.gym needs Gymnasium, an optional dependency of quad-drake: "
        "pip install 'quad-drake[gym]'"
    ) from error

from quad_drake.gym.registration import ENV_IDS, register_envs
from quad_drake.lazy import lazy_exports

__all__ = [
    "ENV_IDS",
    "register_envs",
    "QuadrotorNavigationEnv",
    "ACTION_LEVELS",
    "ActionScaling",
    "action_scaling",
    "BodyRateGains",
    "BodyRateController",
    "FusedVehicle",
    "BatchedVehicle",
    "BatchedNavigationVectorEnv",
    "RewardConfig",
    "TASKS",
    "EpisodeSampler",
    "default_campaign",
    "campaign_of",
    "make_vector_env",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "registration": ("ENV_IDS", "register_envs"),
        "env": ("QuadrotorNavigationEnv",),
        "actions": ("ACTION_LEVELS", "ActionScaling", "action_scaling"),
        "rate_controller": ("BodyRateGains", "BodyRateController"),
        "fused_vehicle": ("FusedVehicle",),
        "batched_vehicle": ("BatchedVehicle",),
        "batched_vector": ("BatchedNavigationVectorEnv",),
        "task": ("RewardConfig",),
        "episodes": ("TASKS", "EpisodeSampler", "default_campaign", "campaign_of"),
        "vector": ("make_vector_env",),
    },
)

register_envs()
