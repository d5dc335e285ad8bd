"""Run i of a campaign: a pure function of the configuration, the base scenario and a seed.

The run seed is ``run_seed(S, i)``, 64 bits of ``np.random.SeedSequence([S, i])``
for campaign seed S; the run's scenario depends on it alone, so a CSV row's
seed reproduces its run (``draw_scenario(config, base, seed)``). From it:

* the variation of field F draws from
  ``default_rng(SeedSequence(seed, spawn_key=(0, crc32(F))))``;
* a seed field at path P becomes the uint32
  ``SeedSequence(seed, spawn_key=(1, crc32(P))).generate_state(1)[0]``.

Keying the streams by field path, as ``SeedSequence.spawn`` keys children by
index, makes them independent of each other: adding a variation or a seed
field leaves every other draw of every run unchanged.
"""

import copy
import zlib

import numpy as np

from quad_drake.campaign.fields import resolve_field, seed_fields, set_field

__all__ = ["run_seed", "draw_scenario", "derived_seed"]


def run_seed(campaign_seed: int, run: int) -> int:
    """The seed of run ``run`` (0-based) of the campaign with seed ``campaign_seed``."""
    return int(np.random.SeedSequence([campaign_seed, run]).generate_state(1, np.uint64)[0])


def _stream(seed: int, purpose: int, path: str) -> np.random.SeedSequence:
    return np.random.SeedSequence(seed, spawn_key=(purpose, zlib.crc32(path.encode())))


def derived_seed(seed: int, path: str) -> int:
    """The value the seed field at ``path`` gets in the run with seed ``seed``."""
    return int(_stream(seed, 1, path).generate_state(1, np.uint32)[0])


def draw_scenario(config, base, seed: int):
    """The scenario of the run with seed ``seed``: ``base`` with every variation drawn and
    every seed field (except config.keep_seeds) derived from ``seed``. ``base`` is not changed;
    the result is not validated (Scenario.resolved does that)."""
    scenario = copy.deepcopy(base)
    for v in config.variations:
        kind, size = v.target(scenario)
        value = v.distribution.sample(kind, size, np.random.default_rng(_stream(seed, 0, v.field)))
        if kind == "vector" and isinstance(resolve_field(scenario, v.field).value, list):
            value = [float(x) for x in value]
        elif kind == "float":
            value = float(value)
        set_field(scenario, v.field, value)
    for path in seed_fields(scenario):
        if path not in config.keep_seeds:
            set_field(scenario, path, derived_seed(seed, path))
    return scenario
