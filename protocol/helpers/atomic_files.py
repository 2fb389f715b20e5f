"""Files written whole or not at all: the bytes go to a temporary file in the target's directory,
are flushed and fsync'ed, and replace the target with ``os.replace``; a failure at any point leaves
the old file as it was and removes the temporary file. Every process's result files, memory files
and configs are written through here, so a crash or a full disk never leaves half a file."""

from __future__ import annotations

import json
import os
import tempfile
from typing import Any


def write_atomic(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file in the same directory, fsync, os.replace)."""
    target = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(target))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix="-" + os.path.basename(target), dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(directory)


def json_text(data: Any, *, indent: int | None = 1, sort_keys: bool = False, newline: bool = False) -> str:
    """``data`` as the project's JSON files hold it: ``json.dumps(indent=1)``, keys in the given order
    unless ``sort_keys``, and a final newline only where the file always had one (``newline``), so a
    rerun gives the committed bytes."""
    return json.dumps(data, indent=indent, sort_keys=sort_keys) + ("\n" if newline else "")


def write_json(path: str | os.PathLike[str], data: Any, *, indent: int | None = 1, sort_keys: bool = False,
               newline: bool = False) -> None:
    """Write ``data`` as JSON (`json_text`) to ``path`` atomically, making its parent directories."""
    write_text(path, json_text(data, indent=indent, sort_keys=sort_keys, newline=newline))


def write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically, making its parent directories."""
    os.makedirs(os.path.dirname(os.path.abspath(os.fspath(path))), exist_ok=True)
    write_atomic(path, text.encode("utf-8"))


def _fsync_dir(directory: str) -> None:
    """Persist the rename itself (POSIX); skipped where directories cannot be opened."""
    try:
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dfd)
    except OSError:
        pass
    finally:
        os.close(dfd)
