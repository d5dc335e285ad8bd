"""Flying a campaign: each run in a worker process (or on a Dask cluster), one CSV row each.

``run_one(spec, i)`` is the whole of run i: draw its scenario, resolve it
(Scenario.resolved: validated, its forest generated), fly it
(quad_drake.mission.fly, no Meshcat), judge it, return its row. It never
raises for a bad run; the row's ``outcome`` (quad_drake.campaign.results.OUTCOMES)
and ``failure_reason`` say what happened:

* ``no_path`` (outcome and reason): the forest has no collision-free path;
* ``invalid scenario: ...`` (outcome ``invalid_config``): the drawn values
  do not make a valid scenario, or planning refuses them (a start or goal
  inside an obstacle, ...): any ConfigError.

Neither is a flight of the controller: both are left out of the success
rate. The other reasons (outcome ``failed``):

* ``diverged: ...``, ``stalled: ...``, ``simulation error: ...``: the
  simulation stopped early (quad_drake.simulation);
* ``collision``, ``clearance (...)``, ``tilt limit (...)``, ``tracking error
  limit (...)``, ``not converged (x cm)``: the flight broke a success criterion;
* ``error: <type>: <message>``: anything else (a campaign does not stop for
  one run).

The metric columns are empty when the flight did not finish.

``run_campaign`` runs every run not yet in ``DIR/runs.csv`` in K spawned
processes (pydrake is not fork-safe) or on a Dask cluster, appends each row
as it arrives and, at the end, rewrites the CSV in run order and writes the
summary. An interrupted campaign keeps its finished rows; ``resume=True``
runs the rest, and gives the same CSV as an uninterrupted campaign in every
column but ``wall_time_s``; it refuses a folder made by another quad-drake
version (or git revision) or another configuration. On a Dask cluster every
worker needs quad-drake (the same version) installed; it receives the
campaign as plain data.
"""

import contextlib
import itertools
import multiprocessing
import signal
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from quad_drake.campaign.config import Campaign, CampaignConfig, SuccessCriteria
from quad_drake.campaign.draw import draw_scenario, run_seed
from quad_drake.campaign.results import (
    COLUMNS,
    CSV_NAME,
    MANIFEST_NAME,
    OUTCOMES,
    append_row,
    format_row,
    parse_row,
    read_manifest,
    read_rows,
    write_manifest,
    write_rows,
)
from quad_drake.config import ConfigError

__all__ = [
    "RunSpec",
    "CampaignError",
    "CampaignInterrupted",
    "CampaignResult",
    "run_one",
    "run_batch",
    "batches",
    "judge",
    "run_campaign",
]

DASK_HINT = "pip install 'quad-drake[dask]'"


class CampaignError(ValueError):
    """The campaign cannot start or go on (the message says why; finished rows are kept)."""


class CampaignInterrupted(Exception):
    """Ctrl-C: ``finished`` of ``runs`` rows are in ``csv_path``; resume=True goes on."""

    def __init__(self, finished: int, runs: int, csv_path: Path):
        super().__init__(f"interrupted after {finished} of {runs} runs")
        self.finished, self.runs, self.csv_path = finished, runs, csv_path


@dataclass(frozen=True)
class RunSpec:
    """What a worker needs for any run: plain, picklable data."""

    config: CampaignConfig
    scenario_yaml: str  # the base scenario (yaml_dump_typed)


@dataclass
class CampaignResult:
    """A finished campaign: its rows in run order and the files written."""

    rows: list[dict]
    summary: dict
    files: dict[str, Path] = field(default_factory=dict)


def judge(metrics: dict, criteria: SuccessCriteria) -> tuple[bool, str]:
    """(success, failure reason or "") of a finished flight's metrics."""
    if metrics["collision"]:
        return False, "collision"
    clearance = metrics["min_clearance_m"]
    if clearance is not None and clearance < criteria.min_clearance_m:
        return False, f"clearance ({clearance:.3g} m < {criteria.min_clearance_m:g} m)"
    tilt = metrics["max_tilt_deg"]
    if criteria.max_tilt_deg is not None and tilt > criteria.max_tilt_deg:
        return False, f"tilt limit ({tilt:.3g} deg > {criteria.max_tilt_deg:g} deg)"
    error = metrics["max_position_error_m"]
    if criteria.max_tracking_error_m is not None and error > criteria.max_tracking_error_m:
        return False, (
            f"tracking error limit ({100 * error:.3g} cm > "
            f"{100 * criteria.max_tracking_error_m:g} cm)"
        )
    final = metrics["final_position_error_m"]
    if final > criteria.max_final_error_m:
        return False, f"not converged ({100 * final:.3g} cm)"
    return True, ""


