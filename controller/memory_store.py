"""Memory file: a checksummed container of named arrays, written atomically.

docs/model.md §4 (the arena): the MB memory can be saved and loaded so a robot keeps its long-term
memory across restarts. The file is a NumPy ``.npz`` archive (no pickles) holding the
arrays plus one ``__meta__`` entry: UTF-8 JSON with the format name and version, the
caller's metadata (settings), and a SHA-256 over every array's name, dtype, shape and
bytes. Reading verifies all of it; anything wrong is a ``ValueError`` that says what.

Writing is atomic (`protocol.helpers.atomic_files.write_atomic`): a failure at any point leaves
the old file as it was.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

FORMAT = "mbcx-memory"
VERSION = 1
_META = "__meta__"


def arrays_checksum(arrays: Mapping[str, np.ndarray]) -> str:
    """SHA-256 hex digest over the arrays' names, dtypes, shapes and bytes (sorted by name)."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def pack(arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> bytes:
    """Serialise ``arrays`` and JSON-able ``meta`` into the memory-file bytes."""
    header = {
        "format": FORMAT,
        "version": VERSION,
        "checksum": arrays_checksum(arrays),
        "meta": dict(meta),
    }
    blob = np.frombuffer(json.dumps(header, sort_keys=True).encode(), np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **{_META: blob}, **dict(arrays))
    return buf.getvalue()


def unpack(
    data: bytes, source: str = "memory file"
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Inverse of ``pack``; raises ``ValueError`` naming the problem for bad data."""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    except Exception as exc:  # noqa: BLE001 - any decoding failure means a bad file
        raise ValueError(f"{source}: not a readable memory file ({exc})") from exc
    if _META not in arrays:
        raise ValueError(f"{source}: missing {_META} entry")
    try:
        header = json.loads(arrays.pop(_META).tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{source}: {_META} is not valid JSON ({exc})") from exc
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ValueError(f"{source}: format: expected {FORMAT!r}, got {header.get('format')!r}")
    if header.get("version") != VERSION:
        raise ValueError(f"{source}: version: expected {VERSION}, got {header.get('version')!r}")
    expected = header.get("checksum")
    got = arrays_checksum(arrays)
    if expected != got:
        raise ValueError(f"{source}: checksum: expected {expected}, got {got} (file corrupt)")
    meta = header.get("meta")
    if not isinstance(meta, dict):
        raise ValueError(f"{source}: meta: expected a mapping, got {type(meta).__name__}")
    return arrays, meta


def read(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read and verify a memory file; ``ValueError`` when it is missing, corrupt or foreign."""
    target = os.fspath(path)
    try:
        with open(target, "rb") as f:
            data = f.read()
    except OSError as exc:
        raise ValueError(f"{target}: cannot read memory file ({exc})") from exc
    return unpack(data, source=target)


def check_memory_file(path: str | os.PathLike[str]) -> None:
    """A `--memory` path a controller can use, checked before it serves anyone; ``ValueError`` naming
    what is wrong. An existing file must be a memory file that verifies (`read`); a new one needs a
    folder that exists and can be written to."""
    target = os.fspath(path)
    if os.path.isdir(target):
        raise ValueError(f"{target}: is a folder, not a memory file")
    if os.path.exists(target):
        read(target)
        return
    folder = os.path.dirname(os.path.abspath(target))
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise ValueError(f"{target}: {folder} is not a folder")
    if not os.path.isdir(folder):
        raise ValueError(f"{target}: its folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise ValueError(f"{target}: its folder {folder} cannot be written to")
