"""The run's file: a tree of dataclasses loaded from YAML (Drake yaml_load_typed).

A scenario YAML has these top-level keys (all optional; missing ones keep the
defaults below)::

    world:      {bounds: {min, max}, trees: [{x, y, radius, height}], boxes: [{center, size}]}
    start:      [x, y, z]       # m
    goal:       [x, y, z]       # m
    yaw:        0.0             # rad, constant yaw reference (the paper's pilot-given yaw)
    planner:    {resolution, connectivity, safety_margin}
    trajectory: {average_speed, max_acceleration, speed_reduction}
    vehicle:    {QuadrotorParams fields}

Unknown keys and wrong types are errors that name the file and the dotted
field path (quad_drake.config.load_config). To extend the scenario, add a
field with a ``default_factory`` and check it in ``Scenario.validate``.
"""

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from quad_drake.config import ConfigError, check_finite, load_config
from quad_drake.params import QuadrotorParams
from quad_drake.planning.planner import PlannerConfig
from quad_drake.planning.world import World
from quad_drake.trajectory import TrajectoryConfig

__all__ = ["Scenario", "PlannerConfig", "TrajectoryConfig", "load_scenario",
           "bundled_scenario_path", "bundled_scenario_names"]

_SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"


@dataclass
class Scenario:
    """A flight: the world, start/goal, reference yaw, planner, trajectory and vehicle."""

    world: World = field(default_factory=World)  # map bounds and obstacles [m]
    start: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, start position
    goal: list[float] = field(default_factory=lambda: [25.0, 18.0, 10.0])  # m, goal position
    yaw: float = 0.0  # rad, constant yaw reference for the whole flight
    planner: PlannerConfig = field(default_factory=PlannerConfig)  # grid Dijkstra settings
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)  # quintic timing
    vehicle: QuadrotorParams = field(default_factory=QuadrotorParams)  # OS4 by default

    def validate(self) -> "Scenario":
        """Raises ConfigError naming the first invalid field; returns self.

        Checks every sub-config, that start and goal are 3 finite coordinates
        inside world.bounds and that they differ. Whether they are clear of the
        inflated obstacles is checked by plan_path (it needs the margin).
        """
        self.world.validate(name="world")
        self.planner.validate(name="planner")
        self.trajectory.validate(name="trajectory")
        try:
            self.vehicle.validate()
        except ConfigError as e:
            raise ConfigError(f"vehicle: {e}") from None
        check_finite("scenario", "yaw", self.yaw)
        for name in ("start", "goal"):
            p = getattr(self, name)
            if len(p) != 3:
                raise ConfigError(f"{name} = {p!r}: must have 3 entries (x, y, z) in m")
            for i, v in enumerate(p):
                if not math.isfinite(v):
                    raise ConfigError(f"{name}[{i}] = {v!r}: must be a finite number (m)")
            if not self.world.bounds.contains(p):
                raise ConfigError(
                    f"{name} {list(p)} is outside world.bounds "
                    f"(min {list(self.world.bounds.min)}, max {list(self.world.bounds.max)})")
        if math.dist(self.start, self.goal) < 1e-9:
            raise ConfigError(f"goal {list(self.goal)} coincides with start {list(self.start)}")
        return self


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Loads and validates a scenario YAML; errors name the file and the field."""
    scenario = load_config(Scenario, filename=path)
    try:
        return scenario.validate()
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None


def bundled_scenario_names() -> list[str]:
    """Names of the scenarios shipped in quad_drake/scenarios (without .yaml)."""
    return sorted(p.stem for p in _SCENARIO_DIR.glob("*.yaml"))


def bundled_scenario_path(name: str = "paper_forest") -> Path:
    """Path of a bundled scenario, e.g. ``bundled_scenario_path("paper_forest")``."""
    path = _SCENARIO_DIR / f"{name}.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"no bundled scenario {name!r} (have: "
                                f"{', '.join(bundled_scenario_names()) or 'none'})")
    return path
