"""Resuming a campaign flies the batches of the runs missing from runs.csv, wherever
they are, and writes exactly the missing rows.

Parallel workers finish runs out of order, so an interrupted campaign's CSV
can hold runs 0, 2 and 5 of 6. The base scenario here is a wall across the
map: the planner proves there is no path, so every run is a quick "no_path"
row from the real run_batch, and no flight is needed.
"""

import pytest
import scenario_texts

from quad_drake.campaign import load_campaign, run_campaign, run_seed, runner, summary
from quad_drake.campaign.results import COLUMNS, read_rows
from quad_drake.campaign.runner import CampaignInterrupted

WALL = scenario_texts.WALL + "planner: {resolution: 0.5}\n"

#: Rows of runs 0, 2 and 5 as a campaign interrupted out of order left them;
#: their made-up values (a success on a wall) show they are kept, not flown again.
FINISHED = {
    0: "0,11,ok,true,false,0.5,0.01,0.002,4.0,0.0,1.5,9.5,,,,\n",
    2: "2,22,ok,true,false,0.25,0.02,0.003,5.0,0.0,2.5,9.5,,,,\n",
    5: "5,55,failed,false,true,0.0,0.03,0.004,6.0,0.1,3.5,9.5,,,,collision\n",
}


@pytest.mark.parametrize(
    "batch_size, batches",
    [
        (1, [[1], [3], [4]]),  # one run a batch: exactly the missing runs fly
        (4, [[0, 1, 2, 3], [4, 5]]),  # whole batches fly again, their finished rows are kept
    ],
)
def test_resume_flies_the_batches_of_the_missing_runs(tmp_path, monkeypatch, batch_size, batches):
    (tmp_path / "wall.yaml").write_text(WALL)
    (tmp_path / "c.yaml").write_text(
        f"scenario: wall.yaml\nruns: 6\nseed: 3\nbatch_size: {batch_size}\n"
    )
    campaign = load_campaign(tmp_path / "c.yaml")
    out = tmp_path / "out"
    # The histograms are not what is checked here, and they cost more than the runs.
    monkeypatch.setattr(summary, "plot_histograms", lambda rows, path, criteria=None: path)
    real_run_batch, flown = runner.run_batch, []

    def interrupt(spec, runs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_batch", interrupt)
    with pytest.raises(CampaignInterrupted):  # leaves the manifest that resuming checks
        run_campaign(campaign, out)
    # What the workers had finished: runs 0, 2, 5 in completion order (5 first).
    (out / "runs.csv").write_text(
        ",".join(COLUMNS) + "\n" + FINISHED[5] + FINISHED[0] + FINISHED[2]
    )

    def spy(spec, runs):
        flown.append(runs)
        return real_run_batch(spec, runs)

    monkeypatch.setattr(runner, "run_batch", spy)
    result = run_campaign(campaign, out, resume=True)
    assert flown == batches
    rows = read_rows(out / "runs.csv")
    assert sorted(rows) == list(range(6))
    for run, line in FINISHED.items():
        assert rows[run] == line
    for run in (1, 3, 4):
        row = next(r for r in result.rows if r["run"] == run)
        assert (row["seed"], row["failure_reason"]) == (run_seed(3, run), "no_path")
    assert [r["run"] for r in result.rows] == list(range(6))
    assert (out / "runs.csv").read_text().splitlines()[1:] == [
        rows[i].rstrip("\n") for i in range(6)
    ]  # rewritten in run order
    assert (result.summary["runs"], result.summary["no_path"]) == (6, 3)
