"""Command-line options applied to a loaded config, with errors that name the option.

A command's options override fields of the file it read (``fly --accuracy``
sets ``simulator.accuracy``). ``apply_options`` sets them from one table per
command and validates the result: when that fails because of an option, the
error names the option as typed (``--accuracy inf: simulator.accuracy = inf:
must be a finite number``), not only the field, which the user never wrote.
"""

from __future__ import annotations

__all__ = ["apply_options", "is_given", "as_typed"]


def apply_options(config, args, table: dict[str, str], *, source: str) -> list[str]:
    """Sets ``config``'s fields from the options in ``table`` that ``args`` gives.

    ``table`` maps an option's argparse dest to a dotted field path (for
    example ``{"accuracy": "simulator.accuracy"}``); a flag (store_true) is
    given when true. Then ``config.validate()``; a ConfigError names the
    option whose field it names, or else ``source`` and every option given.
    Returns the options given, as typed.
    """
    from quad_drake.campaign.fields import set_field
    from quad_drake.config import ConfigError

    given = {dest: getattr(args, dest) for dest in table if is_given(getattr(args, dest, None))}
    typed = {dest: as_typed(dest, value) for dest, value in given.items()}
    for dest, value in given.items():
        set_field(config, table[dest], value)
    try:
        config.validate()
    except ConfigError as e:
        named = [d for d in given if _names(str(e), table[d])]
        if named:
            raise ConfigError(f"{typed[named[0]]}: {e}") from None
        if given:
            raise ConfigError(f"{source} with {' '.join(typed.values())}: {e}") from None
        raise ConfigError(f"{source}: {e}") from None
    return list(typed.values())


def is_given(value) -> bool:
    """Whether an option's parsed value was given (argparse's defaults: None, False)."""
    # "is not": 0 and 0.0 equal False, and --resolution 0 must not count as not given
    return value is not None and value is not False


def as_typed(dest: str, value) -> str:
    """The option of argparse dest ``dest`` as typed: ``--motor-time-constant 0.1``."""
    option = "--" + dest.replace("_", "-")
    return option if value is True else f"{option} {value}"


def _names(message: str, field: str) -> bool:
    # Messages name a field by its dotted path ("simulator.accuracy") or, inside a
    # block's own check, as "Block.field"; the last part with a "." or " =" after it.
    leaf = field.rsplit(".", 1)[-1]
    return field in message or f".{leaf} " in message or f"{leaf} =" in message