def _without(message: str, prefix: str) -> str:
    return message[len(prefix) :] if message.startswith(prefix) else message


def _new_row(spec: RunSpec, run: int) -> dict:
    row = dict.fromkeys(COLUMNS)
    row.update(run=run, seed=run_seed(spec.config.seed, run), outcome="failed", success=False)
    return row


def _draw(spec: RunSpec, row: dict):
    """Run ``row``'s resolved scenario, with the campaign's backend unless it draws one."""
    from quad_drake.config import load_config
    from quad_drake.scenario import Scenario

    base = load_config(Scenario, data=spec.scenario_yaml)
    base.backend = spec.config.backend
    return draw_scenario(spec.config, base, row["seed"]).resolved()


def _fill(
    row: dict, spec: RunSpec, *, metrics: dict | None = None, error: Exception | None = None
) -> dict:
    """Completes ``row`` from a flight's metrics or the error that stopped it."""
    from quad_drake.planning import NoPathError
    from quad_drake.simulation import SimulationDiverged, SimulationError, SimulationStalled

    if isinstance(error, NoPathError):
        row["outcome"] = row["failure_reason"] = "no_path"
    elif isinstance(error, SimulationDiverged):
        row["failure_reason"] = f"diverged: {_without(str(error), 'simulation diverged at ')}"
    elif isinstance(error, SimulationStalled):
        row["failure_reason"] = f"stalled: {_without(str(error), 'simulation stalled at ')}"
    elif isinstance(error, SimulationError):
        row["failure_reason"] = f"simulation error: {_without(str(error), 'simulation ')}"
    elif isinstance(error, ConfigError):
        row["outcome"], row["failure_reason"] = "invalid_config", f"invalid scenario: {error}"
    elif error is not None:
        row["failure_reason"] = f"error: {type(error).__name__}: {error}"
    else:
        assert metrics is not None  # a flight without an error has its metrics
        row["success"], row["failure_reason"] = judge(metrics, spec.config.success)
        row.update(
            outcome="ok" if row["success"] else "failed",
            collision=bool(metrics["collision"]),
            min_clearance_m=(
                None if metrics["min_clearance_m"] is None else float(metrics["min_clearance_m"])
            ),
            max_error_m=float(metrics["max_position_error_m"]),
            final_error_m=float(metrics["final_position_error_m"]),
            max_tilt_deg=float(metrics["max_tilt_deg"]),
            saturation_time_s=float(metrics["saturated_fraction"] * metrics["simulated_time_s"]),
            flight_time_s=float(metrics["flight_time_s"]),
        )
        if metrics.get("planner") == "online":
            row.update(
                flight_time_ratio=metrics["flight_time_ratio"],
                replans=int(metrics["replans"]),
                replan_time_p99_s=metrics["replan_time_s"]["p99"],
            )
    return row


def run_one(spec: RunSpec, run: int) -> dict:
    """Draws, flies and judges run ``run`` (0-based) alone; returns its row (keys: COLUMNS)."""
    from quad_drake.mission import fly

    start = time.perf_counter()
    row = _new_row(spec, run)
    try:
        _fill(row, spec, metrics=fly(_draw(spec, row)).metrics)
    except Exception as e:  # noqa: BLE001 - one bad run must not end the campaign
        _fill(row, spec, error=e)
    row["wall_time_s"] = time.perf_counter() - start
    return row


