"""An oracle for "refused before the long work" that does not read a clock.

forbid_long_work(monkeypatch) replaces every entry point of a command's long
work (planning, flying, rendering the diagrams, a campaign, a tuning) with a
function that fails the test; a command line run in-process with
quad_drake.cli.main that returns its error code has then stopped before any
of it started, on any machine load.
"""

LONG_WORK = {
    "quad_drake.mission": ("plan_mission", "fly", "write_mission_graphs"),
    "quad_drake.campaign.runner": ("run_campaign",),
    "quad_drake.tuning.optimize": ("tune_gains",),
}


def forbid_long_work(monkeypatch) -> None:
    """Makes each entry point in LONG_WORK raise AssertionError naming itself."""
    import importlib

    # Every module first: importing one (quad_drake.tuning.optimize) imports others that
    # bind an entry point by name (tuning.flights: plan_mission), which must not be a stub.
    modules = {name: importlib.import_module(name) for name in LONG_WORK}
    for module_name, names in LONG_WORK.items():
        module = modules[module_name]
        for name in names:

            def started(*args, _name=f"{module_name}.{name}", **kwargs):
                raise AssertionError(f"{_name} was called: the long work started")

            monkeypatch.setattr(module, name, started)


def default_sigint() -> None:
    """A subprocess preexec_fn: the child starts with SIGINT's default action, so its Python
    installs the KeyboardInterrupt handler even when pytest runs with SIGINT ignored (as a
    background job of a non-interactive shell does), and a test's Ctrl-C reaches it."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
