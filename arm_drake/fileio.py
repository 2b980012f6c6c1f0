"""Output files written whole or not at all (temporary file in the target folder + rename).

Output locations are checked before any work starts (:func:`check_output_file`,
:func:`check_output_dir`), so a blocked path costs nothing and says what is wrong.
"""

from __future__ import annotations

import os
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
