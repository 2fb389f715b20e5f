"""A newcomer's first hour: every command of the README's "Other commands" block, as the README
writes it, in a clean copy of the project in a temporary folder; then `git status` there must be
clean (no command writes a tracked file by default: their outputs go under the git-ignored
`results/`, or to the paths the line names, which point into the temporary folder).

The lines are read from README.md, so a line added there is picked up. Each is run in a short
form: `RULES` appends arguments (argparse keeps an option's last value) to the line of the most
specific rule whose tokens it contains, starts a peer it needs, or says what a server or a waiting
command must show. A line no rule matches runs as written and must end within `UNRULED_S`: a long
one fails here, asking whoever added it for a rule. A line fails when it exits other than the rule
expects (an option it documents being refused is one such exit), or when an output it names
(`--out`, `--json`, `--plot`, `--record`, and the rule's `outputs`) is not written.

Run it alone with `pytest -m newcomer` (a few minutes on two cores).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.newcomer
UNRULED_S = 30.0  # [s] a line without a rule must end within this
COMMAND_S = 240.0  # [s] any one line
OUTPUT_FLAGS = ("--out", "--json", "--plot", "--record")
INPUTS = {"my_room.json": "docs/examples/obstacle_between.json"}  # files a line expects the user to have


@dataclass(frozen=True)
class Rule:
    args: tuple[str, ...] = ()  # appended; {port}: a free TCP port
    peer: str | None = None  # "controller" or "body", started at the line's endpoint before the line
    serve_s: float | None = None  # a server: still running after this long, then Ctrl-C ends it with 0
    expect: tuple[int, str] | None = None  # (exit status, text in its output) instead of exit 0
    outputs: tuple[str, ...] = ()  # files it writes by default that the README promises


RUN = ("--trials", "1", "--frames", "30")
RUN_OUT = ("results/run/results.json", "results/run/trials.png")
EVAL = ("--workers", "2")
RULES: dict[tuple[str, ...], Rule] = {
    ("controller", "--listen"): Rule(serve_s=4.0),
    ("controller", "--motor-kind"): Rule(args=("--listen", "{endpoint}"), serve_s=4.0),
    ("controller", "--live"): Rule(args=("--listen", "{endpoint}", "--live-port", "{port}"), serve_s=6.0),
    ("controller.timing",): Rule(args=("--steps", "50", "--naive-steps", "5", "--growth-steps", "50")),
    ("simhost", "run"): Rule(args=RUN, outputs=RUN_OUT),
    ("simhost", "run", "--connect"): Rule(args=RUN, peer="controller", outputs=RUN_OUT),
    ("simhost", "run", "--live"): Rule(args=(*RUN, "--hold", "1", "--live-port", "{port}"), outputs=RUN_OUT),
    ("simhost", "episodes"): Rule(args=("--motor", "discrete", "--n", "15"),
                                  outputs=("results/episodes/val_discrete.json",)),
    ("simhost", "episodes", "--scenes"): Rule(args=("--n", "2")),
    ("simhost", "conformance"): Rule(args=("--limit", "1", "--seeds", "0", "--frames", "40", *EVAL),
                                     outputs=("results/conformance/conformance.md",)),
    ("simhost", "kinematic"): Rule(args=("--trials", "1", "--frames", "60"), outputs=("results/kinematic/results.json",)),
    ("simhost", "speed"): Rule(args=("--frames", "30", "--motor", "discrete", "--render-frames", "0")),
    ("simhost", "robot-figures"): Rule(args=("--profile", "published")),
    ("simhost", "profile"): Rule(args=("--seconds", "1")),
    ("simhost", "soak"): Rule(args=("--minutes", "0.1", "--window", "3", "--frames", "60")),
    ("simhost", "fleet"): Rule(args=("--robots", "1", "--seconds", "2", "--frames", "60")),
    ("simhost", "partitions"): Rule(args=("--cases", "0", "--frames", "30")),
    ("simhost", "bench"): Rule(args=("--limit", "1", "--trials", "1", "--frames", "30", *EVAL)),
    ("simhost", "bench", "--quick"): Rule(args=("--limit", "1", "--trials", "1", "--frames", "30", *EVAL),
                                          outputs=("results/bench/summary.md",)),
    ("simhost", "bench", "--backend", "ray"): Rule(args=("--motor", "discrete", "--limit", "1", "--trials", "1",
                                                         "--frames", "30", "--workers", "1",
                                                         "--out", "results/bench_ray")),
    ("simhost", "scaling"): Rule(args=("--quick", "--workers", "1", "--transports", "inproc",
                                             "--backends", "local")),
    ("simhost", "sense-sweep"): Rule(args=("--motor", "discrete", "--limit", "1", "--trials", "1", "--frames", "30",
                                           *EVAL), outputs=("results/sense_sweep/one_in_out.md",)),
    ("simhost", "sweep"): Rule(args=("--trials", "1", "--frames", "60", *EVAL), outputs=("results/sweep/sweep.md",)),
    ("simhost", "report"): Rule(outputs=("results/report/results.md",)),
    ("simhost", "record"): Rule(args=("--trials", "1", "--frames", "30")),
    ("protocol.body_check",): Rule(args=("--seconds", "3", "--rate", "0"), peer="body"),
    ("deploy.ros2",): Rule(args=("--ros", "{endpoint2}", "--wait", "1"), expect=(2, "rmw_zenohd")),
    ("deploy.ros2.timing",): Rule(args=("--seconds", "3")),
}


def readme_commands(readme: Path = ROOT / "README.md") -> list[str]:
    """The command lines of the README's "Other commands" block, comments and continuations joined."""
    text = readme.read_text()
    block = re.search(r"## Other commands\s*\n+```sh\n(.*?)\n```", text, re.S)
    assert block, "README.md: no ```sh block under '## Other commands'"
    lines, pending = [], ""
    for raw in block.group(1).splitlines():
        if raw.rstrip().endswith("\\"):
            pending += raw.rstrip()[:-1] + " "
            continue
        tokens = shlex.split(pending + raw, comments=True)
        pending = ""
        if tokens:
            lines.append(shlex.join(tokens))
    return lines


