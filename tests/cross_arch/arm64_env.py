"""The aarch64 environment the cross-architecture check runs the controller in, built when missing.

A Debian arm64 root made by debootstrap's first stage (download and unpack, nothing run, so no
chroot or binfmt is needed), its packages unpacked with dpkg-deb, and Debian's arm64 Python 3.11 run
by qemu-user with ``-L <root>``. The controller's packages are aarch64 wheels, installed by this
machine's pip with ``--platform``, at exactly the versions this (x86-64) environment has. It lives
outside the repository, under ``$MBCX_CACHE`` (default ``~/.cache/mbcx``), in a folder named after a
hash of what went into it, and is built in a temporary folder that is renamed into place only when
its Python has imported every package: a half-built one is never used.

    python -m tests.cross_arch.arm64_env            # build it if missing; print where it is
    python -m tests.cross_arch.arm64_env --check    # also run a line of Python on aarch64

Needs debootstrap, dpkg-deb and qemu-aarch64-static (Debian's debootstrap and qemu-user-static;
``make test`` installs them), and the Debian archive and PyPI (the machine's own apt sources and pip
configuration are used, and no other address).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.metadata
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from protocol.helpers.cli_errors import OneLineParser, run_main

SUITE = "bookworm"  # Debian 12: its python3.11 is the controller's Python 3.11
PYTHON = "usr/bin/python3.11"
# the controller's dependencies (pyproject.toml) and what its tests need, pinned to this environment
PACKAGES = ("numpy", "opencv-python-headless", "eclipse-zenoh", "msgpack", "pytest", "pytest-timeout",
            "iniconfig", "pluggy", "packaging", "pygments")
WHEEL_PLATFORMS = ("manylinux_2_17_aarch64", "manylinux2014_aarch64", "manylinux_2_28_aarch64",
                   "manylinux_2_34_aarch64", "linux_aarch64", "any")  # Debian 12 has glibc 2.36
TOOLS = {"debootstrap": "debootstrap", "dpkg-deb": "dpkg", "qemu-aarch64-static": "qemu-user-static"}
LAYOUT = 1  # bump when the way the environment is built changes


class EnvError(RuntimeError):
    """The aarch64 environment cannot be built or run (says which step and why)."""


@dataclass(frozen=True)
class Arm64Env:
    """A built environment: run ``python(...)`` to get the command line of its Python."""

    home: Path

    @property
    def root(self) -> Path:
        return self.home / "root"

    @property
    def site(self) -> Path:
        return self.home / "site"

    def python(self, *args: str, cpu: str | None = None) -> list[str]:
        """The command line running the arm64 Python with ``args`` under qemu-user, emulating ``cpu``
        (a ``qemu-aarch64 -cpu`` model, e.g. cortex-a72; None: qemu's default, ``max``, every
        extension qemu implements, SVE2 among them)."""
        model = ["-cpu", cpu] if cpu else []
        return [_tool("qemu-aarch64-static"), *model, "-L", str(self.root), str(self.root / PYTHON), *args]

    def environ(self, repo: Path, base: dict[str, str] | None = None) -> dict[str, str]:
        """Environment variables for it: its wheels and ``repo`` on the path, nothing of the host's."""
        env = dict(os.environ if base is None else base)
        for var in ("PYTHONHOME", "VIRTUAL_ENV", "PYTHONSTARTUP"):
            env.pop(var, None)
        env["PYTHONPATH"] = f"{self.site}{os.pathsep}{repo}"
        env["PYTHONNOUSERSITE"] = "1"
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        return env


