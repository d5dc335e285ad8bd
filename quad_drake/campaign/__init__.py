"""Monte Carlo campaigns: many missions drawn from distributions, flown in parallel.

A campaign file (``config.py``) names a base scenario, the Scenario fields
that vary and their distributions, and the success criteria. Run i is a pure
function of the file and (campaign seed, i) (``draw.py``); ``runner.py``
flies the runs in worker processes or on a Dask cluster and appends one CSV
row per finished run (``results.py``); ``summary.py`` gives the success rate
with its Wilson interval, percentiles and histograms. ``quad-drake
campaign`` (``cli.py``) is the command line.
"""

from quad_drake.lazy import lazy_exports

__all__ = [
    "Campaign",
    "CampaignConfig",
    "Variation",
    "UniformDistribution",
    "NormalDistribution",
    "ChoiceDistribution",
    "SuccessCriteria",
    "load_campaign",
    "draw_scenario",
    "run_seed",
    "COLUMNS",
    "RunSpec",
    "run_one",
    "run_campaign",
    "CampaignResult",
    "CampaignError",
    "CampaignInterrupted",
    "summarize",
    "wilson_interval",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "config": (
            "Campaign",
            "CampaignConfig",
            "ChoiceDistribution",
            "NormalDistribution",
            "SuccessCriteria",
            "UniformDistribution",
            "Variation",
            "load_campaign",
        ),
        "draw": ("draw_scenario", "run_seed"),
        "results": ("COLUMNS",),
        "runner": (
            "CampaignError",
            "CampaignInterrupted",
            "CampaignResult",
            "RunSpec",
            "run_campaign",
            "run_one",
        ),
        "summary": ("summarize", "wilson_interval"),
    },
)