def rule_for(tokens: list[str]) -> Rule | None:
    """The rule with the most tokens all present in the line, its module first."""
    module = tokens[tokens.index("-m") + 1] if "-m" in tokens else tokens[0]
    fitting = [k for k in RULES if k[0] == module and all(t in tokens for t in k[1:])]
    return RULES[max(fitting, key=len)] if fitting else None


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def clone(tmp_path_factory) -> Path:
    """The project's files (tracked and not ignored, as they are in the working tree) in a fresh git
    repository."""
    base = tmp_path_factory.mktemp("newcomer")
    work = base / "mbcx"
    tracked = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                             capture_output=True, check=True).stdout  # the working tree, as CI's clone is
    for name in filter(None, tracked.decode().split("\0")):
        source = ROOT / name
        if source.is_file():
            (work / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, work / name)
    git = ["git", "-c", "user.name=newcomer", "-c", "user.email=newcomer@localhost"]
    subprocess.run(["git", "init", "-q"], cwd=work, check=True)
    subprocess.run(["git", "add", "-A"], cwd=work, check=True)
    subprocess.run([*git, "commit", "-q", "-m", "clone"], cwd=work, check=True)
    (base / "files").mkdir()
    for name, source in INPUTS.items():
        shutil.copy2(work / source, base / "files" / name)
    return work


def prepare(line: str, work: Path) -> tuple[list[str], Rule | None, dict[str, str]]:
    """The line's arguments for this run: the interpreter, free endpoints, file names into the
    temporary folder, the rule's arguments appended."""
    tokens = shlex.split(line)
    assert tokens[0] == ".venv/bin/python", f"README line does not start with .venv/bin/python: {line}"
    rule = rule_for(tokens[1:])
    endpoints: dict[str, str] = {}
    files = work.parent / "files"
    args = []
    for token in tokens[1:]:
        if re.fullmatch(r"tcp/127\.0\.0\.1:\d+", token):
            token = endpoints.setdefault(token, f"tcp/127.0.0.1:{free_port()}")
        elif re.fullmatch(r"[\w.-]+\.(json|npz|mcap|png|csv)", token) and not (work / token).exists():
            token = str(files / token)  # a file of the user's own, in the temporary folder
        args.append(token)
    values = {"port": str(free_port()), "endpoint": f"tcp/127.0.0.1:{free_port()}",
              "endpoint2": f"tcp/127.0.0.1:{free_port()}"}
    if endpoints:
        values["endpoint"] = next(iter(endpoints.values()))
    args += [a.format(**values) for a in (rule.args if rule else ())]
    return [sys.executable, *args], rule, values


