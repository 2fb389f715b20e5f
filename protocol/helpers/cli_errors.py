"""Ordinary mistakes at a command line get one line and exit status 2; bugs keep their traceback.

The project's commands (`python -m simhost …`, `controller`, `protocol.body_check`,
`protocol.replay`, `deploy.ros2`, the benchmarks) run their `main` through `run_main`, which turns

- `UsageError` (raised where the mistake is found: a file that is missing, unreadable or malformed,
  an index or count out of range, an unknown or ill-typed setting, a busy or refused address, a
  peer that never came, an `--out` folder made with other settings),
- `SystemExit` with a message (the older form of the same, `raise SystemExit("cmd: …")`),
- argparse's own complaints (`OneLineParser.error`),
- an `OSError` naming a file (missing, a directory, no permission)

into one line on stderr, `<prog>: <what is wrong and what to do>`, and exit status 2. Any other
exception is a bug and propagates with its traceback. `MBCX_DEBUG=1` in the environment, or
`--debug` anywhere on the command line, shows the traceback of the ordinary mistakes too.
An option that was renamed keeps its old spelling for a while (`add_renamed_option`): it works,
and says once on stderr what to write instead. A JSON file a command reads goes through
`read_json_file` / `read_json_lines`, whose `UsageError` names the file and what is wrong with it.
Lives in `protocol` because every side's command uses it (imports flow controller → protocol ← simhost).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any, Callable, NoReturn, Sequence

DEBUG_ENV = "MBCX_DEBUG"
DEBUG_FLAG = "--debug"
USAGE_STATUS = 2


class UsageError(ValueError):
    """A mistake of the person running the command; the message names the thing at fault and what
    to do, in one line. A ValueError, so code that already turns bad input into a message keeps
    doing so; a mixin too: `class ControllerAbsent(LinkError, UsageError)`."""


class OneLineParser(argparse.ArgumentParser):
    """argparse with its complaints as a `UsageError` (one line, not the usage block); subparsers
    made from it are of this class too."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see {self.prog} --help)")


def add_debug_option(parser: argparse.ArgumentParser) -> None:
    """`--debug` in `--help`; `run_main` takes it out of the arguments before parsing."""
    parser.add_argument(DEBUG_FLAG, action="store_true",
                        help=f"show the traceback of an ordinary mistake too (or set {DEBUG_ENV}=1)")


class _RenamedOption(argparse._StoreAction):
    """Stores as its first spelling does; an old spelling also says what to write instead."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:  # type: ignore[override]
        if option_string is not None and option_string != self.option_strings[0]:
            print(f"{parser.prog}: {option_string} is deprecated: write {self.option_strings[0]}", file=sys.stderr)
        super().__call__(parser, namespace, values, option_string)


def add_renamed_option(parser: argparse.ArgumentParser, name: str, old: str, **kwargs) -> argparse.Action:
    """`name` (e.g. "--motor") with `old` ("--robot") as a deprecated spelling of it; `kwargs` as
    `add_argument`'s. The help names both."""
    kwargs["help"] = (kwargs.get("help", "") + f" ({old}: the deprecated spelling)").lstrip()
    return parser.add_argument(name, old, action=_RenamedOption, **kwargs)


def debug_requested(argv: Sequence[str]) -> bool:
    return os.environ.get(DEBUG_ENV, "") not in ("", "0") or DEBUG_FLAG in argv


def one_line(exc: BaseException) -> str | None:
    """The line an ordinary mistake gets, or None when `exc` is not one (a bug)."""
    if isinstance(exc, UsageError):
        return " ".join(str(exc).split())
    if isinstance(exc, SystemExit) and isinstance(exc.code, str):
        return " ".join(exc.code.split())
    if isinstance(exc, (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError)) and exc.filename:
        return f"{exc.filename}: {exc.strerror or type(exc).__name__}: check the path"
    return None


def read_json_file(path: str | os.PathLike[str], expected: type | tuple[type, ...] = dict, hint: str = "") -> Any:
    """The JSON document in the file `path`, of type `expected`; a `UsageError` naming the file and
    what is wrong with it otherwise (`hint`: what to do, e.g. "delete the directory to start again").
    A missing or unreadable file stays an `OSError` (which `run_main` names too)."""
    raw = Path(path).read_bytes()
    tail = f"; {hint}" if hint else ""
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UsageError(f"{path}: not a JSON file ({exc}){tail}") from None
    if not isinstance(doc, expected):
        names = " or ".join(_JSON_NAMES.get(t, t.__name__) for t in (expected if isinstance(expected, tuple) else (expected,)))
        raise UsageError(f"{path}: expected a JSON {names}, got {_JSON_NAMES.get(type(doc), type(doc).__name__)}{tail}")
    return doc


def read_json_lines(path: str | os.PathLike[str], hint: str = "") -> list[dict]:
    """The JSON objects of a JSON-lines file (blank lines skipped); a `UsageError` naming the file
    and the first line that is not one."""
    tail = f"; {hint}" if hint else ""
    out = []
    for n, raw in enumerate(Path(path).read_bytes().splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            line = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise UsageError(f"{path}: line {n}: not JSON ({exc}){tail}") from None
        if not isinstance(line, dict):
            raise UsageError(f"{path}: line {n}: expected a JSON object, got {_JSON_NAMES.get(type(line), type(line).__name__)}{tail}")
        out.append(line)
    return out


_JSON_NAMES = {dict: "object", list: "array", str: "string", int: "number", float: "number", bool: "boolean",
               type(None): "null"}


def run_main(prog: str, main: Callable[[list[str]], int | None], argv: Sequence[str] | None = None) -> int:
    """`sys.exit(run_main("simhost", main))`: run `main(argv)` with ordinary mistakes as one line."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = debug_requested(args)
    args = [a for a in args if a != DEBUG_FLAG]
    try:
        return int(main(args) or 0)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except (UsageError, SystemExit, OSError) as exc:
        line = one_line(exc)
        if line is None:
            raise
        if debug:
            import traceback

            traceback.print_exc()
        prefix = "" if line.startswith(f"{prog}:") or line.startswith(f"{prog} ") else f"{prog}: "
        print(f"{prefix}{line}", file=sys.stderr)
        return USAGE_STATUS
