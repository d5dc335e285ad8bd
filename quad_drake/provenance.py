"""What flew: the inputs, settings and code version that a run's outputs record.

``flight_provenance`` gives the ``provenance`` block of a flight's
metrics.json and ``campaign_provenance`` that of a campaign's campaign.json
and summary.json; ``provenance_rows`` prints either. Both hold:

* ``scenario`` (as the user gave it: a path or a bundled name) and
  ``scenario_file`` (the file it named);
* ``controller`` (the kind), ``gains`` (where its gains came from: a
  ``--gains`` file, a bundled set, the scenario's block or the defaults),
  ``backend`` and ``plant_model``; ``vehicle`` (the airframe of
  quad_drake.airframes it is, or "custom") and ``aero`` (aero.enabled);
* ``disturbances``: the names of those on (DISTURBANCES), [] for none;
* ``state_source``: what the controller reads its state from (state_source);
* ``package_version`` (installed quad-drake, None when not installed) and
  ``git``: {``revision``, ``dirty``} of the checkout the code was imported
  from, None when it is not a git checkout or git cannot tell.

Standard library only (no Drake import), so that any command can afford it.
"""

import contextlib
import dataclasses
import functools
import os
import signal
import subprocess
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "Sources",
    "DISTURBANCES",
    "GIT_TIMEOUT_S",
    "package_version",
    "git_revision",
    "code_version",
    "disturbances_on",
    "state_source",
    "gains_source",
    "flight_provenance",
    "campaign_provenance",
    "provenance_rows",
]

#: The disturbances a provenance names, in this order, and the Scenario block of each.
DISTURBANCES = {
    "wind": "wind",
    "gusts": "wind.gusts",
    "push": "push",
    "constant_disturbance": "disturbance",
    "sensor_noise": "sensor_noise",
    "model_error": "model_error",
    "motor_lag": "motor",
}

#: Longest wait [s] for one git command: a provenance never holds a run up for long.
GIT_TIMEOUT_S = 2.0

#: The folder holding the quad_drake package: a git checkout's work tree, or site-packages.
_PACKAGE_ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Sources:
    """Where a flight's inputs came from, as the user named them (None: not known)."""

    scenario: str | None = None  # the scenario as given: a path or a bundled name
    scenario_file: str | None = None  # the file it resolved to
    gains: str | None = None  # gains given apart from the scenario: "file g.yaml", "bundled tuned"


