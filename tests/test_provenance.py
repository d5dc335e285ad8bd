"""Provenance: fly's metrics.json, a campaign's campaign.json and summary.json say what flew.

The git revision is checked against the repository's own files (.git/HEAD and
the branch ref), not against git's answer; --resume's refusals against
campaign folders made by other code or another configuration.
"""

import json
import os
import shutil
import subprocess
from importlib.metadata import version
from pathlib import Path

import pytest
from scenario_texts import ONE_TRUNK

from quad_drake import mission, provenance
from quad_drake.campaign import load_campaign
from quad_drake.cli import main
from quad_drake.scenario import Scenario, bundled_scenario_path

needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


# ---- the git revision ----------------------------------------------------------------------


def _git(repo, *args):
    subprocess.run(
        [
            "git",
            "-C",
            str(repo),
            "-c",
            "user.name=t",
            "-c",
            "user.email=t@t",
            "-c",
            "commit.gpgsign=false",
            *args,
        ],
        check=True,
        capture_output=True,
        timeout=60,
    )


def _head_from_files(repo: Path) -> str:
    """The commit HEAD names, read from .git without git."""
    ref = (repo / ".git" / "HEAD").read_text().strip()
    assert ref.startswith("ref: ")
    return (repo / ".git" / ref[len("ref: ") :]).read_text().strip()