def run_batch(spec: RunSpec, runs: list[int]) -> list[dict]:
    """Draws, flies together (quad_drake.batched.fly_batch) and judges ``runs``; returns
    their rows in that order. A run's wall_time_s is its share of the batch's wall time.

    A run whose backend is fused or modular (the campaign's, or a drawn one) flies alone.
    """
    from quad_drake.batched import fly_batch
    from quad_drake.mission import fly

    start = time.perf_counter()
    rows = [_new_row(spec, run) for run in runs]
    together = []
    for row in rows:
        try:
            scenario = _draw(spec, row)
            # An online mission's planner is its own: it flies alone, on the fused loop.
            if scenario.backend == "batched" and scenario.planner.kind != "online":
                together.append((row, scenario))
            else:
                _fill(row, spec, metrics=fly(scenario).metrics)
        except Exception as e:  # noqa: BLE001 - one bad run must not end the campaign
            _fill(row, spec, error=e)
    for (row, _), outcome in zip(together, fly_batch([s for _, s in together])):
        if outcome.error is not None:
            _fill(row, spec, error=outcome.error)
        else:
            _fill(row, spec, metrics=outcome.result.metrics)
    share = (time.perf_counter() - start) / len(rows)
    for row in rows:
        row["wall_time_s"] = share
    return rows


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group; only the parent handles it. Workers spawned
    # from the main thread already start so (_sigint_ignored_while_spawning); this covers a
    # campaign run from another thread.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _sigint_ignored_while_spawning():
    """SIGINT ignored in this process while it spawns workers, so that each worker's
    Python starts with it ignored: a Ctrl-C while a worker is still importing (before any
    initializer runs) would print its KeyboardInterrupt traceback. A Ctrl-C in these few
    milliseconds of spawning is lost; one outside them ends the campaign."""
    if threading.current_thread() is not threading.main_thread():
        yield  # only the main thread may set handlers, and only it gets KeyboardInterrupt
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


#: Batches in flight per worker: enough to keep each busy, few enough that a campaign
#: of a billion runs starts at once (the runs to do are never all submitted, or listed).
BATCHES_IN_FLIGHT_PER_WORKER = 2


def _windowed(submit, wait_any, todo, window: int):
    """Yields the results of ``submit(run)`` for each run of ``todo``, as they finish.

    At most ``window`` runs are submitted and unfinished at a time;
    ``wait_any(pending)`` returns (finished, still pending).
    """
    todo = iter(todo)
    pending = {submit(run) for run in itertools.islice(todo, window)}
    while pending:
        finished, pending = wait_any(pending)
        for future in finished:
            yield future.result()
            for run in itertools.islice(todo, 1):
                pending.add(submit(run))


def batches(runs: int, size: int, done) -> Iterator[list[int]]:
    """The campaign's batches that still have a run to do, lazily: runs [k size, (k + 1)
    size), whole, so that a run is always flown with the same companions (a batch's steps
    depend on all its missions) and a resumed campaign gives the same rows."""
    for first in range(0, runs, size):
        block = range(first, min(runs, first + size))
        if any(run not in done for run in block):
            yield list(block)


def _local_rows(spec: RunSpec, todo, remaining: int, workers: int):
    """Yields rows as batches finish: in this process for one worker, else in spawned ones."""
    if workers == 1:
        for runs in todo:
            yield from run_batch(spec, runs)
        return
    workers = min(workers, remaining)
    executor = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_ignore_sigint,
    )

    def wait_any(pending):
        done, rest = wait(pending, return_when=FIRST_COMPLETED)
        return done, set(rest)

    finished = False
    try:

        def submit(runs):
            if len(executor._processes or {}) < workers:  # this submit may spawn a worker
                with _sigint_ignored_while_spawning():
                    return executor.submit(run_batch, spec, runs)
            return executor.submit(run_batch, spec, runs)

        for rows in _windowed(submit, wait_any, todo, BATCHES_IN_FLIGHT_PER_WORKER * workers):
            yield from rows
        finished = True
    finally:
        if finished:
            executor.shutdown()
        else:  # interrupted: the runs in progress would be run again anyway
            # Python < 3.14 has no public way to stop busy workers.
            processes = list((executor._processes or {}).values())
            executor.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                process.terminate()


#: How long a Dask scheduler has to answer [s] (a busy cluster answers in well under one).
SCHEDULER_TIMEOUT_S = 10.0


def _dask_client(scheduler: str):
    """A distributed.Client connected to ``scheduler``; CampaignError if it cannot be."""
    try:
        import distributed
    except ImportError:
        raise CampaignError(
            f"--scheduler needs dask.distributed, which is not installed: {DASK_HINT}"
        ) from None
    # distributed's own timeout covers the TCP connect, not a peer that accepts the
    # connection and never answers the handshake (an HTTP server, say): the client is
    # made in a daemon thread, and a scheduler that has not answered in time is none.
    made: dict = {}

    def connect():
        try:
            made["client"] = distributed.Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s")
        except Exception as e:  # any failure to connect means: no scheduler there
            made["error"] = e

    thread = threading.Thread(target=connect, name="dask-connect", daemon=True)
    thread.start()
    thread.join(SCHEDULER_TIMEOUT_S + 5.0)
    if "client" in made:
        return made["client"]
    why = made.get("error") or f"no answer in {SCHEDULER_TIMEOUT_S + 5:g} s"
    raise CampaignError(
        f"--scheduler {scheduler}: no Dask scheduler answers there "
        f"({' '.join(str(why).split()) or type(why).__name__})"
    ) from None


