"""A Monte Carlo campaign file: the base scenario, what varies, what counts as success.

    scenario: random_forest        # a bundled scenario, or a path relative to this file
    copy:                          # blocks taken from other scenarios into the base
      - {field: controller, scenario: paper_forest_motor_lag}
    runs: 100                      # default of --runs
    seed: 0                        # default of --seed: it fixes every run
    variations:
      - field: model_error.mass    # any numeric, boolean or string Scenario field
        uniform: {low: 0.95, high: 1.05}
      - field: wind.mean_velocity  # a vector: bounds per component, or one for all
        normal: {mean: [0.0, 0.0, 0.0], std: [1.0, 1.0, 0.2]}
      - field: forest.tree_count   # an integer field: uniform over low..high inclusive
        uniform: {low: 20, high: 40}
      - field: plant_model
        choice: {values: [newton_euler, paper], weights: [3, 1]}
      - field: motor.time_constant  # the same in every run
        value: 0.1196
    keep_seeds: []                 # seed fields that keep the base scenario's value
    success: {max_final_error_m: 0.01, max_tilt_deg: null}
    backend: batched               # or fused / modular: each run alone (default: batched)
    batch_size: 32                 # runs flown together (default of --batch-size)

Every integer field named ``seed`` in the scenario tree (forest.seed,
wind.gusts.seed, sensor_noise.seed, ...) is set per run from the run seed
(see quad_drake.campaign.draw), except those listed in ``keep_seeds``.
Distribution parameters are scalars or one value per vector component; a
scalar on a vector field applies to each component, drawn independently.

No `from __future__ import annotations`: yaml_load_typed needs real field types.
"""

import copy
import dataclasses
import hashlib
import json
import math
import os
import typing
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quad_drake.campaign.fields import resolve_field, seed_fields, set_field, value_kind
from quad_drake.campaign.results import COLUMNS
from quad_drake.config import (
    ConfigError,
    check_finite,
    check_integer,
    check_nonnegative,
    load_validated,
)

__all__ = [
    "UniformDistribution",
    "NormalDistribution",
    "ChoiceDistribution",
    "Variation",
    "CopiedField",
    "SuccessCriteria",
    "CampaignConfig",
    "Campaign",
    "load_campaign",
]


#: How messages name the kinds of fields (quad_drake.campaign.fields.value_kind).
_KIND_NAMES = {
    "float": "a number",
    "int": "an integer",
    "bool": "a boolean",
    "str": "a string",
    "vector": "a vector",
}


def _nan():
    return np.array(math.nan)


def _check_parameter(name: str, value: np.ndarray) -> np.ndarray:
    value = np.asarray(value, float)
    if value.ndim > 1:
        raise ConfigError(f"{name} = {value.tolist()!r}: must be a number or a list of numbers")
    if not np.all(np.isfinite(value)):
        raise ConfigError(f"{name} = {value.tolist()!r}: must be given as finite number(s)")
    return value


def _check_shape(name: str, value: np.ndarray, kind: str, size: int | None) -> None:
    if value.ndim == 1 and (kind != "vector" or len(value) != size):
        want = f"a number or {size} numbers" if kind == "vector" else "a single number"
        raise ConfigError(f"{name} = {value.tolist()!r}: the field takes {want}")


def _check_integral(name: str, value: np.ndarray) -> None:
    if not np.all(value == np.round(value)):
        raise ConfigError(f"{name} = {value.tolist()!r}: an integer field needs integer bounds")


def _check_parameter_pair(name: str, first: str, a, second: str, b):
    """Both parameters checked, as arrays, and of one length when both are vectors."""
    a = _check_parameter(f"{name}.{first}", a)
    b = _check_parameter(f"{name}.{second}", b)
    if a.ndim == b.ndim == 1 and len(a) != len(b):
        raise ConfigError(
            f"{name}: {first} = {a.tolist()!r} and {second} = {b.tolist()!r} "
            f"must have the same length"
        )
    return a, b