def outputs(args: list[str], rule: Rule | None) -> list[str]:
    """What the line names with an output flag (argparse keeps the last), and the rule's."""
    named = {a: args[i + 1] for i, a in enumerate(args[:-1]) if a in OUTPUT_FLAGS}
    return sorted(set(named.values()) | set(rule.outputs if rule else ()))


def start_peer(kind: str, endpoint: str, work: Path, env: dict) -> subprocess.Popen:
    if kind == "controller":
        cmd = [sys.executable, "-m", "controller", "--listen", endpoint, "--log-level", "WARNING"]
    else:  # the project's robot adapter with a synthetic camera: a body that ends after 90 frames
        cmd = [sys.executable, "deploy/robot_adapter.py", "--fake-camera", "--connect", endpoint, "--frames", "90",
               "--log-level", "WARNING"]
    return subprocess.Popen(cmd, cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


RAN: list[str] = []  # the lines run so far in this session, for the clean-clone check


@pytest.mark.parametrize("line", readme_commands())
def test_a_readme_command_does_what_it_says(line: str, clone: Path) -> None:
    RAN.append(line)
    args, rule, values = prepare(line, clone)
    env = {**os.environ, "PYTHONPATH": str(clone), "MPLBACKEND": "Agg"}
    peer = None
    if rule and rule.peer:
        peer = start_peer(rule.peer, values["endpoint"], clone, env)
    try:
        if rule and rule.serve_s is not None:
            proc = subprocess.Popen(args, cwd=clone, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    text=True)
            time.sleep(rule.serve_s)
            alive = proc.poll() is None
            proc.send_signal(signal.SIGINT)
            out, _ = proc.communicate(timeout=30)
            assert alive, f"{line}: the server exited early ({proc.returncode}):\n{out[-3000:]}"
            assert proc.returncode == 0, f"{line}: exit {proc.returncode} after Ctrl-C:\n{out[-3000:]}"
            return
        limit = COMMAND_S if rule else UNRULED_S
        try:
            done = subprocess.run(args, cwd=clone, env=env, capture_output=True, text=True, timeout=limit)
        except subprocess.TimeoutExpired:
            pytest.fail(f"{line}: still running after {limit:.0f} s"
                        + ("" if rule else "; add a shortening rule for it to RULES in tests/test_newcomer.py"))
    finally:
        if peer is not None:
            stop(peer)
    text = done.stdout + done.stderr
    status, said = rule.expect if rule and rule.expect else (0, "")
    refused = re.search(r"unrecognized arguments: .*|invalid choice: .*", done.stderr)
    assert not refused, f"{line}: a documented option was refused: {refused.group(0)}"
    assert done.returncode == status, f"{line}: exit {done.returncode}, expected {status}:\n{text[-3000:]}"
    assert said in text, f"{line}: expected {said!r} in its output:\n{text[-3000:]}"
    missing = [p for p in outputs(args, rule) if not (clone / p).exists()]
    assert not missing, f"{line}: did not write {missing}:\n{text[-2000:]}"


def test_the_clean_clone_stays_clean(clone: Path) -> None:
    """After every README command has run with its defaults: no tracked file changed, no untracked
    file outside the ignored `results/`. Runs after the commands (it is defined after them)."""
    assert RAN == readme_commands(), "run the whole module (pytest -m newcomer): the check needs every command run"
    status = subprocess.run(["git", "status", "--porcelain"], cwd=clone, capture_output=True, text=True,
                            check=True).stdout
    assert status == "", f"the commands wrote into the project:\n{status}"


def test_the_readme_block_is_read() -> None:
    lines = readme_commands()
    assert len(lines) >= 25 and all(line.startswith(".venv/bin/python -m ") for line in lines), lines
    assert rule_for(shlex.split(".venv/bin/python -m simhost run --live")[1:]) is RULES[("simhost", "run", "--live")]
    assert rule_for(["-m", "simhost", "--help"]) is None
