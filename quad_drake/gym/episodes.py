"""Episodes drawn from a campaign: a seed gives the start, the goal and the forest.

An episode is a run of a Monte Carlo campaign (quad_drake.campaign): its scenario is
``draw_scenario(config, base, seed).resolved()``, so every variation of the campaign
(start, goal, forest.tree_count, vehicle fields, ...) is drawn from its distribution with
the campaign's own streams, every seed field (forest.seed, ...) is derived from the seed,
and the random forest is generated around the drawn start and goal
(quad_drake.planning.random_forest), which it keeps free. The same seed gives the same
episode, and the campaign row with that seed flew the same scenario.

The default campaigns of the two tasks (``default_campaign``) start from the bundled
``random_forest`` scenario (a 16 x 12 x 6 m map):

* "waypoint": no obstacles; start uniform in [1.5, 4.5] x [1.5, 4.5] x [1, 3] m, goal
  uniform in [11.5, 14.5] x [7.5, 10.5] x [1, 4] m (7.6 to 14.9 m apart).
* "forest": the same start and goal, and a random forest of 10 to 20 trunks (uniform
  integer), radius 0.2-0.4 m, taller than the map, at least 1 m apart and clear of the
  start and goal by the planner's inflation plus the endpoint clearance (1.58 m for OS4).
  Whether a way through exists is not checked (as for the campaigns).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from quad_drake.campaign.config import (
    Campaign,
    CampaignConfig,
    UniformDistribution,
    Variation,
    load_campaign,
)
from quad_drake.campaign.draw import draw_scenario
from quad_drake.config import ConfigError
from quad_drake.planning.random_forest import ForestConfig
from quad_drake.scenario import (
    ResolvedScenario,
    Scenario,
    bundled_scenario_path,
    load_scenario,
)

__all__ = ["TASKS", "EpisodeSampler", "default_campaign", "campaign_of", "check_supported"]

#: The navigation tasks (QuadrotorNavigationEnv's ``task``).
TASKS = ("waypoint", "forest")

_START = UniformDistribution(low=np.array([1.5, 1.5, 1.0]), high=np.array([4.5, 4.5, 3.0]))
_GOAL = UniformDistribution(low=np.array([11.5, 7.5, 1.0]), high=np.array([14.5, 10.5, 4.0]))
_TREES = UniformDistribution(low=np.array(10), high=np.array(20))


def default_campaign(task: str) -> Campaign:
    """The campaign the episodes of ``task`` (TASKS) are drawn from (module docstring)."""
    if task not in TASKS:
        raise ValueError(
            f"QuadrotorNavigationEnv.task = {task!r}: valid tasks are {', '.join(TASKS)}"
        )
    path = bundled_scenario_path("random_forest")
    base = load_scenario(path)
    variations = [Variation(field="start", uniform=_START), Variation(field="goal", uniform=_GOAL)]
    if task == "waypoint":
        base.forest = ForestConfig(kind="scenario")
    else:
        variations.append(Variation(field="forest.tree_count", uniform=_TREES))
    config = CampaignConfig(scenario="random_forest", variations=variations).validate()
    config.check_against(base)
    return Campaign(config=config, scenario=base, scenario_path=path)


def campaign_of(scenario) -> Campaign:
    """A campaign without variations over ``scenario`` (a Scenario): every episode flies it,
    with its seed fields (e.g. a random forest's forest.seed) derived from the episode's
    seed. Raises ValueError naming the first invalid field."""
    try:
        scenario.validate()
    except ConfigError as e:
        raise ValueError(f"QuadrotorNavigationEnv.campaign: {e}") from None
    config = CampaignConfig(scenario="scenario").validate()
    return Campaign(config=config, scenario=scenario)


def check_supported(scenario, *, where: str = "the campaign's scenario") -> None:
    """ValueError naming the first block of ``scenario`` the environments do not simulate.

    The environments fly the plant (any plant_model, vehicle, model_error, aero, motor lag,
    constant disturbance) and observe its true state; wind, push, sensor noise, the IMU,
    the mocap and the estimator are not part of their diagram.
    """
    unsupported = (
        ("wind", scenario.wind.is_active or scenario.wind.blows),
        ("push", scenario.push.is_active),
        ("sensor_noise", scenario.sensor_noise.is_active),
        ("imu.enabled", scenario.imu.enabled),
        ("mocap.enabled", scenario.mocap.enabled),
        ("estimator.enabled", scenario.estimator.enabled),
    )
    for name, present in unsupported:
        if present:
            raise ValueError(
                f"{where}: {name} is set, but quad_drake.gym's environments fly the plant "
                f"alone and observe its true state (no wind, push, sensor noise, IMU, mocap "
                f"or estimator): remove it from the scenario or the campaign's variations"
            )


class EpisodeSampler:
    """Draws episode scenarios from a campaign (module docstring).

    campaign: a loaded Campaign, the path of a campaign file (quad_drake.campaign.config;
    its ``scenario`` names the base scenario), or a Scenario (campaign_of: no variations).
    """

    def __init__(self, campaign: Campaign | Scenario | str | os.PathLike):
        if isinstance(campaign, Scenario):
            campaign = campaign_of(campaign)
        elif isinstance(campaign, (str, os.PathLike)):
            path = Path(campaign)
            if not path.is_file():
                raise ValueError(
                    f"QuadrotorNavigationEnv.campaign = {str(campaign)!r}: no such campaign file"
                )
            campaign = load_campaign(path)
        if not isinstance(campaign, Campaign):
            raise ValueError(
                f"QuadrotorNavigationEnv.campaign = {campaign!r}: must be None, a campaign "
                f"file's path, a quad_drake.campaign.Campaign or a quad_drake.scenario.Scenario"
            )
        self.campaign = campaign
        check_supported(campaign.scenario)

    @property
    def base(self):
        """The campaign's base scenario (not resolved)."""
        return self.campaign.scenario

    def draw(self, seed: int) -> ResolvedScenario:
        """The resolved scenario of the episode with ``seed`` (an integer >= 0)."""
        scenario = draw_scenario(self.campaign.config, self.base, int(seed))
        try:
            resolved = scenario.resolved()
            check_supported(resolved, where=f"episode seed {seed}")
        except ConfigError as e:
            raise ValueError(f"episode seed {seed}: {e}") from None
        return resolved