@dataclass
class UniformDistribution:
    """Uniform on [low, high]; on an integer field, the integers low..high (inclusive)."""

    # Bounds in the field's unit: a number, or one per vector component.
    low: np.ndarray = dataclasses.field(default_factory=_nan)  # lower bound
    high: np.ndarray = dataclasses.field(default_factory=_nan)  # upper bound, >= low

    def validate(self, *, name: str) -> "UniformDistribution":
        low, high = _check_parameter_pair(name, "low", self.low, "high", self.high)
        if np.any(low > high):
            raise ConfigError(f"{name}: low = {low.tolist()!r} must be <= high = {high.tolist()!r}")
        return self

    def check_kind(self, name: str, kind: str, size: int | None) -> None:
        if kind not in ("float", "int", "vector"):
            raise ConfigError(
                f"{name}: {_KIND_NAMES[kind]} field takes a choice, not a uniform distribution"
            )
        for key in ("low", "high"):
            _check_shape(f"{name}.{key}", np.asarray(getattr(self, key)), kind, size)
            if kind == "int":
                _check_integral(f"{name}.{key}", np.asarray(getattr(self, key)))

    def sample(self, kind: str, size: int | None, rng: np.random.Generator):
        shape = () if size is None else (size,)
        low, high = (np.broadcast_to(np.asarray(v, float), shape) for v in (self.low, self.high))
        if kind == "int":
            return int(rng.integers(int(low), int(high), endpoint=True))
        return rng.uniform(low, high)


@dataclass
class NormalDistribution:
    """Gaussian with the given mean and standard deviation (real fields only)."""

    # In the field's unit: a number, or one per vector component.
    mean: np.ndarray = dataclasses.field(default_factory=_nan)  # mean
    std: np.ndarray = dataclasses.field(default_factory=_nan)  # standard deviation, >= 0

    def validate(self, *, name: str) -> "NormalDistribution":
        mean, std = _check_parameter_pair(name, "mean", self.mean, "std", self.std)
        if np.any(std < 0):
            raise ConfigError(f"{name}.std = {std.tolist()!r}: must be >= 0")
        return self

    def check_kind(self, name: str, kind: str, size: int | None) -> None:
        if kind not in ("float", "vector"):
            raise ConfigError(
                f"{name}: {_KIND_NAMES[kind]} field cannot take a normal distribution"
            )
        for key in ("mean", "std"):
            _check_shape(f"{name}.{key}", np.asarray(getattr(self, key)), kind, size)

    def sample(self, kind: str, size: int | None, rng: np.random.Generator):
        shape = () if size is None else (size,)
        mean, std = (np.broadcast_to(np.asarray(v, float), shape) for v in (self.mean, self.std))
        return rng.normal(mean, std)


#: What a choice can pick: a vector, a number, a string or a boolean.
ChoiceValue = typing.Union[list[float], float, int, str, bool]


def _coerce(value, kind: str, size: int | None):
    """``value`` as the field's type, or None if it does not fit."""
    number = (int, float)
    if kind == "bool":
        return value if isinstance(value, bool) else None
    if kind == "str":
        return value if isinstance(value, str) else None
    if isinstance(value, bool):
        return None
    if kind == "int":
        return value if isinstance(value, int) else None
    if kind == "float":
        if isinstance(value, str):  # PyYAML reads 1e-3 (no dot) as a string
            try:
                value = float(value)
            except ValueError:
                return None
        return float(value) if isinstance(value, number) and math.isfinite(value) else None
    if (
        isinstance(value, list)
        and len(value) == size
        and all(
            isinstance(x, number) and not isinstance(x, bool) and math.isfinite(x) for x in value
        )
    ):
        return [float(x) for x in value]
    return None


