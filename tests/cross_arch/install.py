"""The robot's install, as deploy/README.md gives it for a Raspberry Pi, done for aarch64 and run there.

    python -m tests.cross_arch.install --out DIR [--json INSTALL.json]

1. The project's wheel (pure Python: ``pip wheel --no-deps``), as built at a desk.
2. That wheel and its dependencies (numpy, OpenCV headless, Zenoh, msgpack: pyproject.toml's
   ``dependencies``, nothing else) resolved by pip for aarch64 Linux and CPython 3.11 with
   ``--only-binary=:all:``, pinned to this environment's versions: pip finds a binary wheel for each
   or fails, so nothing would be compiled on the board.
3. Under qemu-user, Debian's arm64 Python 3.11 with only that folder on its path (not the
   repository, not the test environment's packages), from a folder outside the repository: the
   packages import, ``python -m controller --help`` answers, and ``controller.timing`` runs a few
   steps of the discrete robot at 256 px (its timings are emulated and are not kept).

Written: the wheels installed (name, version, tags) and whether each step passed.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from protocol.helpers.cli_errors import OneLineParser, run_main
from tests.cross_arch.arm64_env import WHEEL_PLATFORMS, Arm64Env, ensure, pins
from tests.cross_arch.compare import REPO, say

DEPENDENCIES = ("numpy", "opencv-python-headless", "eclipse-zenoh", "msgpack")  # pyproject.toml's
BENCH_STEPS = "30"


def wheels_in(site: Path) -> list[dict]:
    """name, version and tags of each wheel installed in ``site`` (its .dist-info/WHEEL)."""
    found = []
    for info in sorted(site.glob("*.dist-info")):
        name, version = info.name[: -len(".dist-info")].rsplit("-", 1)
        wheel = info / "WHEEL"
        tags = [line.split(":", 1)[1].strip() for line in wheel.read_text().splitlines() if line.startswith("Tag:")]
        found.append({"name": name, "version": version, "tags": tags})
    return found


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    done = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:6])} ... failed (exit {done.returncode}):\n{done.stderr[-3000:]}")
    return done


def install(out: Path, env: Arm64Env | None = None) -> dict:
    started = time.monotonic()
    env = env or ensure(log=say)
    out.mkdir(parents=True, exist_ok=True)
    dist, site, work = out / "dist", out / "site", out / "elsewhere"
    work.mkdir(exist_ok=True)
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(dist), str(REPO)])
    wheel = next(dist.glob("mbcx-*.whl"))
    versions = pins()
    platforms = [arg for p in WHEEL_PLATFORMS for arg in ("--platform", p)]
    _run([sys.executable, "-m", "pip", "install", "--quiet", "--target", str(site), "--only-binary=:all:",
          "--python-version", "3.11", "--implementation", "cp", "--abi", "cp311", *platforms, str(wheel),
          *(f"{n}=={versions[n]}" for n in DEPENDENCIES)])
    environ = env.environ(work)
    environ["PYTHONPATH"] = str(site)  # the installed folder only
    checks = {}
    probe = ("import platform, controller, protocol, numpy, cv2, zenoh, msgpack; "
             "print(platform.machine(), controller.__file__)")
    done = _run(env.python("-c", probe), cwd=work, env=environ)
    machine, where = done.stdout.split()
    checks["imports"] = machine == "aarch64" and where.startswith(str(site))
    done = _run(env.python("-m", "controller", "--help"), cwd=work, env=environ)
    checks["controller --help"] = "usage" in done.stdout
    # the README's first command on the board: the discrete robot (the larger arena, rule 9's vision)
    _run(env.python("-m", "controller.timing", "--motor", "discrete", "--size", "256", "--steps", BENCH_STEPS,
                    "--growth-steps", BENCH_STEPS, "--json", str(work / "bench.json")), cwd=work, env=environ)
    checks[f"controller.timing --motor discrete --size 256 ({BENCH_STEPS} steps)"] = (work / "bench.json").exists()
    say(f"install for aarch64 and run there: {time.monotonic() - started:.0f} s")
    return {"wheel": wheel.name, "python": "CPython 3.11 (Debian 12's, aarch64, qemu-user)",
            "pip": "pip install --only-binary=:all: --target DIR (aarch64 platform tags) " + wheel.name + " "
                   + " ".join(f"{n}=={versions[n]}" for n in DEPENDENCIES),
            "installed": wheels_in(site), "checks": checks, "ok": all(checks.values()),
            "wall_s": round(time.monotonic() - started, 1)}


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.install", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    result = install(args.out)
    for name, ok in result["checks"].items():
        print(f"{'ok' if ok else 'FAILED':6} {name}")
    for w in result["installed"]:
        print(f"       {w['name']} {w['version']} {' '.join(w['tags'])}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.install", main))
