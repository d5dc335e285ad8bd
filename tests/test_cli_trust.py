"""The command line under the conditions a new user meets.

Ctrl-C and SIGTERM at any moment, from the first instant the program is in
control (before Drake is imported) to the end of the flight; --help and
--version without Drake; an --out that cannot be written (even as root) or
that another run is writing; options given where they do not apply.
"""

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import fuzz_inputs as fz
import pytest

from quad_drake.atomic import output_folder, output_lock
from quad_drake.config import ConfigError
from quad_drake.scenario import bundled_scenario_path

ENV = dict(os.environ, MPLBACKEND="Agg")
#: A hang guard for one subprocess, generous for a machine with 6x oversubscription.
GUARD_S = 600


def _short_scenario(tmp_path) -> Path:
    scenario = tmp_path / "short.yaml"
    scenario.write_text(bundled_scenario_path("paper_forest").read_text() + "hold_time: 0.5\n")
    return scenario


def _handlers_installed(pid: int) -> bool:
    """Whether the process catches SIGTERM: the CLI's handlers are in place (/proc)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    caught = int(
        next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:")), 16
    )
    return bool(caught & (1 << (signal.SIGTERM - 1)))


SLOW = pytest.mark.slow


@pytest.mark.parametrize(
    "signum,delay",
    [
        (signal.SIGINT, 0.0),
        pytest.param(signal.SIGTERM, 0.0, marks=SLOW),
        pytest.param(signal.SIGINT, 0.15, marks=SLOW),
        pytest.param(signal.SIGINT, 0.4, marks=SLOW),
        pytest.param(signal.SIGTERM, 0.8, marks=SLOW),
        pytest.param(signal.SIGTERM, 1.5, marks=SLOW),
        pytest.param(signal.SIGINT, 3.0, marks=SLOW),
        pytest.param(signal.SIGINT, "flying", marks=SLOW),
        (signal.SIGTERM, "flying"),
    ],
)
def test_a_signal_at_any_moment_is_one_line_and_leaves_no_hidden_folder(tmp_path, signum, delay):
    scenario = _short_scenario(tmp_path)
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "quad_drake.cli",
            "fly",
            str(scenario),
            "--out",
            str(out),
            "--no-replay",
        ],
        cwd=tmp_path,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + GUARD_S  # a hang guard, not a timing
    while not _handlers_installed(proc.pid) and proc.poll() is None:
        assert time.monotonic() < deadline
        time.sleep(0.001)
    if delay == "flying":  # the progress bar's first line: the flight is on
        line = proc.stderr.readline()
        while line and "% (" not in line:
            line = proc.stderr.readline()
    else:
        time.sleep(delay)
    os.killpg(proc.pid, signum)  # as Ctrl-C does: the whole process group
    _, stderr = proc.communicate(timeout=GUARD_S)
    if proc.returncode == 0:
        pytest.skip("the flight ended before the signal")  # a very fast machine
    assert proc.returncode == 128 + signum, stderr
    assert "Traceback" not in stderr, stderr
    said = "interrupted" if signum == signal.SIGINT else "terminated (SIGTERM)"
    assert stderr.strip().splitlines()[-1] == f"quad-drake fly: {said}", stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.yaml"], (
        "a hidden output or lock folder was left behind"
    )


def test_help_and_version_do_not_import_drake_or_numpy():
    code = (
        "import sys\nfrom quad_drake.cli import main\n"
        "for argv in (['--version'], ['--help'], ['fly', '--help'], ['campaign', '--help'],"
        " ['linearize', '--help'], ['plan', '--help'], ['tune', '--help']):\n"
        "    try:\n        main(argv)\n    except SystemExit:\n        pass\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'pydrake', 'numpy', "
        "'matplotlib', 'scipy'}), file=sys.stderr)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=GUARD_S, env=ENV
    )
    assert proc.returncode == 0 and proc.stderr.strip() == "[]", proc.stderr
    assert "quad-drake" in proc.stdout and "--scheduler" in proc.stdout


@pytest.mark.parametrize(
    "out", ["/sys/quad-drake-out", "/proc/quad-drake/out", "/proc/self/quad-drake"]
)
def test_an_unwritable_out_is_refused_before_the_flight_even_as_root(tmp_path, out):
    code, stdout, stderr, gate, _ = fz.run_argv(["fly", "--out", out, "--no-replay"])
    assert gate is None, "the flight started"
    assert code == 2
    assert stderr.strip().splitlines() == [stderr.strip()]
    assert stderr.startswith(f"quad-drake fly: error: --out {out}: cannot "), stderr


def test_a_write_error_names_the_out_folder_not_its_temporary_twin(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(ConfigError) as raised:
        with output_folder(out) as tmp:
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp / "flight.npz"))
    message = str(raised.value)
    assert message.startswith(f"--out {out}: cannot write the outputs ({out / 'flight.npz'})")
    assert ".new-" not in message and "No space left" in message
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_second_run_into_the_same_out_is_refused(tmp_path):
    out = tmp_path / "o"
    with output_lock(out):
        code, _, stderr, gate, _ = fz.run_argv(["fly", "--out", str(out), "--no-replay"])
        assert gate is None and code == 2, stderr
        assert f"--out {out}: another run (process {os.getpid()}) is writing it" in stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # the lock is gone with the run


def test_the_lock_of_a_killed_run_does_not_block_the_next(tmp_path):
    out = tmp_path / "o"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\nfrom quad_drake.atomic import output_lock\n"
            f"with output_lock({str(out)!r}):\n    print('held', flush=True)\n    time.sleep(600)",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    assert holder.stdout.readline().strip() == "held"
    with pytest.raises(ConfigError, match="another run"):
        with output_lock(out):
            pass
    holder.kill()  # SIGKILL: no cleanup runs; the kernel drops the flock
    holder.wait(timeout=GUARD_S)
    with output_lock(out):
        pass


@pytest.mark.parametrize(
    "argv,message",
    [
        (["fly", "--seed", "3"], "--seed 3 seeds a random forest"),
        (["plan", "--seed", "3"], "--seed 3 seeds a random forest"),
        (["linearize", "--gains", "tuned"], "--gains tuned applies only with --closed-loop"),
        (["linearize", "--controller", "lqr"], "--controller lqr applies only with --closed-loop"),
        (["linearize", "--motor-time-constant", "0.1"], "applies only with --closed-loop"),
        (
            ["linearize", "--closed-loop", "--motor-time-constant", "-1"],
            "--motor-time-constant -1.0: must be a finite lag >= 0 s",
        ),
        (
            ["campaign", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
            "--workers 2 applies only with local workers",
        ),
        (["campaign", "--write-scenario", "1", "--resume"], "--resume applies only with"),
        (["tune", "--quick", "--max-evaluations", "50"], "give --max-evaluations 50 without it"),
        (
            ["fly", "--integrator", "runge_kutta2", "--accuracy", "1e-3"],
            "--accuracy 0.001 applies only to an error-controlled integration",
        ),
        (["fly", "--accuracy", "inf"], "--accuracy inf: simulator.accuracy = inf"),
        (["plan", "--resolution", "-1"], "--resolution -1.0: planner.resolution"),
    ],
)
def test_an_option_that_does_not_apply_is_refused(tmp_path, argv, message):
    if "--out" not in argv and argv[0] in ("fly", "campaign", "tune"):
        argv = argv + ["--out", str(tmp_path / "o")]
    code, _, stderr, gate, _ = fz.run_argv(argv)
    assert gate is None, f"{argv} ran: the option was ignored"
    assert code == 2 and message in stderr and len(stderr.strip().splitlines()) == 1, stderr


def test_a_negative_motor_lag_is_no_lag_nowhere():
    """The library refuses it too (it used to skip the lag block for tau <= 0)."""
    from quad_drake.analysis import build_hover_loop

    with pytest.raises(ConfigError, match="motor.time_constant = -0.1"):
        build_hover_loop(motor_time_constant=-0.1)


@pytest.mark.slow
def test_a_scheduler_that_is_not_dask_is_one_line(tmp_path):
    """An HTTP server accepts the connection and never answers Dask's handshake."""
    import http.server
    import threading

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        address = f"tcp://127.0.0.1:{server.server_address[1]}"
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "quad_drake.cli",
                "campaign",
                "--runs",
                "1",
                "--scheduler",
                address,
                "--out",
                str(tmp_path / "c"),
                "--no-progress",
            ],
            capture_output=True,
            text=True,
            timeout=GUARD_S,
            env=ENV,
            cwd=tmp_path,
        )
    finally:
        server.shutdown()
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert (
        proc.stderr.strip()
        .splitlines()[-1]
        .startswith(f"quad-drake campaign: error: --scheduler {address}: no Dask scheduler answers")
    ), proc.stderr


