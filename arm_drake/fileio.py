"""Output files written whole or not at all (temporary file in the target folder + rename).

Output locations are checked before any work starts (:func:`check_output_file`,
:func:`check_output_dir`), so a blocked path costs nothing and says what is wrong.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Iterator

from .errors import ConfigError


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _check_parent(path: Path, name: str) -> None:
    ancestor = _nearest_existing(path.parent)
    if not ancestor.is_dir():
        raise ConfigError(f"{name}: cannot create {path}: {ancestor} is a file; expected a folder there")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ConfigError(f"{name}: cannot write into {ancestor} (permission denied); expected a writable folder")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_output_file(path: str | Path, name: str) -> Path:
    """Raise a ConfigError naming ``name`` (``--csv``) unless ``path`` can be written as a file."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{name}: {path} is a folder; expected a file name")
    _check_parent(path, name)
    return path


def check_output_dir(path: str | Path, name: str) -> Path:
    """Raise a ConfigError naming ``name`` (``--out``) unless ``path`` is or can become a writable folder."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{name}: {path} is a file; expected a folder (or a name for a new one)")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise ConfigError(f"{name}: cannot write into {path} (permission denied); expected a writable folder")
        return path
    _check_parent(path, name)
    return path


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file beside ``path``; rename it onto ``path`` only if the block succeeds.

    On any exception (including KeyboardInterrupt) the temporary file is removed
    and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name, suffix=".tmp")
    try:
        # mkstemp creates 0600; the result gets the mode any new file gets here
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def _lock(lock: Path, path: Path, name: str) -> None:
    """Create ``lock`` holding this process's pid, or raise naming the other writer."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666 & ~_umask())
        except FileExistsError:
            try:
                pid = int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            alive = pid > 0
            if alive:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    alive = False
                except PermissionError:
                    pass  # someone else's live process
            if alive:
                raise ConfigError(
                    f"{name}: another run (pid {pid}) is writing {path}; expected one writer at a time "
                    f"(wait for it, or remove {lock} if no such process runs)"
                ) from None
            lock.unlink(missing_ok=True)  # stale: its writer is gone
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(f"{os.getpid()}\n")
        return
    raise ConfigError(f"{name}: cannot take the lock {lock}; expected to be the only writer of {path}")


@contextmanager
def atomic_folder(path: str | Path, name: str = "--out") -> Iterator[Path]:
    """Build a folder beside ``path`` and swap it in when the block succeeds.

    ``path`` then holds either its previous contents or the new ones, never a
    mix: the new folder is a hidden sibling until the end, the old one is
    moved aside and removed only after the new one is in place (a run killed
    between those two renames is repaired by the next one). A lock file beside
    ``path`` refuses a second writer while the first runs.

    Yields
    ------
    Path
        The temporary folder to write into.

    Raises
    ------
    ConfigError
        When another live process holds the lock.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = path.parent / f".{path.name}.lock"
    _lock(lock, path, name)
    try:
        aside = path.parent / f".{path.name}.previous"
        if aside.exists():
            if path.exists():
                shutil.rmtree(aside)  # a finished swap whose clean-up was cut short
            else:
                os.rename(aside, path)  # a swap cut short between its renames: the old folder returns
        tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
        try:
            os.chmod(tmp, 0o777 & ~_umask())
            yield tmp
            if path.exists():
                os.rename(path, aside)
                os.rename(tmp, path)
                shutil.rmtree(aside)
            else:
                os.rename(tmp, path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    finally:
        lock.unlink(missing_ok=True)
