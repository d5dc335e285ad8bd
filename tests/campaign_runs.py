"""The runs a bundled campaign draws, as the tests fly or plan them."""

from quad_drake.campaign import load_campaign, run_seed
from quad_drake.campaign.draw import draw_scenario
from quad_drake.scenario import bundled_scenario_path


def drawn_runs(name: str, count: int, first: int = 0):
    """(the campaign, its runs first..first + count - 1 drawn from its own seed, resolved)."""
    campaign = load_campaign(bundled_scenario_path(name))
    return campaign, [
        draw_scenario(
            campaign.config, campaign.scenario, run_seed(campaign.config.seed, run)
        ).resolved()
        for run in range(first, first + count)
    ]
