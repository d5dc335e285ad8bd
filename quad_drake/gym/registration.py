"""The environments' Gymnasium ids, registered when quad_drake.gym is imported.

==========================  ==================================================
id                          environment
==========================  ==================================================
``quad_drake/Waypoint-v0``  QuadrotorNavigationEnv(task="waypoint"): reach a goal
``quad_drake/Forest-v0``    QuadrotorNavigationEnv(task="forest"): the same
                            through a random forest
==========================  ==================================================

Both take QuadrotorNavigationEnv's keyword arguments through ``gymnasium.make``, e.g.
``gymnasium.make("quad_drake/Forest-v0", action_level="rotor_speeds")``. Registration
happens on ``import quad_drake.gym`` (or ``gymnasium.make("quad_drake.gym:quad_drake/
Waypoint-v0")``, which imports it first); ``import quad_drake`` alone does not need
Gymnasium. The environments limit their own episodes in simulated time
(``max_episode_time``), so no TimeLimit wrapper is added.

Each id also has a ``vector_entry_point``, BatchedNavigationVectorEnv
(quad_drake.gym.batched_vector: the N vehicles in one batched system and one Simulator):
``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` makes it,
and so does ``make_vec`` without a ``vectorization_mode``; "sync" and "async" make
Gymnasium's SyncVectorEnv and AsyncVectorEnv over the single environments.
"""

from __future__ import annotations

import gymnasium

__all__ = ["ENV_IDS", "register_envs"]

_ENTRY_POINT = "quad_drake.gym.env:QuadrotorNavigationEnv"
_VECTOR_ENTRY_POINT = "quad_drake.gym.batched_vector:BatchedNavigationVectorEnv"
#: id -> the task it flies.
ENV_IDS = {"quad_drake/Waypoint-v0": "waypoint", "quad_drake/Forest-v0": "forest"}


def register_envs() -> None:
    """Registers ENV_IDS with Gymnasium (again: nothing)."""
    for env_id, task in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=_ENTRY_POINT,
            vector_entry_point=_VECTOR_ENTRY_POINT,
            kwargs={"task": task},
        )
