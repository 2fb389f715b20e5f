"""The one atomic writer: whole file or the old one, and the bytes the files always had."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from protocol.helpers import atomic_files
from protocol.helpers.atomic_files import json_text, write_json, write_text

BENCH = Path(__file__).resolve().parents[2] / "docs" / "results-data" / "bench"
DATA = {"b": [1, 2.5, None], "a": {"ü": "x", "n": 3}}


def test_bytes_are_json_dumps_indent_1(tmp_path):
    path = tmp_path / "deep" / "er" / "out.json"  # parents are made
    write_json(path, DATA)
    assert path.read_bytes() == json.dumps(DATA, indent=1).encode()
    write_json(path, DATA, newline=True)
    assert path.read_bytes() == (json.dumps(DATA, indent=1) + "\n").encode()
    write_json(path, DATA, sort_keys=True, indent=None)
    assert path.read_bytes() == json.dumps(DATA, sort_keys=True).encode()
    assert json_text(DATA) == json.dumps(DATA, indent=1)


@pytest.mark.parametrize("name, options", [("run.json", {"sort_keys": True}),
                                           ("paths/discrete_val_00-000.json", {"indent": None})])
def test_committed_data_file_rewritten_unchanged(tmp_path, name, options):
    # a committed results file read and written again the way its command writes it: same bytes
    original = (BENCH / name).read_bytes()
    out = tmp_path / "out.json"
    write_json(out, json.loads(original), **options)
    assert out.read_bytes() == original


@pytest.mark.parametrize("where", ["write", "replace"])
def test_failure_mid_write_keeps_the_old_file(tmp_path, monkeypatch, where):
    path = tmp_path / "out.json"
    write_json(path, {"old": True})
    before = path.read_bytes()

    def boom(*args, **kwargs):
        raise OSError(28, "No space left on device")

    if where == "write":
        monkeypatch.setattr(atomic_files.os, "fsync", boom)  # after the bytes went to the temp file
    else:
        monkeypatch.setattr(atomic_files.os, "replace", boom)
    with pytest.raises(OSError, match="No space"):
        write_json(path, {"new": list(range(1000))})
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"], "no temp file left"


def test_unserialisable_data_leaves_nothing(tmp_path):
    path = tmp_path / "out.json"
    write_text(path, "old")
    with pytest.raises(TypeError):
        write_json(path, {"x": object()})
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.json"]