@functools.lru_cache(maxsize=1)
def package_version() -> str | None:
    """The installed quad-drake's version (importlib.metadata), None when not installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("quad-drake")
    except PackageNotFoundError:
        return None


def _git(root: Path, *args: str) -> str | None:
    """stdout of ``git -C root ARGS``, or None if git is missing, fails or takes too long."""
    # GIT_DIR and friends would point git at another repository than root's.
    env = {k: v for k, v in os.environ.items() if not k.startswith("GIT_")}
    env["GIT_OPTIONAL_LOCKS"] = "0"  # status must not take the index lock of a running git
    try:
        process = subprocess.Popen(
            ["git", "-C", str(root), *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            text=True,
            start_new_session=True,
        )
    except OSError:  # no git on PATH, or not executable
        return None
    try:
        out, _ = process.communicate(timeout=GIT_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        # The whole session: a child of git (a hook, a wrapper) would keep the pipe open.
        with contextlib.suppress(ProcessLookupError):  # it may have ended meanwhile
            os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        return None
    return out if process.returncode == 0 else None


def git_revision(root: str | os.PathLike | None = None) -> dict | None:
    """{"revision": commit SHA, "dirty": bool} of the git checkout at ``root``.

    root: a work tree's top folder (default: the one quad_drake was imported
    from). None when root has no ``.git`` (an installed package is not a
    checkout, even inside one), git is missing, or it does not answer within
    GIT_TIMEOUT_S; ``dirty`` (tracked files differ from the commit) is None
    when only the status timed out or failed.
    """
    root = _PACKAGE_ROOT if root is None else Path(root)
    if not (root / ".git").exists():  # a folder in a worktree has a .git file
        return None
    revision = _git(root, "rev-parse", "--verify", "--quiet", "HEAD")
    if revision is None or not revision.strip():
        return None
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    return {"revision": revision.strip(), "dirty": None if status is None else bool(status.strip())}


@functools.lru_cache(maxsize=1)
def code_version() -> tuple[str | None, dict | None]:
    """(package_version(), git_revision()) of the running code, computed once per process."""
    return package_version(), git_revision()


def disturbances_on(scenario) -> list[str]:
    """Names (DISTURBANCES keys) of the disturbances ``scenario`` flies with."""
    # The wind acts through the vehicle's aerodynamics (aero.enabled) or the block's drag.
    acts = scenario.wind.acts_on(scenario.simulated_vehicle)
    on = {
        "wind": acts and any(x != 0 for x in scenario.wind.mean_velocity),
        "gusts": acts and scenario.wind.gusts.is_active,
        "push": scenario.push.is_active,
        "constant_disturbance": any(x != 0 for x in scenario.disturbance.as_vector()),
        "sensor_noise": scenario.sensor_noise.is_active,
        "model_error": scenario.model_error.is_active,
        "motor_lag": scenario.motor.is_active,
    }
    return [name for name in DISTURBANCES if on[name]]


def _gains_block(scenario) -> tuple[str, object, object]:
    """(Scenario block, its value, its default) of the gains of the controller that flies."""
    if scenario.controller_kind == "lqr":
        from quad_drake.controller.lqr import LqrConfig

        return "lqr", scenario.lqr, LqrConfig()
    if scenario.controller_kind == "geometric":
        from quad_drake.controller.geometric import GeometricConfig

        return "geometric", scenario.geometric, GeometricConfig()
    from quad_drake.controller.gains import BacksteppingGains

    # paper_faithful switches the law, not the gains (metrics' "controller" reports it).
    return (
        "controller",
        dataclasses.replace(scenario.controller, paper_faithful=False),
        BacksteppingGains(),
    )


def gains_source(scenario, given: str | None = None) -> str:
    """Where the flying controller's gains came from: ``given`` (e.g. "file g.yaml"), else
    "scenario <block> block" or, when that block holds the default values, "defaults"."""
    if given is not None:
        return given
    block, value, default = _gains_block(scenario)
    return "defaults" if value == default else f"scenario {block} block"


def _version_fields() -> dict:
    version, git = code_version()
    return {"package_version": version, "git": git}


def flight_provenance(scenario, sources: Sources | None = None) -> dict:
    """The ``provenance`` of one flight of ``scenario`` (see the module docstring)."""
    sources = sources or Sources()
    return {
        "scenario": sources.scenario,
        "scenario_file": sources.scenario_file,
        "controller": scenario.controller_kind,
        "gains": gains_source(scenario, sources.gains),
        "backend": scenario.backend,
        "plant_model": scenario.plant_model,
        "vehicle": vehicle_name(scenario.vehicle),
        "aero": scenario.aero.enabled,
        "disturbances": disturbances_on(scenario),
        "state_source": state_source(scenario),
        **_version_fields(),
    }


def state_source(scenario) -> str:
    """What the controller reads its state from: "estimator (imu + mocap)", "sensor
    noise" (the true state plus the sensor_noise block's) or "true state"."""
    if scenario.estimator.enabled and scenario.estimator.feeds_controller:
        return "estimator (imu + mocap)"
    return "sensor noise" if scenario.sensor_noise.is_active else "true state"


def vehicle_name(params) -> str:
    """The airframe (quad_drake.airframes) ``params`` is, or "custom"."""
    from quad_drake.airframes import airframe_name

    return airframe_name(params) or "custom"


