"""Output files written whole or not at all (temporary file in the target folder + rename).

Output locations are checked before any work starts (:func:`check_output_file`,
:func:`check_output_dir`, :func:`check_replaceable_dir`), so a blocked path
costs nothing and says what is wrong.

The policy for destinations: nothing the package did not create is ever
moved, hidden, replaced or deleted.  A folder that a run replaces whole
(:func:`atomic_folder`) carries a marker file, :data:`MARKER`; only an absent
folder, an empty one or a marked one is replaced.  A symbolic link to a folder
is written through (the link stays, the folder it names is replaced).  A full
disk is an :class:`~arm_drake.errors.OutputError` and leaves the previous
outputs as they were.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Iterator

from .errors import ConfigError, OutputError


def read_regular_file(path: str | Path, limit: int, name: str, expected: str, *, show_path: bool = True) -> bytes:
    """The bytes of the regular file ``path``, read bounded: at most ``limit`` bytes.

    Opened without blocking and checked on the open descriptor, so a FIFO with no writer, a device
    (``/dev/zero``), a folder or a file larger than ``limit`` is refused at once, never read for ever.

    Raises
    ------
    ConfigError
        ``"<name>: <path> <what is wrong>; expected <expected>"`` (without the path when ``show_path`` is
        False: ``name`` is the path): a missing or unreadable file, not a regular file, or a larger one.
    """
    import stat

    where = f"{path} " if show_path else ""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise ConfigError(f"{name}: cannot read {where}({exc.strerror}); expected {expected}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            what = "a folder" if stat.S_ISDIR(info.st_mode) else "not a regular file (a device, a pipe or a socket)"
            raise ConfigError(f"{name}: {where}{'is ' if show_path else ''}{what}; expected {expected}")
        chunks, total = [], 0
        while total <= limit and info.st_size <= limit:  # bounded even when the file grows while it is read
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if info.st_size > limit or total > limit:
            raise ConfigError(f"{name}: {where}{'is ' if show_path else ''}larger than {limit} bytes; expected "
                              f"{expected}")
        return b"".join(chunks)
    except OSError as exc:
        raise ConfigError(f"{name}: cannot read {where}({exc.strerror}); expected {expected}") from None
    finally:
        os.close(fd)


#: The file that marks a folder written whole by :func:`atomic_folder` (only such a folder is replaced).
MARKER = ".arm_drake_output"
MARKER_TEXT = "arm-drake wrote this folder whole; the next run into it replaces it whole.\n"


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


def _check_not_dangling(path: Path, name: str) -> None:
    if path.is_symlink() and not path.exists():
        raise ConfigError(f"{name}: {path} is a symbolic link to {os.readlink(path)}, which does not exist; "
                          "expected a link to a folder, or no link")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_output_file(path: str | Path, name: str) -> Path:
    """Raise a ConfigError naming ``name`` (``--csv``) unless ``path`` can be written as a file."""
    path = Path(path)
    _check_not_dangling(path, name)
    if path.is_dir():
        raise ConfigError(f"{name}: {path} is a folder; expected a file name")
    _check_parent(path, name)
    return path


def check_output_dir(path: str | Path, name: str) -> Path:
    """Raise a ConfigError naming ``name`` (``--out``) unless ``path`` is or can become a writable folder.

    A symbolic link to a folder is a folder (it is written through); a link to
    nothing, or to a file, is refused.
    """
    path = Path(path)
    _check_not_dangling(path, name)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"{name}: {path} is a file; expected a folder (or a name for a new one)")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise ConfigError(f"{name}: cannot write into {path} (permission denied); expected a writable folder")
        return path
    _check_parent(path, name)
    return path


def _real(path: Path) -> Path:
    """Where a folder really is: a symbolic link is followed (and written through), ``.`` named."""
    return Path(os.path.realpath(path))


def check_replaceable_dir(path: str | Path, name: str) -> Path:
    """Raise a ConfigError unless :func:`atomic_folder` may replace ``path`` whole.

    That is: ``path`` is absent, an empty folder, or a folder an earlier run
    wrote (it holds :data:`MARKER`); it is not the current folder or one of its
    parents; its lock file (``.NAME.lock`` beside it) is not a folder.
    """
    path = Path(path)
    check_output_dir(path, name)
    real = _real(path)
    cwd = Path.cwd().resolve()
    if real == cwd or real in cwd.parents:
        raise ConfigError(f"{name}: {path} is the current folder or one of its parents, which a run replaces "
                          "whole; expected a folder name inside it, e.g. ./results")
    if real.is_dir() and any(real.iterdir()) and not (real / MARKER).is_file():
        raise ConfigError(f"{name}: {path} holds files arm-drake did not write (no {MARKER} in it); expected a "
                          "new or empty folder, or one an earlier run wrote, since a run replaces it whole")
    for sibling in (real.parent / f".{real.name}.lock", real.parent / f".{real.name}.previous"):
        if sibling.is_symlink() or (sibling.exists() and not sibling.is_file() and not _ours(sibling)):
            raise ConfigError(f"{name}: {sibling} is in the way (arm-drake did not make it); expected it "
                              "moved or removed")
    return path


def _ours(folder: Path) -> bool:
    return folder.is_dir() and not folder.is_symlink() and (folder / MARKER).is_file()


def _disk_error(path: Path, exc: OSError, name: str | None = None) -> OutputError:
    reason = getattr(exc, "reason", None) or exc.strerror or str(exc)
    where = f"{name}: cannot write {path}" if name else f"{path}: cannot write"
    err = OutputError(f"{where} ({reason}); expected room for it on a writable disk; earlier outputs are unchanged")
    err.reason = reason
    return err


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file beside ``path``; rename it onto ``path`` only if the block succeeds.

    On any exception (including KeyboardInterrupt) the temporary file is removed
    and ``path`` is left as it was.  A disk that is full or refuses the write is
    an :class:`~arm_drake.errors.OutputError` naming ``path``.
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name, suffix=".tmp")
        # mkstemp creates 0600; the result gets the mode any new file gets here
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise _disk_error(path, exc) from None
        raise


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    return write_bytes_atomic(path, text.encode("utf-8"))


#: Locks this process holds, with how many ``with`` blocks hold each (a lock is re-entrant in its process).
_HELD: dict[Path, int] = {}


def _take_lock(lock: Path, path: Path, name: str) -> None:
    """Create ``lock`` holding this process's pid, or raise naming the other writer."""
    if lock.is_symlink() or (lock.exists() and not lock.is_file()):
        raise ConfigError(f"{name}: the lock path {lock} is not a file arm-drake made; expected it removed")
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
        except OSError as exc:
            raise _disk_error(lock, exc) from None
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(f"{os.getpid()}\n")
        except OSError as exc:  # a disk full after the lock's name was made: no lock, one line
            lock.unlink(missing_ok=True)
            raise _disk_error(lock, exc) from None
        return
    raise ConfigError(f"{name}: cannot take the lock {lock}; expected to be the only writer of {path}")