def pins() -> dict[str, str]:
    """name → version of each package, as installed here (the x86-64 environment)."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            raise EnvError(f"arm64 env: {name} is not installed here, so its version cannot be pinned"
                           " (make .venv/.installed installs the test environment)") from None
    return versions


def cache_dir() -> Path:
    return Path(os.environ.get("MBCX_CACHE", Path.home() / ".cache" / "mbcx"))


def _tool(name: str) -> str:
    path = shutil.which(name) or shutil.which(name, path="/usr/sbin:/sbin:/usr/bin")
    if path is None:
        raise EnvError(f"arm64 env: {name} not found (Debian package {TOOLS[name]};"
                       f" make test installs it with apt-get)")
    return path


def debian_mirror() -> str | None:
    """The Debian archive this machine's apt uses (deb822 or one-line sources), or None (debootstrap's
    default)."""
    candidates = [Path("/etc/apt/sources.list"), *sorted(Path("/etc/apt/sources.list.d").glob("*"))]
    for path in candidates:
        if not path.is_file() or path.suffix not in ("", ".list", ".sources"):
            continue
        text = path.read_text(errors="replace")
        for line in text.splitlines():
            words = line.split()
            if path.suffix == ".sources" and words[:1] == ["URIs:"]:
                uris = words[1:]
            elif words[:1] == ["deb"]:
                uris = [w for w in words[1:] if "://" in w][:1]
            else:
                continue
            for uri in uris:
                if uri.rstrip("/").endswith("/debian"):
                    return uri
    return None


def _run(step: str, cmd: list[str], **kw) -> subprocess.CompletedProcess:
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, **kw)
    except OSError as exc:
        raise EnvError(f"arm64 env: {step}: {exc}") from None
    if done.returncode != 0:
        tail = (done.stderr or done.stdout).strip().splitlines()[-15:]
        raise EnvError(f"arm64 env: {step} failed (exit {done.returncode}): {' '.join(cmd[:4])} ...\n"
                       + "\n".join(tail))
    return done


def key(versions: dict[str, str]) -> str:
    """The folder's name: a hash of the suite, the layout and the pinned versions."""
    text = json.dumps({"suite": SUITE, "layout": LAYOUT, "packages": versions}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def ensure(log=print) -> Arm64Env:
    """The environment for this machine's package versions, built if it is not in the cache."""
    versions = pins()
    home = cache_dir() / f"arm64-{key(versions)}"
    if (home / "ready.json").exists():
        return Arm64Env(home)
    for name in TOOLS:
        _tool(name)
    started = time.monotonic()
    home.parent.mkdir(parents=True, exist_ok=True)
    work = home.parent / f"{home.name}.building-{os.getpid()}"
    shutil.rmtree(work, ignore_errors=True)
    root, site = work / "root", work / "site"
    try:
        mirror = debian_mirror()
        log(f"arm64 env: debootstrap (first stage) of Debian {SUITE} arm64 with python3.11 into {root}")
        _run("debootstrap", [_tool("debootstrap"), "--foreign", "--arch=arm64", "--variant=minbase",
                             "--include=python3.11", SUITE, str(root), *([mirror] if mirror else [])])
        debs = sorted((root / "var/cache/apt/archives").glob("*.deb"))
        log(f"arm64 env: unpacking {len(debs)} packages")
        for deb in debs:
            _run(f"dpkg-deb -x {deb.name}", [_tool("dpkg-deb"), "-x", str(deb), str(root)])
            deb.unlink()
        log("arm64 env: aarch64 wheels " + ", ".join(f"{n}=={v}" for n, v in versions.items()))
        platforms = [arg for p in WHEEL_PLATFORMS for arg in ("--platform", p)]
        _run("pip install (aarch64 wheels)",
             [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site),
              "--only-binary=:all:", "--python-version", "3.11", "--implementation", "cp", "--abi", "cp311",
              *platforms, *(f"{n}=={v}" for n, v in versions.items())])
        env = Arm64Env(work)
        probe = ("import platform, numpy, cv2, zenoh, msgpack, pytest; "
                 "print(platform.machine(), numpy.__version__, cv2.__version__)")
        done = _run("the arm64 Python's first run", env.python("-c", probe),
                    env=env.environ(Path.cwd()), timeout=600)
        machine = done.stdout.split()[0] if done.stdout.split() else ""
        if machine != "aarch64":
            raise EnvError(f"arm64 env: its Python says it runs on {machine!r}, not aarch64")
        (work / "ready.json").write_text(json.dumps({
            "suite": SUITE, "packages": versions, "python": done.stdout.strip(),
            "built_s": round(time.monotonic() - started, 1), "host": platform.machine()}, indent=1))
        if home.exists():  # another build finished first
            shutil.rmtree(work, ignore_errors=True)
        else:
            work.rename(home)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    log(f"arm64 env: ready in {time.monotonic() - started:.0f} s: {home}")
    return Arm64Env(home)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.arm64_env", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--check", action="store_true", help="run a line of Python in it")
    args = p.parse_args(argv)
    try:
        env = ensure()
        print(env.home)
        if args.check:
            done = _run("check", env.python("-c", "import platform, sys; print(platform.machine(), sys.version)"),
                        env=env.environ(Path.cwd()))
            print(done.stdout.strip())
    except EnvError as exc:
        print(exc, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.arm64_env", main))