def _disturbance_of(path: str) -> str | None:
    """The DISTURBANCES name a dotted Scenario field path belongs to, or None."""
    best = None
    for name, block in DISTURBANCES.items():
        if (path == block or path.startswith(block + ".")) and (
            best is None or len(block) > len(DISTURBANCES[best])
        ):
            best = name
    return best


def campaign_provenance(campaign) -> dict:
    """The ``provenance`` of a campaign (quad_drake.campaign.Campaign).

    As flight_provenance for the base scenario with the campaign's fixed
    (``value:``) variations and backend applied, and: ``campaign_file``; ``varied``, the
    fields drawn per run; ``controller``, ``backend`` or ``plant_model`` is
    "varied" when drawn; ``disturbances`` also names those whose fields are
    drawn; ``gains`` names a ``copy:`` source and the gain fields varied.
    """
    import copy

    from quad_drake.campaign.fields import set_field

    config = campaign.config
    scenario = copy.deepcopy(campaign.scenario)
    scenario.backend = config.backend  # what the runs fly with, unless drawn
    drawn = []
    for v in config.variations:
        if v.value is not None:
            set_field(scenario, v.field, v.distribution.sample(*v.target(scenario), None))
        else:
            drawn.append(v.field)
    block = _gains_block(scenario)[0]
    copied = [c.scenario for c in config.copy if c.field == block]
    gains = f"copied from {copied[-1]}" if copied else gains_source(scenario)
    tuned = [v.field for v in config.variations if v.field.startswith(block + ".")]
    if tuned:
        gains += "; set by the campaign: " + ", ".join(tuned)
    provenance = {
        "campaign_file": None if campaign.path is None else str(campaign.path),
        **flight_provenance(
            scenario,
            Sources(
                scenario=config.scenario,
                scenario_file=None
                if campaign.scenario_path is None
                else str(campaign.scenario_path),
            ),
        ),
        "gains": gains,
        "varied": drawn,
    }
    for key, field in (
        ("controller", "controller_kind"),
        ("backend", "backend"),
        ("plant_model", "plant_model"),
        ("aero", "aero.enabled"),
    ):
        if field in drawn:
            provenance[key] = "varied"
    if any(f == "vehicle" or f.startswith("vehicle.") for f in drawn):
        provenance["vehicle"] = "varied"
    on = set(provenance["disturbances"]) | {_disturbance_of(f) for f in drawn}
    provenance["disturbances"] = [name for name in DISTURBANCES if name in on]
    return provenance


def provenance_rows(provenance: dict) -> list[tuple[str, str]]:
    """(label, text) rows of a provenance, for the printed summaries."""
    p = provenance
    rows = []
    if p.get("campaign_file") is not None:
        rows.append(("campaign", p["campaign_file"]))
    scenario = p["scenario"] or "not given"
    if p["scenario_file"] is not None and p["scenario_file"] != p["scenario"]:
        scenario += f" ({p['scenario_file']})"
    rows.append(("scenario", scenario))
    on_off: dict[object, str] = {True: "on", False: "off"}
    aero = on_off.get(p.get("aero"), p.get("aero"))
    rows.append(
        (
            "flown with",
            f"controller {p['controller']} (gains: {p['gains']}), backend "
            f"{p['backend']}, plant model {p['plant_model']}, vehicle "
            f"{p.get('vehicle')}, aerodynamics {aero}",
        )
    )
    rows.append(
        ("disturbances", ", ".join(d.replace("_", " ") for d in p["disturbances"]) or "none")
    )
    if p.get("state_source") is not None:
        rows.append(("controller reads", p["state_source"]))
    if p.get("varied"):
        rows.append(("drawn per run", ", ".join(p["varied"])))
    version = f"quad-drake {p['package_version'] or 'unknown (not installed)'}"
    git = p["git"]
    if git is not None:
        dirty = {True: ", with uncommitted changes", False: "", None: ", status unknown"}
        version += f", git {git['revision'][:12]}{dirty[git['dirty']]}"
    rows.append(("code", version))
    return rows