def _dask_rows(spec: RunSpec, todo, client):
    """Yields rows as runs finish on the Dask cluster of ``client``."""
    from distributed import wait as dask_wait

    spec_future = client.scatter(spec, broadcast=True)
    submitted = []

    def submit(runs):
        future = client.submit(run_batch, spec_future, runs, pure=False)
        submitted.append(future)
        return future

    def wait_any(pending):
        done, rest = dask_wait(list(pending), return_when="FIRST_COMPLETED")
        return done, set(rest)

    threads = max(
        1, sum(w.get("nthreads", 1) for w in client.scheduler_info().get("workers", {}).values())
    )
    try:
        for rows in _windowed(submit, wait_any, todo, BATCHES_IN_FLIGHT_PER_WORKER * threads):
            yield from rows
    finally:
        client.cancel([f for f in submitted if not f.done()])


def _rows(spec: RunSpec, todo, remaining: int, workers: int, client):
    if remaining == 0:
        return
    if client is not None:
        yield from _dask_rows(spec, todo, client)
    else:
        yield from _local_rows(spec, todo, remaining, workers)


def _manifest(campaign: Campaign) -> dict:
    from quad_drake.provenance import campaign_provenance

    return {
        "fingerprint": campaign.fingerprint(),
        "runs": campaign.config.runs,
        "seed": campaign.config.seed,
        "batch_size": campaign.config.batch_size,
        **campaign.fingerprint_parts(),
        "campaign_file": None if campaign.path is None else str(campaign.path),
        "scenario_file": None if campaign.scenario_path is None else str(campaign.scenario_path),
        "columns": list(COLUMNS),
        "provenance": campaign_provenance(campaign),
    }


def _version_mismatch(old: dict, new: dict) -> str | None:
    """The campaign of a campaign.json (``old``) if other code than this made it, or None."""
    if not isinstance(old.get("provenance"), dict):
        return "a campaign made by a quad-drake that records no version"
    (was, git_was), (now, git_now) = (
        (p.get("package_version"), p.get("git")) for p in (old["provenance"], new["provenance"])
    )
    if was != now:
        return f"a campaign made by quad-drake {was or 'unknown'} (this is {now or 'unknown'})"
    if (
        isinstance(git_was, dict)
        and git_now is not None
        and git_was.get("revision") != git_now["revision"]
    ):
        return (
            f"a campaign made at git revision {str(git_was.get('revision'))[:12]} (this is "
            f"{git_now['revision'][:12]})"
        )
    return None


def _configuration_mismatch(old: dict, new: dict) -> str | None:
    """The campaign of a campaign.json (``old``) and what differs, if not this one, or None."""
    if old.get("fingerprint") == new["fingerprint"]:
        return None
    differ = [
        f"{key} {old.get(key)} there, {new[key]} here"
        for key in ("runs", "seed", "batch_size")
        if old.get(key) != new[key]
    ]
    differ += [
        label
        for key, label in (
            ("campaign_sha256", "another campaign file content"),
            ("scenario_sha256", "another base scenario"),
            ("columns", "other CSV columns"),
        )
        if old.get(key) != new[key]
    ]
    return "another campaign (" + ", ".join(differ or ["another fingerprint"]) + ")"


def _prepare(manifest: dict, out: Path, resume: bool) -> dict[int, str]:
    """Checks ``out`` against this campaign's ``manifest`` and returns the rows already
    finished there."""
    csv_path = out / CSV_NAME
    old = read_manifest(out)
    if not resume:
        if old is not None or csv_path.exists():
            raise CampaignError(
                f"{out} already holds a campaign: add --resume to finish it, "
                f"or choose another --out"
            )
        out.mkdir(parents=True, exist_ok=True)
        write_manifest(out, manifest)
        write_rows(csv_path, {})
        return {}
    if old is None:
        raise CampaignError(f"nothing to resume: {out / MANIFEST_NAME} does not exist")
    differs = _version_mismatch(old, manifest) or _configuration_mismatch(old, manifest)
    if differs:
        raise ConfigError(
            f"--out {out} holds {differs}: resuming needs the same quad-drake "
            f"version, runs, seed, batch size, campaign file content and base "
            f"scenario; choose another --out"
        )
    rows = read_rows(csv_path)
    write_rows(csv_path, rows)  # drops a partial last line before appending
    return rows