@contextmanager
def writer_lock(path: str | Path, name: str = "--out") -> Iterator[Path]:
    """Hold ``.NAME.lock`` beside ``path`` for the block: a second process writing ``path`` is refused.

    The lock holds the writer's pid; a lock whose process is gone is taken
    over.  Within one process the lock is re-entrant.

    Raises
    ------
    ConfigError
        When another live process holds the lock, or the lock path is a folder.
    """
    path = _real(Path(path))
    lock = path.parent / f".{path.name}.lock"
    if _HELD.get(lock, 0) == 0:
        path.parent.mkdir(parents=True, exist_ok=True)
        _take_lock(lock, path, name)
    _HELD[lock] = _HELD.get(lock, 0) + 1
    try:
        yield lock
    finally:
        _HELD[lock] -= 1
        if _HELD[lock] == 0:
            del _HELD[lock]
            lock.unlink(missing_ok=True)


def remove_stale_temporaries(folder: Path, prefix: str) -> list[Path]:
    """Remove what a killed writer left in ``folder``: ``<prefix>*.tmp`` files and marked ``.tmp`` folders.

    Call it holding the folder's :func:`writer_lock` (no live writer owns them then).
    """
    removed = []
    for p in Path(folder).glob(f"{prefix}*.tmp"):
        if p.is_symlink():
            continue
        if p.is_file():
            p.unlink(missing_ok=True)
            removed.append(p)
        elif _ours(p) or (p.is_dir() and not any(p.iterdir())):
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed


