"""Output folders a user can trust: checked before the long work, written as one set.

Each bad --out is refused with one line and exit 2 before anything is
computed; a run replaces an earlier run's folder as a whole; Ctrl-C during
the flight or while the outputs are written ends with one line and exit 130
and leaves the earlier set byte for byte.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from cli_helpers import default_sigint, forbid_long_work

from quad_drake.atomic import MANIFEST_NAME, output_folder
from quad_drake.cli import _scenario_source, main
from quad_drake.scenario import bundled_scenario_path

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, MPLBACKEND="Agg")


def _cli(args, cwd, timeout=900, **kw):
    return subprocess.run(
        [sys.executable, "-m", "quad_drake.cli", *args],
        cwd=cwd,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


def _short_scenario(tmp_path) -> Path:
    scenario = tmp_path / "short.yaml"
    scenario.write_text(bundled_scenario_path("paper_forest").read_text() + "hold_time: 0.5\n")
    return scenario


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def places(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("keep me\n")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine\n")
    return {"file": a_file, "foreign": foreign}


@pytest.mark.parametrize("command", ["fly", "plan", "diagram"])
@pytest.mark.parametrize(
    "where,message",
    [
        ("file", "is a file, not a folder"),
        ("under_file", "cannot create it"),
        ("foreign", "not a quad-drake run's"),
    ],
)
def test_bad_out_is_refused_before_the_work(
    tmp_path, places, monkeypatch, capsys, command, where, message
):
    target = {
        "file": places["file"],
        "under_file": places["file"] / "x",
        "foreign": places["foreign"],
    }[where]
    before = {p: p.read_bytes() for p in (places["file"], places["foreign"] / "notes.txt")}
    forbid_long_work(monkeypatch)  # planning, flying or rendering would fail the test
    assert main([command, "--out", str(target)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and str(target) in lines[0], lines
    assert {p: p.read_bytes() for p in before} == before
    assert sorted(os.listdir(places["foreign"])) == ["notes.txt"]


@pytest.mark.parametrize(
    "where,message", [("file", "is a file, not a folder"), ("under_file", "cannot create it")]
)
def test_campaign_out_is_checked_first(tmp_path, places, monkeypatch, capsys, where, message):
    target = places["file"] if where == "file" else places["file"] / "x"
    forbid_long_work(monkeypatch)
    assert main(["campaign", "--runs", "2", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_out_is_refused(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        proc = _cli(["fly", "--out", str(locked / "run")], cwd=tmp_path)
    finally:
        locked.chmod(0o700)
    assert proc.returncode == 2 and "permission denied" in proc.stderr, proc.stderr


def test_output_folder_is_one_set(tmp_path):
    out = tmp_path / "run"
    with output_folder(out) as tmp:
        (tmp / "a.txt").write_text("1")
        (tmp / "old_only.txt").write_text("2")
    with output_folder(out) as tmp:
        (tmp / "a.txt").write_text("3")
    assert sorted(os.listdir(out)) == ["a.txt", MANIFEST_NAME]
    assert json.loads((out / MANIFEST_NAME).read_text()) == {"files": ["a.txt"]}
    # A failure while writing leaves the earlier set and no temporary folder.
    with pytest.raises(RuntimeError):
        with output_folder(out) as tmp:
            (tmp / "a.txt").write_text("4")
            raise RuntimeError("stop")
    assert (out / "a.txt").read_text() == "3"
    assert sorted(os.listdir(tmp_path)) == ["run"]


@pytest.mark.slow
def test_fly_replaces_an_earlier_run_and_prints_no_meshcat_url(tmp_path):
    scenario = _short_scenario(tmp_path)
    out = tmp_path / "o"
    first = _cli(["fly", str(scenario), "--out", str(out)], cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert (out / "replay.html").is_file()
    second = _cli(["fly", str(scenario), "--out", str(out), "--no-replay"], cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    assert not (out / "replay.html").exists(), "a stale replay.html of the earlier run"
    listed = json.loads((out / MANIFEST_NAME).read_text())["files"]
    assert sorted(listed + [MANIFEST_NAME]) == sorted(os.listdir(out))
    for proc in (first, second):
        assert "Meshcat" not in proc.stderr and "localhost" not in proc.stderr, proc.stderr


def _interrupt(args, cwd, ready, timeout=600):
    """Runs the CLI, sends SIGINT once ready(stderr lines so far) is true; returns
    (returncode, stderr). ``timeout`` [s] only guards against a hang."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "quad_drake.cli", *args],
        cwd=cwd,
        env=ENV,
        preexec_fn=default_sigint,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    lines = []

    def read():
        for line in proc.stderr:
            lines.append(line)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    deadline = time.monotonic() + timeout
    while not ready(list(lines)) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=timeout)
    reader.join(timeout=timeout)
    return proc.returncode, "".join(lines)


