"""A fuzzer over every input the command line reads: files and options.

Seeds are the bundled scenario, campaign and gains files, a vehicle parameters
file and every option of every subcommand (read off the argparse parser, so a
new option is fuzzed without touching this file). A case mutates one seed:

- a field (of the file, or of the schema where the file leaves it out) set to
  a wrong type, NaN, +-inf, a negative number, zero, 1e300, an empty value or
  a list of the wrong length; an unknown key; a missing key;
- the file itself: not text, not YAML, not a mapping, not a regular file
  (a folder, a FIFO, a device), empty, larger than any config, or text that a
  strict YAML reader calls ambiguous (a key twice, an alias, a tag, ``yes``,
  ``0755``, ``1:30``, ``1_000``, a date);
- an option: given a wrong or extreme value, or given where it does not apply.

Each case runs ``quad_drake.cli.main`` in this process with the long work
(flying, planning, linearizing, tuning, a campaign, the diagram) replaced by a
gate that records what it was asked to do and stops. The oracle:

- ``error``: exit 2 and exactly one line on stderr, which names the file by
  the path given on the command line (for a file case) and the field or the
  option; nothing ran past the gate;
- ``valid``: the gate was reached, and what it was given holds the mutated
  value (no silent fallback to a default), and an option changed what the
  gate was given (an option that changes nothing is ignored).

Anything else is a finding: a traceback or internal error (exit 70), an
error of several lines or naming neither file nor field, an exit code other
than 0 and 2, a case that runs past the hang guard, a silent fallback, an
ignored option. Run ``python tests/fuzz_inputs.py --cases 20000`` for a long
run; tests/test_fuzz_inputs.py runs a bounded one with hypothesis.
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import dataclasses
import io
import json
import math
import os
import random
import signal
import stat
import sys
import tempfile
import time
import typing
from collections import Counter
from pathlib import Path

import yaml

#: A case that has not ended after this long is a hang (a guard, not a timing).
HANG_GUARD_S = 120.0

#: Replacement values for a field, by what they probe.
VALUE_MUTATIONS = {
    "nan": math.nan,
    "inf": math.inf,
    "-inf": -math.inf,
    "negative": -1.0,
    "zero": 0,
    "huge": 1e300,
    "-huge": -1e300,
    "large": 1e9,
    "string": "abc",
    "true": True,
    "null": None,
    "empty_list": [],
    "empty_map": {},
    "empty_string": "",
    "list": [1.0, 2.0],
    "map": {"a": 1},
    "big_int": 10**12,
    "negative_int": -3,
}

#: Plain YAML values that YAML 1.1 and 1.2 read differently (written unquoted).
AMBIGUOUS_TEXTS = (
    "yes",
    "no",
    "on",
    "off",
    "y",
    "0755",
    "1:30",
    "1_000",
    "2020-01-01",
    "0x1F",
    "0o17",
)

#: File-level mutations (the whole file replaced, or the path made something else).
FILE_MUTATIONS = (
    "binary",
    "not_yaml",
    "list",
    "scalar",
    "empty",
    "folder",
    "fifo",
    "device",
    "huge",
    "duplicate_key",
    "alias",
    "tag",
    "deep",
    "missing_file",
    "bom_and_nul",
    "tabs",
)

#: Options whose effect comes after the long work (output format or outputs only):
#: the gate cannot see them, so "changed nothing before the gate" is not "ignored".
AFTER_THE_GATE = {
    ("linearize", "--json"),
    ("plan", "--json"),
    ("campaign", "--no-progress"),
    ("fly", "--meshcat"),
    ("plan", "--out"),
    ("fly", "--out"),
    ("tune", "--out"),
    ("fly", "--no-replay"),
}


class _Gate(BaseException):
    """Raised in place of the long work; carries what it was asked to do."""

    def __init__(self, what: str, payload):
        super().__init__(what)
        self.what = what
        self.payload = payload


class _Hang(BaseException):
    pass


class _FakeMeshcat:
    """Stands for the Meshcat server (no port opened for a case)."""

    def web_url(self) -> str:
        return "http://localhost:7000"


# --- seeds -----------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Seed:
    """A file the program reads, its schema and the commands that read it."""

    name: str
    text: str
    schema: object  # the dataclass it loads into
    commands: tuple  # argv templates; "{file}" and "{out}" are filled in
    effective: str  # how to reach the loaded object in the gate's payload


def seeds() -> list[Seed]:
    from pydrake.common.yaml import yaml_dump_typed

    from quad_drake.campaign.config import CampaignConfig
    from quad_drake.controller.gains import BacksteppingGains
    from quad_drake.params import QuadrotorParams
    from quad_drake.scenario import Scenario, bundled_scenario_names, bundled_scenario_path
    from quad_drake.tuning.output import SHIPPED_GAINS_PATH

    out = []
    for name in bundled_scenario_names():
        path = bundled_scenario_path(name)
        if name.startswith("campaign"):
            # The campaign names its base scenario; a copy in the case folder keeps it.
            out.append(
                Seed(
                    name,
                    path.read_text(),
                    CampaignConfig,
                    (("campaign", "{file}", "--out", "{out}", "--runs", "2"),),
                    "campaign.config",
                )
            )
            continue
        out.append(
            Seed(
                name,
                path.read_text(),
                Scenario,
                (
                    ("fly", "{file}", "--out", "{out}", "--no-replay"),
                    ("plan", "{file}"),
                    ("diagram", "{file}", "--out", "{out}"),
                ),
                "scenario",
            )
        )
    out.append(
        Seed(
            "tuned_gains",
            Path(SHIPPED_GAINS_PATH).read_text(),
            BacksteppingGains,
            (
                ("fly", "--gains", "{file}", "--out", "{out}", "--no-replay"),
                ("linearize", "--closed-loop", "--gains", "{file}"),
            ),
            "gains",
        )
    )
    out.append(
        Seed(
            "params",
            yaml_dump_typed(QuadrotorParams()),
            QuadrotorParams,
            (
                ("linearize", "--params", "{file}"),
                ("linearize", "--closed-loop", "--params", "{file}"),
            ),
            "params",
        )
    )
    return out


# --- the schema's fields ---------------------------------------------------------------


def _field_types(schema):
    from quad_drake.config import _field_types as types

    return types(schema)


def field_paths(schema, data, prefix: str = "") -> list[tuple[str, object]]:
    """Every field path of ``schema`` (with the file's list entries), with its type."""
    out = []
    types = _field_types(schema) or {}
    data = data if isinstance(data, dict) else {}
    for name, kind in types.items():
        path = f"{prefix}.{name}" if prefix else name
        out.append((path, kind))
        inner = _unoptional(kind)
        if _field_types(inner):
            out += field_paths(inner, data.get(name), path)
        elif typing.get_origin(inner) is list:
            (item,) = typing.get_args(inner) or (object,)
            value = data.get(name)
            if isinstance(value, list):
                for i, entry in enumerate(value[:3]):
                    out.append((f"{path}[{i}]", item))
                    if _field_types(item):
                        out += field_paths(item, entry, f"{path}[{i}]")
    return out


def _unoptional(kind):
    args = [a for a in typing.get_args(kind) if a is not type(None)]
    if typing.get_origin(kind) is typing.Union and len(args) == 1:
        return args[0]
    return kind


def _split(path: str) -> list:
    keys = []
    for part in path.split("."):
        while "[" in part:
            head, rest = part.split("[", 1)
            if head:
                keys.append(head)
            index, part = rest.split("]", 1)
            keys.append(int(index))
        if part:
            keys.append(part)
    return keys


_MISSING = object()


def set_path(data: dict, path: str, value) -> dict:
    """A copy of ``data`` with ``path`` set (``_MISSING``: removed); creates mappings."""
    data = copy.deepcopy(data)
    keys = _split(path)
    node = data
    for key in keys[:-1]:
        if isinstance(key, int):
            node = node[key]
        else:
            if not isinstance(node.get(key), (dict, list)):
                node[key] = {}
            node = node[key]
    last = keys[-1]
    if value is _MISSING:
        if isinstance(last, int):
            del node[last]
        else:
            node.pop(last, None)
    else:
        node[last] = value
    return data


def get_path(obj, path: str):
    """``path`` of a loaded dataclass tree (attributes and list indices)."""
    for key in _split(path):
        obj = obj[key] if isinstance(key, int) else getattr(obj, key)
    return obj


def _same(expected, actual) -> bool:
    if isinstance(expected, dict):  # a block as written: each field it gives
        return all(
            _same(v, actual.get(k) if isinstance(actual, dict) else getattr(actual, k, _MISSING))
            for k, v in expected.items()
        )
    if isinstance(expected, (list, tuple)):
        actual = (
            list(actual) if hasattr(actual, "__len__") and not isinstance(actual, str) else actual
        )
        return (
            isinstance(actual, list)
            and len(actual) == len(expected)
            and all(_same(e, a) for e, a in zip(expected, actual))
        )
    if isinstance(expected, bool) or isinstance(actual, bool):
        return type(expected) is type(actual) and expected == actual
    if isinstance(expected, (int, float)) and isinstance(actual, (int, float)):
        return (math.isnan(expected) and math.isnan(actual)) or expected == actual
    return expected == actual


# --- cases -----------------------------------------------------------------------------


@dataclasses.dataclass
class Case:
    """One fuzz case: the argv to run, the files to make, and what it probes."""

    label: str
    argv: list[str]
    seed: Seed | None = None
    file_text: str | bytes | None = None  # the mutated file (None: the seed's, unchanged)
    file_kind: str = "file"  # or folder, fifo, device, missing
    path: str | None = None  # the mutated field
    value: object = _MISSING  # the value set there (_MISSING: removed, or not a value case)
    option: str | None = None  # the mutated option
    baseline: list[str] | None = None  # the same argv without the option


def _dump(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def draw_case(pick, seed_list: list[Seed]) -> Case:
    """A case; ``pick(options)`` chooses one of a list (random.choice or hypothesis)."""
    family = pick(
        ("field", "field", "field", "unknown_key", "file", "ambiguous", "option", "option")
    )
    if family == "option":
        return _option_case(pick, seed_list)
    seed = pick(seed_list)
    command = list(pick(seed.commands))
    from quad_drake.config import parse_yaml

    data = parse_yaml(seed.text) or {}
    if family == "file":
        kind = pick(FILE_MUTATIONS)
        return _file_case(kind, seed, command, data)
    paths = field_paths(seed.schema, data)
    path, kind = pick(paths)
    if family == "unknown_key":
        parent = path.rsplit(".", 1)[0] if "." in path else ""
        target = f"{parent}.no_such_field" if parent else "no_such_field"
        mutated = set_path(data, target, 1.0)
        return Case(f"unknown key {target}", command, seed, _dump(mutated), path=target)
    if family == "ambiguous":
        text = pick(AMBIGUOUS_TEXTS)
        marker = "QUAD_DRAKE_FUZZ_MARKER"
        mutated = _dump(set_path(data, path, marker)).replace(marker, text)
        return Case(f"ambiguous {path} = {text}", command, seed, mutated, path=path)
    name = pick(tuple(VALUE_MUTATIONS) + ("missing", "short_list", "long_list"))
    current = _lookup(data, path)
    if name == "missing":
        value = _MISSING
    elif name in ("short_list", "long_list"):
        base = current if isinstance(current, list) else [0.0, 0.0, 0.0]
        value = base[:-1] if name == "short_list" else base + [0.0]
    else:
        value = VALUE_MUTATIONS[name]
    mutated = set_path(data, path, value)
    return Case(f"{path} = {name}", command, seed, _dump(mutated), path=path, value=value)


def _lookup(data, path):
    try:
        for key in _split(path):
            data = data[key]
        return data
    except (KeyError, IndexError, TypeError):
        return None


def _file_case(kind: str, seed: Seed, command: list, data: dict) -> Case:
    text = {
        "binary": bytes(range(256)) * 4,
        "not_yaml": "world: {bounds: [1, 2\n  ]]: : :\n",
        "list": "- world\n- start\n",
        "scalar": "just some words\n",
        "empty": "",
        "huge": None,  # made when the case runs
        "duplicate_key": seed.text + "\n" + seed.text.split("\n", 1)[0] + "\n"
        if not seed.text.startswith("#")
        else _dump(data) + _dump({next(iter(data)): data[next(iter(data))]}),
        "alias": _dump({**data, "_anchor": None})
        .replace("_anchor: null", "")
        .replace(f"{next(iter(data))}:", f"{next(iter(data))}: &a", 1)
        + "\nx: *a\n",
        "tag": _dump(data).replace(
            f"{next(iter(data))}:", f"{next(iter(data))}: !!python/object:os.system", 1
        ),
        "deep": "world: " + "[" * 600 + "]" * 600 + "\n",
        "bom_and_nul": "\ufeff" + _dump(data) + "\x00\n",
        "tabs": "\t" + _dump(data).replace("\n", "\n\t"),
    }.get(kind)
    file_kind = kind if kind in ("folder", "fifo", "device", "missing_file") else "file"
    return Case(f"file {kind}", command, seed, text, file_kind=file_kind)


def _parser():
    from quad_drake.cli import _build_parser

    return _build_parser()


def _subcommands(parser) -> dict:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


#: A valid argv to start each command's option cases from.
BASE_ARGV = {
    "fly": ["fly", "--out", "{out}", "--no-replay"],
    "plan": ["plan"],
    "diagram": ["diagram", "--out", "{out}"],
    "linearize": ["linearize"],
    "tune": ["tune", "--out", "{out}/gains.yaml"],
    "campaign": ["campaign", "--out", "{out}", "--runs", "2"],
}


def option_values(action) -> list[str]:
    """Values to give an option, from its argparse definition."""
    if action.nargs == 0:
        return [None]
    if action.choices:
        return [*map(str, action.choices), "bogus", ""]
    if action.type is float:
        return ["nan", "inf", "-inf", "-1", "0", "1e300", "1e-300", "abc", "", "3e-5", "0.5"]
    if action.type is int:
        return ["-1", "0", "1", "7", "1000000000", "1e3", "x", ""]
    return [
        "{missing}",
        "{folder}",
        "{fifo}",
        "{empty}",
        "/dev/null",
        "",
        "tuned",
        "{params}",
        "paper_forest_motor_lag",
        "tcp://127.0.0.1:1",
        "{out}/sub",
        "/proc/x",
        "/sys/x",
    ]


def _option_case(pick, seed_list) -> Case:
    subs = _subcommands(_parser())
    command = pick(sorted(subs))
    actions = [
        a
        for a in subs[command]._actions
        if a.option_strings and not isinstance(a, argparse._HelpAction)
    ]
    chosen = []
    for _ in range(pick((1, 1, 1, 2, 3))):
        action = pick(actions)
        chosen.append((action, pick(option_values(action))))
    base = list(BASE_ARGV[command])
    argv = list(base)
    for action, value in chosen:
        flag = action.option_strings[-1]
        if flag in argv:  # the base's own option: replace its value
            i = argv.index(flag)
            del argv[i : i + (1 if action.nargs == 0 else 2)]
        argv += [flag] if value is None else [flag, value]
    flags = " ".join(a.option_strings[-1] + ("" if v is None else f" {v!r}") for a, v in chosen)
    last = chosen[-1][0].option_strings[-1]
    baseline = _without(argv, last, chosen[-1][0].nargs == 0)
    return Case(f"{command} {flags}", argv, option=last, baseline=baseline)


def _without(argv, flag, is_flag) -> list[str]:
    out, skip = [], 0
    for word in argv:
        if skip:
            skip -= 1
            continue
        if word == flag:
            skip = 0 if is_flag else 1
            continue
        out.append(word)
    return out


# --- running a case --------------------------------------------------------------------


@contextlib.contextmanager
def gated():
    """Replaces the long work by _Gate; restores everything afterwards."""
    from quad_drake import analysis, cli, mission
    from quad_drake.campaign import runner
    from quad_drake.tuning import optimize

    def gate(what, keep):
        def stop(*args, **kwargs):
            raise _Gate(what, keep(*args, **kwargs))

        return stop

    patches = [
        (
            mission,
            "fly",
            gate(
                "fly",
                lambda scenario, **kw: {
                    "scenario": scenario,
                    "replay": kw.get("meshcat") is not None,
                },
            ),
        ),
        (mission, "plan_mission", gate("plan", lambda scenario, **kw: {"scenario": scenario})),
        (
            mission,
            "write_mission_graphs",
            gate("diagram", lambda scenario, out, **kw: {"scenario": scenario, "out": str(out)}),
        ),
        (analysis, "closed_loop_data", gate("linearize", lambda **kw: dict(kw))),
        (
            analysis,
            "linearize_plant_at_hover",
            gate("linearize", lambda params, **kw: {"params": params, **kw}),
        ),
        (
            runner,
            "run_campaign",
            gate(
                "campaign",
                lambda campaign, out, **kw: {"campaign": campaign, "out": str(out), **kw},
            ),
        ),
        (optimize, "tune_gains", gate("tune", lambda config, **kw: {"config": config})),
        (cli, "_meshcat", lambda: _FakeMeshcat()),
    ]
    saved = [(m, n, getattr(m, n)) for m, n, _ in patches]
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        for module, name, value in patches:
            setattr(module, name, value)
        yield
    finally:
        for module, name, value in saved:
            setattr(module, name, value)
        for s, h in handlers.items():
            signal.signal(s, h)


@dataclasses.dataclass
class Result:
    outcome: str  # error, valid, or a finding: traceback, unclear, silent, ignored, hang, exit
    detail: str
    seconds: float


def _make_places(root: Path) -> dict:
    places = {
        "out": str(root / "out"),
        "missing": str(root / "no_such_file.yaml"),
        "folder": str(root / "a_folder"),
        "fifo": str(root / "a_fifo"),
        "empty": str(root / "empty.yaml"),
        "params": "",
    }
    os.makedirs(places["folder"], exist_ok=True)
    if not os.path.exists(places["fifo"]):
        os.mkfifo(places["fifo"])
    Path(places["empty"]).write_text("")
    places["params"] = str(root / "heavier.yaml")  # a valid vehicle file that differs
    Path(places["params"]).write_text("mass: 0.6\n")
    return places


def _fill(argv, places, file) -> list[str]:
    return [w.replace("{file}", file or "").format(**places) if "{" in w else w for w in argv]


def _write_case_file(case: Case, root: Path) -> str | None:
    """Makes the case's file in ``root``; returns its path as given on the command line."""
    if case.seed is None:
        return None
    if case.seed.schema.__name__ == "CampaignConfig":
        _copy_campaign_scenarios(case.seed, root)
    name = f"{case.seed.name}.yaml"
    path = root / name
    with contextlib.suppress(FileNotFoundError):
        if path.is_dir() and not path.is_symlink():
            os.rmdir(path)
        else:
            path.unlink()
    if case.file_kind == "folder":
        path.mkdir()
    elif case.file_kind == "fifo":
        os.mkfifo(path)
    elif case.file_kind == "device":
        os.symlink("/dev/zero", path)
    elif case.file_kind == "missing_file":
        pass
    elif case.label == "file huge":
        with open(path, "wb") as f:
            f.write(b"# padding\n" * (17 * 2**20 // 10 + 1))
    else:
        text = case.seed.text if case.file_text is None else case.file_text
        path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    return name  # relative: the case runs in root, as a user types it


def _copy_campaign_scenarios(seed: Seed, root: Path) -> None:
    from quad_drake.scenario import bundled_scenario_names, bundled_scenario_path

    for name in bundled_scenario_names():
        target = root / f"{name}.yaml"
        if not name.startswith("campaign") and not target.exists():
            target.write_text(bundled_scenario_path(name).read_text())


def run_argv(argv: list[str]) -> tuple[int, str, str, _Gate | None, float]:
    """Runs the CLI in this process with the gate; (exit code, stdout, stderr, gate, s)."""
    from quad_drake import cli

    out, err = io.StringIO(), io.StringIO()
    reached = None

    def on_alarm(signum, frame):
        raise _Hang()

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_GUARD_S)
    start = time.perf_counter()
    try:
        with gated(), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = cli.main(argv)
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
            except _Gate as g:  # a BaseException: it passes main's nets
                reached, code = g, 0
    except _Hang:
        code = "hang"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return code, out.getvalue(), err.getvalue(), reached, time.perf_counter() - start


def run_case(case: Case, root: Path) -> Result:
    """Runs ``case`` in the folder ``root`` (made fresh by the caller) and judges it."""
    places = _make_places(root)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        file = _write_case_file(case, root)
        argv = _fill(case.argv, places, file)
        code, stdout, stderr, gate, seconds = run_argv(argv)
        verdict = judge(case, argv, file, code, stderr, gate)
        if verdict.outcome == "valid" and case.option is not None and case.baseline is not None:
            verdict = _check_not_ignored(case, places, gate, stderr)
        return Result(verdict.outcome, verdict.detail, seconds)
    finally:
        os.chdir(cwd)


def judge(case: Case, argv, file, code, stderr: str, gate) -> Result:
    shown = " ".join(argv)
    if code == "hang":
        return Result("hang", f"{shown}: no end after {HANG_GUARD_S:g} s", 0)
    lines = [line for line in stderr.splitlines() if line.strip()]
    if "Traceback" in stderr or code == 70:
        return Result("traceback", f"{shown}: {stderr.strip()[-300:]}", 0)
    if gate is not None:
        return _check_reflected(case, gate, shown)
    if code == 0:
        return Result("valid", shown, 0)
    if code != 2:
        return Result("exit", f"{shown}: exit {code}: {stderr.strip()[-300:]}", 0)
    errors = [line for line in lines if ": error: " in line]
    if len(errors) != 1 or errors[0] != lines[-1]:
        return Result("unclear", f"{shown}: not one error line: {stderr.strip()[-300:]}", 0)
    message = errors[0]
    names = _names_expected(case, file)
    if not any(all(n in message for n in group) for group in names):
        return Result("unclear", f"{shown}: the error names none of {names}: {message}", 0)
    return Result("error", message, 0)


def _names_expected(case: Case, file) -> list[tuple[str, ...]]:
    """Groups of words the error must hold (any one group, all of its words)."""
    if case.option is not None:
        flags = [w for w in case.argv if w.startswith("--")]
        return (
            [(f,) for f in flags]
            + [(w,) for w in case.argv if w.endswith(".yaml")]
            + [("argument",)]
        )
    if case.path is None:
        return [(file,)]
    keys = [k for k in _split(case.path) if isinstance(k, str)]
    return [(file, k) for k in keys]


def _effective(case: Case, gate: _Gate):
    payload = gate.payload
    where = case.seed.effective
    if where == "scenario":
        return payload.get("scenario")
    if where == "campaign.config":
        return payload["campaign"].config if "campaign" in payload else None
    if where == "gains":
        if "scenario" in payload:
            return payload["scenario"].controller
        return _gains_from(payload)
    if where == "params":
        return payload.get("params")
    return None


def _gains_from(payload):
    return payload.get("gains")


def _check_reflected(case: Case, gate: _Gate, shown: str) -> Result:
    """A valid case's mutated value must be what the gate was given."""
    if case.path is None or case.value is _MISSING or case.seed is None:
        if case.path is not None and case.label.startswith(("unknown key", "ambiguous")):
            return Result("silent", f"{shown}: {case.label} was accepted", 0)
        return Result("valid", shown, 0)
    obj = _effective(case, gate)
    if obj is None:
        return Result("valid", shown, 0)
    try:
        actual = get_path(obj, case.path)
    except (AttributeError, IndexError, KeyError, TypeError):
        return Result("silent", f"{shown}: {case.path} set but not found in the loaded config", 0)
    if not _same(case.value, actual):
        return Result(
            "silent",
            f"{shown}: {case.path} = {case.value!r} was accepted, but the run got {actual!r}",
            0,
        )
    return Result("valid", shown, 0)


def _fingerprint(gate: _Gate, stderr: str) -> str:
    from pydrake.common.yaml import yaml_dump_typed

    def plain(value):
        if dataclasses.is_dataclass(value) or hasattr(type(value), "__fields__"):
            try:
                return yaml_dump_typed(value)
            except Exception:  # not every config dumps (e.g. a campaign)
                return repr(value)
        if isinstance(value, dict):
            return {k: plain(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        return repr(value)

    return json.dumps(
        {
            "what": gate.what,
            "payload": plain(gate.payload),
            "said": [line for line in stderr.splitlines() if not line.startswith("  ")],
        },
        sort_keys=True,
        default=repr,
    )


def _option_tables() -> dict:
    """The options each command maps onto scenario fields (quad_drake.options)."""
    from quad_drake import cli
    from quad_drake.planning import cli as plan_cli

    return {"fly": cli._FLY_OPTIONS, "plan": plan_cli._PLAN_OPTIONS}


def _check_option_reflected(case: Case, argv, gate: _Gate) -> Result | None:
    """An option that sets a scenario field: the run got the value as parsed.

    None for an option that sets no field of the table (judged by its effect).
    """
    table = _option_tables().get(case.argv[0], {})
    action = _action(case.argv[0], case.option)
    if action.dest not in table or "scenario" not in gate.payload:
        return None
    i = len(argv) - 1 - argv[::-1].index(case.option)
    value = True if action.nargs == 0 else (action.type or str)(argv[i + 1])
    actual = get_path(gate.payload["scenario"], table[action.dest])
    if not _same(value, actual):
        return Result(
            "ignored",
            f"{' '.join(argv)}: {case.option} {value!r} gave {table[action.dest]} = {actual!r}",
            0,
        )
    return Result("valid", " ".join(argv), 0)


def _check_not_ignored(case: Case, places: dict, gate: _Gate, stderr: str) -> Result:
    """A valid option must change what the gate gets (or the option is ignored)."""
    command = case.argv[0]
    if gate is not None:
        applied = _check_option_reflected(case, _fill(case.argv, places, None), gate)
        if applied is not None:  # a field's option: its value is in the field, or not
            return applied
    if (command, case.option) in AFTER_THE_GATE:
        return Result("valid", " ".join(case.argv), 0)
    if gate is None:  # it ran to its end without long work (e.g. --write-scenario)
        return Result("valid", " ".join(case.argv), 0)
    base = _fill(case.baseline, places, None)
    code, _, base_err, base_gate, _ = run_argv(base)
    if base_gate is None:  # without the option the run is invalid: the option applied
        return Result("valid", " ".join(case.argv), 0)
    if _fingerprint(gate, stderr) != _fingerprint(base_gate, base_err):
        return Result("valid", " ".join(case.argv), 0)
    # The same as without it: either its value is the default, or it is ignored. Try
    # every other valid value of the option: if none changes anything, it is ignored.
    action = _action(command, case.option)
    for value in option_values(action):
        argv = case.baseline + ([case.option] if value is None else [case.option, value])
        code, _, err, other, _ = run_argv(_fill(argv, places, None))
        if other is not None and _fingerprint(other, err) != _fingerprint(base_gate, base_err):
            return Result("valid", " ".join(case.argv), 0)
    return Result(
        "ignored",
        f"{' '.join(case.argv)}: {case.option} changes nothing (with any value) before the work",
        0,
    )


def _action(command, flag):
    sub = _subcommands(_parser())[command]
    return next(a for a in sub._actions if flag in a.option_strings)


FINDINGS = ("traceback", "unclear", "silent", "ignored", "hang", "exit")


def run_for_real(case: Case, root: Path, guard_s: float = 600.0) -> Result:
    """Runs a valid case's command for real, in a subprocess: no traceback, no silence.

    The oracle: exit 0, or 2/3 with one error line last; no traceback. The
    longest stretch without a line of output is reported in the detail (a
    measurement; the guard only ends a run that never ends).
    """
    import subprocess
    import threading

    places = _make_places(root)
    file = _write_case_file(case, root)
    argv = _fill(case.argv, places, file)
    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "quad_drake.cli", *argv],
        cwd=root,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    lines, stamps = [], [start]
    timer = threading.Timer(guard_s, proc.kill)
    timer.start()
    try:
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            stamps.append(time.perf_counter())
        code = proc.wait()
    finally:
        timer.cancel()
    stamps.append(time.perf_counter())
    silence = max(b - a for a, b in zip(stamps, stamps[1:]))
    shown = f"{' '.join(argv)} (longest silence {silence:.1f} s)"
    text = "\n".join(lines)
    if code < 0:
        return Result("hang", f"{shown}: killed after {guard_s:g} s", silence)
    if "Traceback" in text or code == 70:
        return Result("traceback", f"{shown}: {text[-300:]}", silence)
    if code not in (0, 2, 3):
        return Result("exit", f"{shown}: exit {code}: {text[-300:]}", silence)
    if code in (2, 3) and ": error: " not in (lines[-1] if lines else ""):
        return Result("unclear", f"{shown}: exit {code} without an error line last", silence)
    return Result("valid" if code == 0 else "error", shown, silence)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--show", type=int, default=30, help="findings to print")
    parser.add_argument("--json", metavar="FILE", help="write the counts as JSON")
    parser.add_argument(
        "--real-every",
        type=int,
        default=0,
        metavar="N",
        help="also run every N-th valid fly/plan file case for real "
        "(a subprocess), to find what only the long work shows",
    )
    args = parser.parse_args(argv)
    import logging

    logging.getLogger("drake").setLevel(logging.WARNING)
    rng = random.Random(args.seed)
    seed_list = seeds()
    counts, findings, slowest = Counter(), [], (0.0, "")
    real_counts, valid_files, longest_silence = Counter(), 0, (0.0, "")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.cases):
            case = draw_case(rng.choice, seed_list)
            root = Path(tmp) / f"case{i}"
            root.mkdir()
            result = run_case(case, root)
            _remove(root)
            if (
                args.real_every
                and result.outcome == "valid"
                and case.seed is not None
                and case.argv[0] in ("fly", "plan")
            ):
                valid_files += 1
                if valid_files % args.real_every == 0:
                    root.mkdir()
                    real = run_for_real(case, root)
                    _remove(root)
                    real_counts[real.outcome] += 1
                    longest_silence = max(longest_silence, (real.seconds, real.detail))
                    if real.outcome in FINDINGS:
                        findings.append(f"[real {real.outcome}] {case.label}: {real.detail}")
            counts[result.outcome] += 1
            if result.seconds > slowest[0]:
                slowest = (result.seconds, case.label)
            if result.outcome in FINDINGS:
                findings.append(f"[{result.outcome}] {case.label}: {result.detail}")
                print(findings[-1], file=sys.stderr, flush=True)
            if (i + 1) % 500 == 0:
                print(f"{i + 1} cases, {dict(counts)}", file=sys.stderr, flush=True)
    wall = time.perf_counter() - start
    print(
        f"{args.cases} cases (seed {args.seed}) in {wall:.0f} s: "
        + ", ".join(f"{k} {counts[k]}" for k in ("error", "valid", *FINDINGS))
    )
    print(f"slowest case: {slowest[0]:.2f} s ({slowest[1]})")
    if args.real_every:
        print(
            f"run for real: {sum(real_counts.values())} valid cases: "
            + ", ".join(f"{k} {real_counts[k]}" for k in ("error", "valid", *FINDINGS))
        )
        print(f"longest silence of a real run: {longest_silence[0]:.1f} s ({longest_silence[1]})")
    for line in findings[: args.show]:
        print(line)
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                {
                    "cases": args.cases,
                    "seed": args.seed,
                    "counts": dict(counts),
                    "wall_s": wall,
                    "slowest_s": slowest[0],
                    "real_counts": dict(real_counts),
                    "longest_silence_s": longest_silence[0],
                    "findings": findings,
                },
                indent=2,
            )
        )
    return 1 if findings else 0


def _remove(root: Path) -> None:
    import shutil

    for p in root.rglob("*"):
        with contextlib.suppress(OSError):
            if stat.S_ISFIFO(p.lstat().st_mode):
                p.unlink()
    shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