@dataclass
class ChoiceDistribution:
    """One of ``values`` (of the field's type), with probabilities proportional to ``weights``."""

    values: list[ChoiceValue] = dataclasses.field(default_factory=list)  # the field's values
    weights: list[float] = dataclasses.field(default_factory=list)  # relative, >= 0; empty: equal

    def validate(self, *, name: str) -> "ChoiceDistribution":
        if not self.values:
            raise ConfigError(f"{name}.values: must list at least one value")
        if self.weights:
            if len(self.weights) != len(self.values):
                raise ConfigError(
                    f"{name}.weights = {self.weights!r}: needs one weight per "
                    f"value ({len(self.values)})"
                )
            for i, w in enumerate(self.weights):
                check_nonnegative(f"{name}", f"weights[{i}]", w)
            if sum(self.weights) <= 0:
                raise ConfigError(f"{name}.weights = {self.weights!r}: must not all be 0")
        return self

    def check_kind(self, name: str, kind: str, size: int | None) -> None:
        for i, value in enumerate(self.values):
            if _coerce(value, kind, size) is None:
                want = f"a list of {size} numbers" if kind == "vector" else _KIND_NAMES[kind]
                raise ConfigError(f"{name}.values[{i}] = {value!r}: the field takes {want}")

    def sample(self, kind: str, size: int | None, rng: np.random.Generator):
        p = None
        if self.weights:
            w = np.asarray(self.weights, float)
            p = w / w.sum()
        return _coerce(self.values[int(rng.choice(len(self.values), p=p))], kind, size)


class _Fixed(typing.NamedTuple):
    """A Variation's ``value``: the same in every run."""

    value: object

    def check_kind(self, name: str, kind: str, size: int | None) -> None:
        if _coerce(self.value, kind, size) is None:
            want = f"a list of {size} numbers" if kind == "vector" else _KIND_NAMES[kind]
            raise ConfigError(f"{name} = {self.value!r}: the field takes {want}")

    def sample(self, kind: str, size: int | None, rng: np.random.Generator):
        return _coerce(self.value, kind, size)


_SOURCES = ("uniform", "normal", "choice", "value")


@dataclass
class Variation:
    """One Scenario field and what its per-run value is drawn from."""

    field: str = ""  # dotted Scenario field path, e.g. "wind.mean_velocity", "world.trees[0].x"
    # Give exactly one of uniform, normal, choice and value.
    uniform: typing.Optional[UniformDistribution] = None  # drawn uniformly in [low, high]
    normal: typing.Optional[NormalDistribution] = None  # drawn from a normal distribution
    choice: typing.Optional[ChoiceDistribution] = None  # drawn from a list of values
    value: typing.Optional[ChoiceValue] = None  # a fixed value, the same in every run

    def _source(self) -> str:
        return next(k for k in _SOURCES if getattr(self, k) is not None)

    @property
    def distribution(self):
        """What the value is drawn from (a fixed ``value`` is a one-point distribution)."""
        key = self._source()
        return _Fixed(self.value) if key == "value" else getattr(self, key)

    def validate(self, *, name: str) -> "Variation":
        if not self.field:
            raise ConfigError(f"{name}.field: must name a Scenario field, e.g. model_error.mass")
        given = [k for k in _SOURCES if getattr(self, k) is not None]
        if len(given) != 1:
            raise ConfigError(
                f"{name} ({self.field}): give exactly one of uniform, normal, "
                f"choice, value (got {', '.join(given) or 'none'})"
            )
        if given[0] != "value":
            self.distribution.validate(name=f"{name}.{given[0]}")
        return self

    def target(self, scenario) -> tuple[str, int | None]:
        """(kind, vector length or None) of the field in ``scenario``; ConfigError if unusable."""
        ref = resolve_field(scenario, self.field)
        kind = value_kind(ref.schema)
        if kind is None:
            raise ConfigError(
                f"field {self.field!r} is a {ref.schema}; only numbers, vectors "
                f"of numbers, integers, booleans and strings can vary"
            )
        return kind, (len(ref.value) if kind == "vector" else None)

    def check_target(self, scenario, *, name: str) -> None:
        """Raises ConfigError unless the field exists in ``scenario`` and fits the distribution."""
        try:
            if self.field in seed_fields(scenario):
                raise ConfigError(
                    f"field {self.field!r} is a seed, set per run from the "
                    f"campaign seed; it cannot vary"
                )
            kind, size = self.target(scenario)
        except ConfigError as e:
            raise ConfigError(f"{name}: {e}") from None
        self.distribution.check_kind(f"{name}.{self._source()} ({self.field})", kind, size)