@pytest.mark.slow
def test_ctrl_c_while_writing_leaves_the_earlier_set(tmp_path):
    scenario = _short_scenario(tmp_path)
    out = tmp_path / "o"
    assert (
        _cli(["fly", str(scenario), "--out", str(out), "--no-replay"], cwd=tmp_path).returncode == 0
    )
    earlier = _snapshot(out)

    def writing(_):
        return any(p.name.startswith(".o.new-") for p in tmp_path.iterdir())

    code, stderr = _interrupt(
        ["fly", str(scenario), "--out", str(out), "--no-replay"], tmp_path, writing
    )
    assert code == 130, stderr
    assert stderr.strip().splitlines()[-1] == "quad-drake fly: interrupted"
    assert "Traceback" not in stderr
    assert _snapshot(out) == earlier
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o", "short.yaml"]


@pytest.mark.slow
def test_ctrl_c_during_the_flight_is_one_line(tmp_path):
    scenario = _short_scenario(tmp_path)

    def flying(lines):  # a progress line past 0 %: the simulation runs
        return any(
            line.endswith("s simulated)\n") and not line.lstrip().startswith("0 %")
            for line in lines
        )

    code, stderr = _interrupt(
        ["fly", str(scenario), "--out", str(tmp_path / "o"), "--no-replay"], tmp_path, flying
    )
    assert code == 130 and "Traceback" not in stderr, stderr
    assert stderr.strip().splitlines()[-1] == "quad-drake fly: interrupted"
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_version_and_bundled_scenario_names(tmp_path):
    proc = _cli(["--version"], cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout.strip().startswith("quad-drake "), proc
    assert _scenario_source("paper_forest_motor_lag") == bundled_scenario_path(
        "paper_forest_motor_lag"
    )
    local = tmp_path / "paper_forest"
    local.write_text("x")
    os.chdir(tmp_path)
    assert _scenario_source("paper_forest") == Path("paper_forest"), "a file wins over a name"
    proc = _cli(["diagram", "random_forest", "--out", str(tmp_path / "d")], cwd=ROOT)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.slow
def test_diagram_output_is_deterministic(tmp_path):
    """Two processes, and the committed copies, give the same bytes."""
    outputs = []
    for name in ("d1", "d2"):
        proc = _cli(["diagram", "--out", str(tmp_path / name)], cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
        outputs.append(_snapshot(tmp_path / name))
    assert outputs[0] == outputs[1]
    committed = _snapshot(ROOT / "diagrams")
    for name in ("mission_diagram.dot", "controller_diagram.dot"):
        assert outputs[0][Path(name)] == committed[Path(name)], name


@pytest.mark.slow
def test_fly_meshcat_is_a_live_view_that_says_so(tmp_path):
    scenario = _short_scenario(tmp_path)
    proc = _cli(
        ["fly", str(scenario), "--out", str(tmp_path / "o"), "--meshcat", "--no-replay"],
        cwd=tmp_path,
        stdin=subprocess.DEVNULL,
    )  # Enter = end of input
    assert proc.returncode == 0, proc.stderr
    assert "live view: open http://" in proc.stderr and "Meshcat stays up at" in proc.stderr
    assert not (tmp_path / "o" / "replay.html").exists()


def test_canonical_dot_does_not_depend_on_systems_built_before():
    """Drake numbers systems process-wide: the same diagram built after other systems has
    other ids in its nodes and in its input/output clusters (clustersNin); the canonical text
    must not change."""
    from pydrake.systems.primitives import ConstantVectorSource

    from quad_drake.controller import IntegralBacksteppingController
    from quad_drake.visualization.graph import canonical_dot

    first = canonical_dot(IntegralBacksteppingController().GetGraphvizString(max_depth=2))
    _ = [ConstantVectorSource([0.0]) for _ in range(7)]  # advance the id counter
    second = canonical_dot(IntegralBacksteppingController().GetGraphvizString(max_depth=2))
    assert "clusters" in first and first == second