@needs_git
def test_git_revision_of_a_checkout_and_its_dirty_flag(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    (repo / "a.txt").write_text("one\n")
    _git(repo, "add", "a.txt")
    _git(repo, "commit", "-q", "-m", "first")
    assert provenance.git_revision(repo) == {"revision": _head_from_files(repo), "dirty": False}
    (repo / "untracked.txt").write_text("x\n")  # outputs lying around do not count
    assert provenance.git_revision(repo)["dirty"] is False
    (repo / "a.txt").write_text("two\n")
    assert provenance.git_revision(repo) == {"revision": _head_from_files(repo), "dirty": True}


@needs_git
def test_no_revision_outside_a_checkout_even_inside_an_enclosing_one(tmp_path):
    repo = tmp_path / "repo"
    (repo / "site-packages").mkdir(parents=True)
    _git(repo, "init", "-q")
    # An installed package in a folder of some other repository is not a checkout of it.
    assert provenance.git_revision(repo / "site-packages") is None
    # A repository without a commit has no revision.
    assert provenance.git_revision(repo) is None


def test_no_revision_without_git(tmp_path, monkeypatch):
    (tmp_path / ".git").mkdir()
    empty = tmp_path / "bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    assert provenance.git_revision(tmp_path) is None


def test_a_git_that_does_not_answer_is_given_up(tmp_path, monkeypatch):
    """A git that would answer only after 5 s (a network file system, a hung hook): the
    answer never arrives, since the wait is GIT_TIMEOUT_S."""
    (tmp_path / ".git").mkdir()
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "git"
    fake.write_text("#!/bin/sh\nsleep 5\necho 0123456789abcdef0123456789abcdef01234567\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setattr(provenance, "GIT_TIMEOUT_S", 0.2)
    assert provenance.git_revision(tmp_path) is None


# ---- disturbances and gains ----------------------------------------------------------------


@pytest.mark.parametrize(
    "change, name",
    [
        (lambda s: setattr(s.wind, "mean_velocity", [1.0, 0.0, 0.0]), "wind"),
        (lambda s: setattr(s.wind.gusts, "intensity", [0.5, 0.0, 0.0]), "gusts"),
        (lambda s: setattr(s.push, "impulse", [0.0, 0.2, 0.0]), "push"),
        (lambda s: setattr(s.disturbance, "torque", [0.0, 0.0, 0.01]), "constant_disturbance"),
        (lambda s: setattr(s.sensor_noise, "rate_bias", [0.0, 0.01, 0.0]), "sensor_noise"),
        (lambda s: setattr(s.model_error, "Kf", 0.9), "model_error"),
        (lambda s: setattr(s.motor, "time_constant", 0.1196), "motor_lag"),
    ],
)
def test_each_disturbance_is_named_when_on(change, name):
    scenario = Scenario()
    assert provenance.disturbances_on(scenario) == []
    change(scenario)
    assert provenance.disturbances_on(scenario) == [name]


def test_wind_without_drag_is_no_disturbance():
    scenario = Scenario()
    scenario.wind.mean_velocity = [3.0, 0.0, 0.0]
    scenario.wind.gusts.intensity = [1.0, 1.0, 0.5]
    scenario.wind.drag_coefficient = 0.0
    assert provenance.disturbances_on(scenario) == []


def test_gains_source_names_the_block_of_the_controller_that_flies():
    scenario = Scenario()
    assert provenance.gains_source(scenario) == "defaults"
    scenario.controller.paper_faithful = True  # the law, reported apart, not the gains
    assert provenance.gains_source(scenario) == "defaults"
    scenario.controller.c7 = 3.0
    assert provenance.gains_source(scenario) == "scenario controller block"
    scenario.controller_kind = "lqr"  # the backstepping block no longer flies
    assert provenance.gains_source(scenario) == "defaults"
    scenario.lqr.position_weight = 3000.0
    assert provenance.gains_source(scenario) == "scenario lqr block"
    scenario.controller_kind = "geometric"
    assert provenance.gains_source(scenario) == "defaults"
    assert provenance.gains_source(scenario, "file g.yaml") == "file g.yaml"


# ---- fly -------------------------------------------------------------------------------------


class _Stop(BaseException):  # passes main's net for internal errors
    pass


@pytest.mark.parametrize(
    "argv, scenario, gains",
    [
        ([], "paper_forest", None),
        (["paper_forest_motor_lag", "--gains", "tuned"], "paper_forest_motor_lag", "bundled tuned"),
        (["--gains", "{gains_file}"], "paper_forest", "file {gains_file}"),
    ],
)
def test_fly_passes_the_sources_as_the_user_named_them(
    tmp_path, monkeypatch, argv, scenario, gains
):
    """What the command line hands mission.fly, without flying."""
    gains_file = tmp_path / "g.yaml"
    gains_file.write_text("c7: 3.0\n")
    seen = {}

    def fly(scenario, **kwargs):
        seen.update(vars(kwargs["sources"]))
        raise _Stop

    monkeypatch.setattr(mission, "fly", fly)
    with pytest.raises(_Stop):
        main(
            [
                "fly",
                *(a.format(gains_file=gains_file) for a in argv),
                "--no-replay",
                "--out",
                str(tmp_path / "out"),
            ]
        )
    assert seen == {
        "scenario": scenario,
        "scenario_file": str(bundled_scenario_path(scenario)),
        "gains": None if gains is None else gains.format(gains_file=gains_file),
    }


@needs_git
def test_metrics_json_and_the_summary_say_what_flew(tmp_path, monkeypatch, capsys):
    """A short flight with model error and motor lag, the bundled tuned gains and the fused
    backend, its scenario given by a relative path."""
    monkeypatch.chdir(tmp_path)
    Path("tiny.yaml").write_text(
        ONE_TRUNK
        + """hold_time: 1.0
backend: fused
plant_model: paper
model_error: {mass: 1.02}
motor: {time_constant: 0.02}
"""
    )
    assert main(["fly", "tiny.yaml", "--gains", "tuned", "--no-replay", "--out", "out"]) == 0
    printed = capsys.readouterr().out
    p = json.loads(Path("out/metrics.json").read_text())["provenance"]
    root = Path(provenance.__file__).resolve().parent.parent
    git = None
    if (root / ".git").exists():
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            text=True,
            capture_output=True,
            check=True,
            timeout=60,
        ).stdout.strip()
        git = {"revision": head, "dirty": p["git"]["dirty"]}
        assert isinstance(p["git"]["dirty"], bool)
    assert p == {
        "scenario": "tiny.yaml",
        "scenario_file": "tiny.yaml",
        "controller": "backstepping",
        "gains": "bundled tuned",
        "backend": "fused",
        "plant_model": "paper",
        "vehicle": "os4",
        "aero": False,
        "disturbances": ["model_error", "motor_lag"],
        "state_source": "true state",
        "package_version": version("quad-drake"),
        "git": git,
    }
    assert "  scenario " in printed and " tiny.yaml\n" in printed
    assert (
        "controller backstepping (gains: bundled tuned), backend fused, plant model paper"
        in printed
    )
    assert "model error, motor lag" in printed
    assert f"quad-drake {version('quad-drake')}" in printed


# ---- campaigns -------------------------------------------------------------------------------


def test_the_bundled_campaign_provenance_follows_its_file():
    """campaign_random_forests.yaml: random_forest.yaml, controller and motor copied from
    paper_forest_motor_aware, gusts and a mass error drawn per run, the IMU, mocap and
    estimator set; campaign_lag_limited.yaml: the lag-limited gains and sensor noise."""
    campaign = load_campaign(bundled_scenario_path("campaign_random_forests"))
    p = provenance.campaign_provenance(campaign)
    assert p["campaign_file"] == str(bundled_scenario_path("campaign_random_forests"))
    assert (p["scenario"], p["scenario_file"]) == (
        "random_forest",
        str(bundled_scenario_path("random_forest")),
    )
    assert p["gains"] == "copied from paper_forest_motor_aware"
    assert (p["controller"], p["backend"], p["plant_model"]) == (
        "backstepping",
        "fused",
        "newton_euler",
    )
    assert p["disturbances"] == ["gusts", "model_error", "motor_lag"]
    assert p["state_source"] == "estimator (imu + mocap)"
    assert p["varied"] == ["forest.tree_count", "wind.gusts.intensity", "model_error.mass"]
    assert p["package_version"] == version("quad-drake")
    old = provenance.campaign_provenance(
        load_campaign(bundled_scenario_path("campaign_lag_limited"))
    )
    assert old["gains"] == "copied from paper_forest_motor_lag" and old["backend"] == "batched"
    assert old["disturbances"] == ["gusts", "sensor_noise", "model_error", "motor_lag"]
    assert old["state_source"] == "sensor noise"


def test_a_drawn_controller_backend_or_model_is_reported_as_varied(tmp_path):
    (tmp_path / "c.yaml").write_text("""
scenario: paper_forest
variations:
  - {field: plant_model, choice: {values: [newton_euler, paper]}}
  - {field: backend, value: fused}
  - {field: controller.c7, value: 3.0}
  - {field: push.impulse, value: [0.0, 0.0, 0.0]}
""")
    p = provenance.campaign_provenance(load_campaign(tmp_path / "c.yaml"))
    assert (p["plant_model"], p["backend"], p["controller"]) == ("varied", "fused", "backstepping")
    assert p["gains"] == "scenario controller block; set by the campaign: controller.c7"
    assert p["disturbances"] == []  # a push of 0 set in every run is off
    assert p["varied"] == ["plant_model"]


#: A campaign whose one run is refused before any planning: instant.
INSTANT = "scenario: paper_forest\nruns: 1\nvariations: [{field: vehicle.mass, value: -1.0}]\n"


def _campaign(path, *options):
    return main(["campaign", str(path), "--workers", "1", "--no-progress", *options])


def test_campaign_files_carry_the_provenance(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text(INSTANT)
    assert _campaign(path, "--out", str(tmp_path / "out")) == 0
    printed = capsys.readouterr().out
    expected = provenance.campaign_provenance(load_campaign(path))
    assert json.loads((tmp_path / "out" / "campaign.json").read_text())["provenance"] == expected
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["provenance"] == expected
    assert f"campaign                   {path}" in printed
    assert f"quad-drake {version('quad-drake')}" in printed


@pytest.mark.parametrize(
    "made_by, message",
    [
        (("0.0.1", None), "holds a campaign made by quad-drake 0.0.1 (this is {now})"),
        ((None, None), "holds a campaign made by quad-drake unknown (this is {now})"),
    ],
)
def test_resume_refuses_a_folder_made_by_another_version(
    tmp_path, monkeypatch, capsys, made_by, message
):
    path, out = tmp_path / "c.yaml", tmp_path / "out"
    path.write_text(INSTANT)
    with monkeypatch.context() as m:
        m.setattr(provenance, "code_version", lambda: made_by)
        assert _campaign(path, "--out", str(out)) == 0
    capsys.readouterr()
    assert _campaign(path, "--out", str(out), "--resume") == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    # One line after the campaign's "campaign c.yaml: 1 runs, ..." banner.
    assert err.splitlines()[-1].startswith(
        f"quad-drake campaign: error: --out {out} {message.format(now=version('quad-drake'))}"
    )
    assert len(err.splitlines()) == 2


def test_resume_refuses_a_folder_made_at_another_git_revision(tmp_path, monkeypatch, capsys):
    path, out = tmp_path / "c.yaml", tmp_path / "out"
    path.write_text(INSTANT)
    now = version("quad-drake")
    monkeypatch.setattr(
        provenance, "code_version", lambda: (now, {"revision": "a" * 40, "dirty": False})
    )
    assert _campaign(path, "--out", str(out)) == 0
    # Another dirty state of the same commit is the same revision.
    monkeypatch.setattr(
        provenance, "code_version", lambda: (now, {"revision": "a" * 40, "dirty": True})
    )
    assert _campaign(path, "--out", str(out), "--resume") == 0
    monkeypatch.setattr(
        provenance, "code_version", lambda: (now, {"revision": "b" * 40, "dirty": False})
    )
    capsys.readouterr()
    assert _campaign(path, "--out", str(out), "--resume") == 2
    assert (
        f"--out {out} holds a campaign made at git revision {'a' * 12} (this is {'b' * 12})"
    ) in capsys.readouterr().err


def test_resume_names_what_differs_in_the_configuration(tmp_path, capsys):
    path, out = tmp_path / "c.yaml", tmp_path / "out"
    base = tmp_path / "base.yaml"
    base.write_text(bundled_scenario_path("paper_forest").read_text())
    path.write_text(INSTANT.replace("paper_forest", "base.yaml"))
    assert _campaign(path, "--out", str(out)) == 0
    capsys.readouterr()
    for options, what in (
        (["--runs", "2"], "another campaign (runs 1 there, 2 here)"),
        (["--seed", "4"], "another campaign (seed 0 there, 4 here)"),
    ):
        assert _campaign(path, "--out", str(out), "--resume", *options) == 2
        assert f"--out {out} holds {what}" in capsys.readouterr().err
    path.write_text(INSTANT.replace("paper_forest", "base.yaml") + "success: {max_tilt_deg: 30}\n")
    assert _campaign(path, "--out", str(out), "--resume") == 2
    assert "another campaign (another campaign file content)" in capsys.readouterr().err
    path.write_text(INSTANT.replace("paper_forest", "base.yaml"))
    base.write_text(base.read_text() + "hold_time: 4.0\n")
    assert _campaign(path, "--out", str(out), "--resume") == 2
    assert "another campaign (another base scenario)" in capsys.readouterr().err
    old = json.loads((out / "campaign.json").read_text())
    del old["provenance"]  # a folder of a quad-drake that recorded no provenance
    (out / "campaign.json").write_text(json.dumps(old))
    assert _campaign(path, "--out", str(out), "--resume") == 2
    assert "made by a quad-drake that records no version" in capsys.readouterr().err
