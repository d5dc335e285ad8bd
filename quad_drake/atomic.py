"""Atomic output: an interrupted run leaves the old file (or set of files) or none, never half."""

import contextlib
import errno
import fcntl
import json
import os
import shutil
import tempfile
from pathlib import Path

__all__ = [
    "atomic_path",
    "write_text_atomic",
    "check_writable_folder",
    "check_output_folder",
    "output_folder",
    "output_lock",
    "MANIFEST_NAME",
]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yields a temporary path beside ``path``; renames it onto ``path`` on success.

    The temporary file is in the same directory (so os.replace is atomic) and
    keeps ``path``'s suffix (tools such as matplotlib and numpy pick the format
    from it). On an exception it is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=suffix or path.suffix, dir=path.parent
    )
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


def write_text_atomic(path, text: str) -> None:
    """Writes ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)


#: The file that marks a folder as one run's output set, listing its files.
MANIFEST_NAME = "manifest.json"


def _nearest_existing(path: Path) -> Path:
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def check_writable_folder(path, *, option: str = "--out") -> Path:
    """Checks that ``path`` is, or can be created as, a folder this process can write.

    Raises ConfigError naming the option and the path: a file, a path under a
    file, or a place without write permission.
    """
    from quad_drake.config import ConfigError

    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{option} {path}: is a file, not a folder")
    parent = _nearest_existing(path.absolute() if path.exists() else path.parent.absolute())
    if not parent.is_dir():
        raise ConfigError(f"{option} {path}: cannot create it, {parent} is a file")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {path}: cannot write in {parent} (permission denied)")
    # Permission bits do not tell everything (root, read-only mounts, /proc and /sys):
    # create and remove a probe folder where the output will go.
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".quad-drake-probe-", dir=parent))
    except OSError as e:
        raise ConfigError(
            f"{option} {path}: cannot write in {parent} ({e.strerror or e})"
        ) from None
    return path


def check_output_folder(path, *, option: str = "--out") -> Path:
    """Checks, before any long work, that ``path`` can receive a run's output set.

    As check_writable_folder, and an existing folder must be empty or an
    earlier run's (with a manifest.json); its parent must be writable too
    (the set replaces the folder).
    """
    from quad_drake.config import ConfigError

    path = check_writable_folder(path, option=option)
    if path.is_dir() and any(path.iterdir()) and not (path / MANIFEST_NAME).is_file():
        raise ConfigError(
            f"{option} {path}: the folder holds files that are not a "
            f"quad-drake run's (no {MANIFEST_NAME}); choose an empty or new "
            f"folder"
        )
    check_writable_folder(path.absolute().parent, option=option)
    return path


@contextlib.contextmanager
def output_folder(path, *, option: str = "--out"):
    """Yields a fresh temporary folder beside ``path``; on success it becomes ``path``.

    The files written into it form one set: manifest.json lists them, and the
    folder replaces an earlier run's folder at ``path`` as a whole (no stale
    file of an older run survives). On an exception or Ctrl-C the temporary
    folder is removed and ``path`` is untouched. Only the two renames at the
    very end are not one step: an interruption between them leaves the old
    set in a hidden ``.NAME.old-*`` folder beside ``path``.
    """
    path = check_output_folder(path, option=option)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.new-", dir=path.parent))
        os.chmod(tmp, 0o777 & ~_umask())
        yield tmp
        files = sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*") if p.is_file())
        (tmp / MANIFEST_NAME).write_text(json.dumps({"files": files}, indent=2) + "\n")
        if path.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=path.parent))
            os.replace(path, old / path.name)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except OSError as e:  # name the file where the user will look for it, not tmp
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        raise _output_error(e, path, tmp, option) from None
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        raise


def _output_error(error: OSError, path: Path, tmp: Path | None, option: str):
    """ConfigError naming ``option`` and the output path the user gave (never ``tmp``)."""
    from quad_drake.config import ConfigError

    name = error.filename
    if name is not None and tmp is not None:
        with contextlib.suppress(ValueError):
            name = path / Path(name).relative_to(tmp)
    where = f" ({name})" if name is not None and Path(name) != path else ""
    return ConfigError(
        f"{option} {path}: cannot write the outputs{where}: {error.strerror or error}"
    )


@contextlib.contextmanager
def output_lock(path, *, option: str = "--out"):
    """Holds ``path`` for this run: a second run writing the same path is refused.

    The lock is an flock on a hidden ``.NAME.lock`` file beside ``path``; the
    operating system releases it when the process ends, however it ends, so
    a killed run never blocks the next one. Raises ConfigError naming
    ``option``, the path and the holder's process id.
    """
    from quad_drake.config import ConfigError

    path = Path(path)
    lock = path.absolute().parent / f".{path.name}.lock"
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                holder = os.read(fd, 32).decode(errors="replace").strip() or "?"
                os.close(fd)
                if e.errno not in (errno.EAGAIN, errno.EACCES):
                    raise
                raise ConfigError(
                    f"{option} {path}: another run (process {holder}) is "
                    f"writing it; wait for it to end or choose another "
                    f"{option}"
                ) from None
            # A holder that just finished may have removed the file we opened: retry.
            with contextlib.suppress(FileNotFoundError):
                if os.stat(lock).st_ino == os.fstat(fd).st_ino:
                    break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
    except OSError as e:
        raise ConfigError(f"{option} {path}: cannot lock it ({e.strerror or e})") from None
    try:
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.remove(lock)
        os.close(fd)