@contextmanager
def atomic_folder(path: str | Path, name: str = "--out") -> Iterator[Path]:
    """Build a folder beside ``path`` and swap it in when the block succeeds.

    ``path`` then holds either its previous contents or the new ones, never a
    mix: the new folder is a hidden sibling until the end, the old one is
    moved aside and removed only after the new one is in place (a run killed
    between those two renames is repaired by the next one). A lock file beside
    ``path`` refuses a second writer while the first runs. Only a folder that
    is absent, empty or marked by an earlier run (:data:`MARKER`) is replaced;
    a symbolic link to a folder is written through.

    Yields
    ------
    Path
        The temporary folder to write into.

    Raises
    ------
    ConfigError
        When another live process holds the lock, or ``path`` is not a folder
        a run may replace (:func:`check_replaceable_dir`).
    OutputError
        When the disk refuses the new folder (the previous one stays).
    """
    check_replaceable_dir(path, name)
    path = _real(Path(path))
    with writer_lock(path, name):
        check_replaceable_dir(path, name)  # again, now that no other writer can change it
        aside = path.parent / f".{path.name}.previous"
        remove_stale_temporaries(path.parent, f".{path.name}.")
        if _ours(aside):
            if path.exists():
                shutil.rmtree(aside)  # a finished swap whose clean-up was cut short
            else:
                os.rename(aside, path)  # a swap cut short between its renames: the old folder returns
        tmp = None
        try:
            tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
            os.chmod(tmp, 0o777 & ~_umask())
            (tmp / MARKER).write_text(MARKER_TEXT)
            yield tmp
            if path.exists():
                os.rename(path, aside)
                os.rename(tmp, path)
                shutil.rmtree(aside)
            else:
                os.rename(tmp, path)
        except BaseException as exc:
            if tmp is not None:
                shutil.rmtree(tmp, ignore_errors=True)
            if isinstance(exc, OSError):  # name the destination, not the temporary folder it was built in
                raise _disk_error(path, exc, name) from None
            raise


def check_owned_file(path: str | Path, name: str, signature: bytes) -> Path:
    """Raise a ConfigError naming ``name`` unless a run may write the file ``path``: it is absent, or a file an
    earlier run wrote (its first 64 KB hold ``signature``). A symbolic link to a file is written through.

    Returns the path the file is really written to.
    """
    path = Path(path)
    check_output_file(path, name)
    real = _real(path)
    if real.exists():
        if not real.is_file():
            raise ConfigError(f"{name}: {path} is not a file; expected a file name")
        with open(real, "rb") as fh:
            head = fh.read(65536)
        if signature not in head:
            raise ConfigError(f"{name}: {path} is a file arm-drake did not write; expected a new name, or a file an "
                              "earlier run wrote (a run replaces it)")
    lock = real.parent / f".{real.name}.lock"
    if lock.is_symlink() or (lock.exists() and not lock.is_file()):
        raise ConfigError(f"{name}: {lock} is in the way (arm-drake did not make it); expected it moved or removed")
    return real


@contextmanager
def owned_file(path: str | Path, name: str, signature: bytes) -> Iterator[Path]:
    """Hold the file ``path`` for a run that writes it (:func:`check_owned_file`), from before its work to the end.

    A second run writing the same file is refused at once (the lock ``.NAME.lock`` beside it); what a killed
    run left beside it (``.NAME*.tmp``) is removed. Write the file with :func:`write_bytes_atomic` into the
    yielded path, which the checks are repeated for, now that no other writer can change it.
    """
    real = check_owned_file(path, name, signature)
    with writer_lock(real, name):
        check_owned_file(path, name, signature)
        remove_stale_temporaries(real.parent, f".{real.name}")
        yield real


#: Suffixes that name a file, not a folder: an ``--out`` folder named so was a user's file name.
FILE_SUFFIXES = (".csv", ".json", ".png", ".svg", ".pdf", ".html", ".htm", ".txt", ".dot", ".md", ".yaml", ".yml",
                 ".npz", ".gv")


def check_folder_name(path: str | Path, name: str, writes: str) -> Path:
    """Raise a ConfigError naming ``name`` when ``path`` is no folder yet and its suffix names a file
    (``--out x.csv`` would make a folder called ``x.csv``); ``writes`` says what the run puts in the folder."""
    path = Path(path)
    if not path.is_dir() and path.suffix.lower() in FILE_SUFFIXES:
        raise ConfigError(f"{name}: {path} names a file ({path.suffix}); expected a folder, which gets {writes}")
    return check_output_dir(path, name)
