"""The campaign's files: ``runs.csv``, one row per finished run, and ``campaign.json``.

Columns: ``run`` (0-based index), ``seed`` (the run seed, see
quad_drake.campaign.draw), ``outcome`` (one of OUTCOMES: ``ok``, ``failed``,
``no_path``, the forest has no path, or ``invalid_config``, the drawn values
do not make a valid scenario), ``success``, ``collision``, ``min_clearance_m``
(beyond the vehicle radius, along the flown path), ``max_error_m`` and
``final_error_m`` (|p - p_d| at its largest, |p - goal| at the end),
``max_tilt_deg``, ``saturation_time_s`` (time with a rotor at a speed limit:
the saturated fraction of the log samples times the simulated time),
``wall_time_s`` (draw + plan + fly) and ``failure_reason`` (empty on success;
see quad_drake.campaign.runner). The flight's columns are empty when it did
not finish.

Rows are appended (and fsynced) as runs finish, in completion order, so an
interrupted campaign keeps every finished row; a resumed or finished campaign
rewrites the file atomically in run order. Values are written exactly:
floats as ``repr`` (the shortest string that reads back to the same double),
booleans as ``true``/``false``, missing values empty. Two campaigns with the
same fingerprint therefore write the same bytes, except ``wall_time_s``.

``campaign.json`` holds the campaign's fingerprint (configuration and base
scenario), seed and number of runs, and its provenance (what flies, the
quad-drake version and git revision; quad_drake.provenance); ``--resume``
refuses a directory made by another version or whose fingerprint differs.
"""

import csv
import io
import json
import os
from pathlib import Path

from quad_drake.atomic import write_text_atomic
from quad_drake.config import ConfigError

__all__ = [
    "COLUMNS",
    "OUTCOMES",
    "CSV_NAME",
    "MANIFEST_NAME",
    "format_row",
    "parse_row",
    "read_rows",
    "append_row",
    "write_rows",
    "read_manifest",
    "write_manifest",
]

#: The CSV columns, in order (lengths m, angles deg, times s).
COLUMNS = (
    "run",
    "seed",
    "outcome",
    "success",
    "collision",
    "min_clearance_m",
    "max_error_m",
    "final_error_m",
    "max_tilt_deg",
    "saturation_time_s",
    "wall_time_s",
    "flight_time_s",
    "flight_time_ratio",
    "replans",
    "replan_time_p99_s",
    "failure_reason",
)
#: Columns only some runs fill (planner.kind online: the last three); empty otherwise.
OPTIONAL = ("flight_time_s", "flight_time_ratio", "replans", "replan_time_p99_s")
#: A run's outcomes: flown and a success, flown and a failure, not flown for want of a
#: path, not flown because its drawn scenario is invalid.
OUTCOMES = ("ok", "failed", "no_path", "invalid_config")
_INT = ("run", "seed", "replans")
_BOOL = ("success", "collision")
_TEXT = ("outcome", "failure_reason")
CSV_NAME = "runs.csv"
MANIFEST_NAME = "campaign.json"


def _format(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return " ".join(value.split())  # one physical line per row
    return repr(float(value))


def format_row(row: dict) -> str:
    """One CSV line (with its newline) for a row dict with the keys COLUMNS."""
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(
        [_format(row[c] if c not in OPTIONAL else row.get(c)) for c in COLUMNS]
    )
    return buffer.getvalue()


def _header() -> str:
    return ",".join(COLUMNS) + "\n"


def parse_row(line: str) -> dict:
    """The row dict of one CSV line (None for empty values)."""
    [values] = list(csv.reader([line]))
    if len(values) != len(COLUMNS):
        raise ValueError(f"expected {len(COLUMNS)} values, got {len(values)}")
    row: dict[str, object] = {}
    for key, text in zip(COLUMNS, values):
        if key == "outcome" and text not in OUTCOMES:
            raise ValueError(f"outcome = {text!r}: expected one of {', '.join(OUTCOMES)}")
        if key in _TEXT:
            row[key] = text
        elif text == "":
            row[key] = None
        elif key in _INT:
            row[key] = int(text)
        elif key in _BOOL:
            if text not in ("true", "false"):
                raise ValueError(f"{key} = {text!r}: expected true or false")
            row[key] = text == "true"
        else:
            row[key] = float(text)
    return row


def read_rows(path) -> dict[int, str]:
    """Run index -> CSV line of every complete row in ``path`` ({} if it does not exist).

    A last line without its newline (the process was killed while writing
    it) is dropped: that run is simply run again.
    """
    path = Path(path)
    if not path.exists():
        return {}
    text = path.read_text(encoding="utf-8")
    # The piece after the last newline is empty or a partial row.
    lines = [line + "\n" for line in text.split("\n")[:-1]]
    if not lines:
        return {}
    if lines[0] != _header():
        raise ConfigError(f"{path}: not a campaign CSV (its header is {lines[0].strip()!r})")
    rows = {}
    for number, line in enumerate(lines[1:], start=2):
        try:
            run = parse_row(line)["run"]
        except ValueError as e:
            raise ConfigError(f"{path}:{number}: malformed row: {e}") from None
        if run in rows:
            raise ConfigError(f"{path}:{number}: run {run} appears twice")
        rows[run] = line
    return rows


def append_row(path, line: str) -> None:
    """Appends one line and makes it durable before returning (a single write(2))."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        os.write(fd, line.encode("utf-8"))
        os.fsync(fd)
    finally:
        os.close(fd)


def write_rows(path, rows: dict[int, str]) -> None:
    """Rewrites ``path`` atomically: the header, then ``rows`` in run order."""
    write_text_atomic(path, _header() + "".join(rows[i] for i in sorted(rows)))


def read_manifest(out_dir) -> dict | None:
    """The campaign.json in ``out_dir``, or None if there is none."""
    path = Path(out_dir) / MANIFEST_NAME
    if not path.exists():
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise ConfigError(f"{path}: malformed JSON: {e}") from None


def write_manifest(out_dir, manifest: dict) -> None:
    write_text_atomic(Path(out_dir) / MANIFEST_NAME, json.dumps(manifest, indent=2) + "\n")