@pytest.mark.slow
def test_a_billion_run_campaign_shows_progress_at_once_and_stops_cleanly(tmp_path):
    """Nothing proportional to --runs is done before the first run (no list of a billion)."""
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "quad_drake.cli",
            "campaign",
            "--runs",
            "1000000000",
            "--workers",
            "1",
            "--out",
            str(tmp_path / "c"),
        ],
        cwd=tmp_path,
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    seen = ""
    while "0/1000000000" not in seen:  # tqdm's first bar, before any run finished
        chunk = proc.stderr.read(1)
        assert chunk, f"ended without progress: {seen}"
        seen += chunk
    os.killpg(proc.pid, signal.SIGTERM)
    _, rest = proc.communicate(timeout=GUARD_S)
    assert proc.returncode == 143 and "Traceback" not in rest, rest
    last = rest.replace("\r", "\n").strip().splitlines()[-1]
    assert last.startswith("quad-drake campaign: terminated (SIGTERM): "), last
    assert "--resume" in last


def test_a_signal_that_comes_back_wrapped_is_the_interruption(monkeypatch, capsys):
    """A signal handled while a C extension runs Python code (numba compiling, a pydrake
    callback) comes back as a SystemError or RuntimeError whose context is the Interrupted:
    one line and 128 + signum, not an internal error."""
    from quad_drake import cli, signals

    def wrapped(args):
        try:
            raise signals.Interrupted(signal.SIGTERM)
        except KeyboardInterrupt:
            raise SystemError("CPUDispatcher(...) returned a result with an exception set")  # noqa: B904

    def build():
        parser = real_build()
        for action in parser._subparsers._group_actions[0].choices.values():
            if action.prog.endswith(" fly"):
                action.set_defaults(func=wrapped)
        return parser

    real_build = cli._build_parser
    monkeypatch.setattr(cli, "_build_parser", build)
    assert cli.main(["fly", "--no-replay", "--out", "/tmp/never-written"]) == 128 + signal.SIGTERM
    assert capsys.readouterr().err.strip().splitlines() == ["quad-drake fly: terminated (SIGTERM)"]
    # An error without a signal behind it stays what it is.
    assert signals.interruption_in(SystemError("x")) is None