def run_campaign(
    campaign: Campaign,
    out_dir,
    *,
    workers: int = 1,
    resume: bool = False,
    scheduler: str | None = None,
    progress: bool = False,
) -> CampaignResult:
    """Runs the campaign into ``out_dir``; returns its rows and summary.

    workers: local processes K (1: in this process); ignored with ``scheduler``.
    resume: go on with the runs missing from an interrupted campaign in
        ``out_dir`` (which must be the same campaign: same file content, base
        scenario, runs and seed, made by the same quad-drake version and git
        revision); without it, ``out_dir`` must not hold one.
    scheduler: address of a Dask scheduler (``distributed`` must be installed).
    progress: a progress bar with ETA on stderr (tqdm).
    Writes ``runs.csv``, ``campaign.json`` and the summary files
    (quad_drake.campaign.summary.write_summary). Raises CampaignInterrupted on
    Ctrl-C (every finished row is kept) and CampaignError when it cannot go on.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise CampaignError(f"workers = {workers!r}: must be an integer >= 1")
    with contextlib.ExitStack() as stack:
        # Connect first: a cluster that cannot be reached leaves out_dir untouched.
        client = None if scheduler is None else stack.enter_context(_dask_client(scheduler))
        return _run(
            campaign,
            Path(out_dir),
            workers=workers,
            resume=resume,
            client=client,
            progress=progress,
        )


def _run(
    campaign: Campaign, out: Path, *, workers: int, resume: bool, client, progress: bool
) -> CampaignResult:
    from tqdm import tqdm

    from quad_drake.campaign.summary import write_summary

    csv_path = out / CSV_NAME
    manifest = _manifest(campaign)
    rows = _prepare(manifest, out, resume)
    runs = campaign.config.runs
    # Lazy: runs may be a billion.
    size = campaign.config.batch_size if campaign.config.backend == "batched" else 1
    todo = batches(runs, size, rows)
    remaining = runs - sum(1 for i in rows if 0 <= i < runs)
    # Workers beyond the batches to fly would sit idle.
    workers = min(workers, max(1, -(-runs // size)))
    spec = RunSpec(config=campaign.config, scenario_yaml=campaign.scenario_yaml())
    counts = dict.fromkeys(OUTCOMES, 0)
    for line in rows.values():
        counts[parse_row(line)["outcome"]] += 1
    bar = None
    results = _rows(spec, todo, remaining, workers, client)
    try:  # from the first bar on: a signal once the bar shows is a resumable interruption
        bar = tqdm(
            total=runs,
            initial=len(rows),
            unit="run",
            desc="campaign",
            file=sys.stderr,
            disable=not progress,
            dynamic_ncols=True,
            smoothing=0.1,
        )
        bar.set_postfix(counts, refresh=False)
        with contextlib.closing(results):
            for row in results:
                if row["run"] in rows:  # flown again with its batch, already written
                    continue
                line = format_row(row)
                append_row(csv_path, line)
                rows[row["run"]] = line
                counts[row["outcome"]] += 1
                bar.set_postfix(counts, refresh=False)
                bar.update()
    except KeyboardInterrupt:
        # Counted on disk: Ctrl-C may land after a row's write and before ``rows`` has it.
        raise CampaignInterrupted(len(read_rows(csv_path)), runs, csv_path) from None
    except Exception as e:
        if isinstance(e, CampaignError):
            raise
        from quad_drake.signals import interruption_in

        interruption = interruption_in(e)
        if interruption is not None:  # a signal that came back wrapped (signals.interruption_in)
            raise CampaignInterrupted(len(read_rows(csv_path)), runs, csv_path) from interruption
        raise CampaignError(
            f"the campaign stopped after {len(rows)} of {runs} runs "
            f"({type(e).__name__}: {e}); the finished rows are in {csv_path}, and "
            f"resuming goes on from there"
        ) from e
    finally:
        if bar is not None:
            bar.close()
    write_rows(csv_path, rows)
    parsed = [parse_row(rows[i]) for i in sorted(rows)]
    summary, files = write_summary(
        out, parsed, campaign.config.success, provenance=manifest["provenance"]
    )
    files["csv"], files["manifest"] = csv_path, out / MANIFEST_NAME
    return CampaignResult(rows=parsed, summary=summary, files=files)