@dataclass
class SuccessCriteria:
    """What a flown run must achieve; a collision or an aborted simulation always fails it."""

    max_final_error_m: float = 0.01  # m, |p - goal| at the end of the hold
    min_clearance_m: float = 0.0  # m, least clearance beyond the vehicle radius (0: no contact)
    max_tracking_error_m: typing.Optional[float] = None  # m, limit on max |p - p_d|; null: none
    max_tilt_deg: typing.Optional[float] = None  # deg, limit on the largest tilt; null: none

    def validate(self, *, name: str = "success") -> "SuccessCriteria":
        check_nonnegative(name, "max_final_error_m", self.max_final_error_m)
        check_finite(name, "min_clearance_m", self.min_clearance_m)
        for key in ("max_tracking_error_m", "max_tilt_deg"):
            if getattr(self, key) is not None:
                check_nonnegative(name, key, getattr(self, key))
        return self


@dataclass
class CopiedField:
    """A field of the base scenario replaced by the same field of another scenario."""

    field: str = ""  # dotted Scenario field path, e.g. "controller" (a whole block)
    scenario: str = ""  # its source: a path relative to the campaign file, or a bundled name


@dataclass
class CampaignConfig:
    """A campaign file (YAML; see the module docstring)."""

    scenario: str = ""  # base scenario: a path relative to the campaign file, or a bundled name
    copy: list[CopiedField] = dataclasses.field(default_factory=list)  # into the base, first
    runs: int = 100  # number of runs N (default of --runs)
    seed: int = 0  # campaign seed S >= 0 (default of --seed)
    variations: list[Variation] = dataclasses.field(default_factory=list)  # drawn per run
    keep_seeds: list[str] = dataclasses.field(default_factory=list)  # seed paths not reseeded
    success: SuccessCriteria = dataclasses.field(default_factory=SuccessCriteria)  # per run
    # The backend the runs fly with (it replaces the base scenario's; a variation of
    # ``backend`` draws one per run): "batched" (a batch's runs integrated together,
    # quad_drake.batched), or "fused" / "modular" (each run alone).
    backend: str = "batched"
    # Runs per batch ("batched"): runs [k n, (k + 1) n) fly together. Each step of a batch
    # is as short as its hardest mission needs, so larger batches take more steps per
    # mission; 32 measured fastest. A run's metrics depend on its batch within the
    # integration tolerance; batch_size 1 flies each run as mission.fly does.
    batch_size: int = 32

    def validate(self, *, name: str = "campaign") -> "CampaignConfig":
        """Checks everything that does not need the base scenario; returns self."""
        if not self.scenario:
            raise ConfigError("scenario: must name the base scenario (a file or a bundled name)")
        check_integer(name, "runs", self.runs, minimum=1)
        check_integer(name, "seed", self.seed)
        check_integer(name, "batch_size", self.batch_size, minimum=1)
        from quad_drake.kinds import BACKENDS

        if self.backend not in BACKENDS:
            raise ConfigError(
                f"backend = {self.backend!r}: valid backends are {', '.join(BACKENDS)}"
            )
        for j, c in enumerate(self.copy):
            if not c.field or not c.scenario:
                raise ConfigError(f"copy[{j}]: give the field and the scenario it comes from")
        for j, v in enumerate(self.variations):
            v.validate(name=f"variations[{j}]")
        self.success.validate()
        return self

    def check_against(self, scenario) -> None:
        """Checks the variations and keep_seeds against the base ``scenario``."""
        seen: dict[str, int] = {}  # field -> its variation's index
        for j, v in enumerate(self.variations):
            v.check_target(scenario, name=f"variations[{j}]")
            if v.field in seen:
                raise ConfigError(
                    f"variations[{j}]: field {v.field!r} already varies in "
                    f"variations[{seen[v.field]}]"
                )
            seen[v.field] = j
        seeds = seed_fields(scenario)
        for i, path in enumerate(self.keep_seeds):
            if path not in seeds:
                raise ConfigError(
                    f"keep_seeds[{i}] = {path!r}: not a seed field of the base "
                    f"scenario (its seeds: {', '.join(seeds) or 'none'})"
                )

    def to_json(self) -> dict:
        """The configuration as plain JSON data (arrays as lists)."""

        def plain(x):
            if isinstance(x, np.ndarray):
                return x.tolist()
            if isinstance(x, dict):
                return {k: plain(v) for k, v in x.items()}
            if isinstance(x, list):
                return [plain(v) for v in x]
            return x

        return plain(dataclasses.asdict(self))


@dataclass
class Campaign:
    """A loaded campaign: its configuration and base scenario, both validated."""

    config: CampaignConfig
    scenario: object  # quad_drake.scenario.Scenario, the base of every run
    path: Path | None = None  # the campaign file
    scenario_path: Path | None = None  # the base scenario file

    def scenario_yaml(self) -> str:
        """The base scenario as YAML (what the workers receive: a SimulatorConfig is not
        picklable)."""
        from pydrake.common.yaml import yaml_dump_typed

        return yaml_dump_typed(self.scenario)

    def with_overrides(
        self, *, runs: int | None = None, seed: int | None = None, batch_size: int | None = None
    ) -> "Campaign":
        """A copy with another number of runs, seed and/or batch size (command-line overrides)."""
        changes: dict[str, typing.Any] = {
            k: v
            for k, v in (("runs", runs), ("seed", seed), ("batch_size", batch_size))
            if v is not None
        }
        config = dataclasses.replace(self.config, **changes)
        try:
            config.validate()
        except ConfigError as e:  # name the options as typed
            typed = " ".join(f"--{k.replace('_', '-')} {v}" for k, v in changes.items())
            raise ConfigError(f"{typed}: {e}") from None
        return dataclasses.replace(self, config=config)

    def fingerprint(self) -> str:
        """SHA-256 of the configuration and the base scenario: equal means same runs."""
        return _sha256(
            {
                "config": self.config.to_json(),
                "scenario": self.scenario_yaml(),
                "columns": list(COLUMNS),
            }
        )

    def fingerprint_parts(self) -> dict:
        """SHA-256 of the fingerprint's parts apart from runs, seed and batch_size, to tell
        which differs: ``campaign_sha256`` (the configuration without those) and
        ``scenario_sha256`` (the base scenario)."""
        config = {
            k: v
            for k, v in self.config.to_json().items()
            if k not in ("runs", "seed", "batch_size")
        }
        return {
            "campaign_sha256": _sha256(config),
            "scenario_sha256": _sha256(self.scenario_yaml()),
        }


def _sha256(data) -> str:
    """SHA-256 (hex) of JSON data, keys sorted."""
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def _scenario_path(name: str, campaign_file: Path, key: str) -> Path:
    from quad_drake.scenario import bundled_scenario_path

    path = campaign_file.parent / name
    if path.is_file():
        return path
    if os.sep not in name and "/" not in name and not name.endswith((".yaml", ".yml")):
        try:
            return bundled_scenario_path(name)
        except FileNotFoundError as e:
            raise ConfigError(f"{key} = {name!r}: {e}") from None
    raise ConfigError(f"{key} = {name!r}: no such file {path}")


def load_campaign(path: str | os.PathLike) -> Campaign:
    """Loads a campaign file and its base scenario; errors name the file and the entry."""
    from quad_drake.scenario import load_scenario

    path = Path(path)
    config = load_validated(CampaignConfig, path)
    try:
        scenario_path = _scenario_path(config.scenario, path, "scenario")
        scenario = load_scenario(scenario_path)
        for j, c in enumerate(config.copy):
            source = load_scenario(_scenario_path(c.scenario, path, f"copy[{j}].scenario"))
            try:
                set_field(scenario, c.field, copy.deepcopy(resolve_field(source, c.field).value))
            except ConfigError as e:
                raise ConfigError(f"copy[{j}]: {e}") from None
        if config.copy:
            scenario.validate()
        config.check_against(scenario)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
    return Campaign(config=config, scenario=scenario, path=path, scenario_path=scenario_path)
