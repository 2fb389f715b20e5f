"""The architecture's rule (README, Layout): imports flow controller → protocol ← simhost. Checked in a fresh interpreter."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

WALK = """
import importlib, pkgutil, sys
import {package}
for m in pkgutil.walk_packages({package}.__path__, '{package}.'):
    if m.name not in {skip!r}:
        importlib.import_module(m.name)
print(' '.join(sorted({{m.split('.')[0] for m in sys.modules}})))
"""


def imported_roots(package: str, skip: tuple[str, ...] = ()) -> set[str]:
    out = subprocess.run([sys.executable, "-c", WALK.format(package=package, skip=skip)], cwd=ROOT,
                         capture_output=True, text=True, check=True, timeout=120)
    return set(out.stdout.split())


def imported_names(path: Path) -> list[str]:
    """The modules a source file imports (at any depth of the file)."""
    names: list[str] = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            names.append(node.module or "")
    return names


def modules_importing(package: str, name: str) -> set[str]:
    """Modules of `package` whose source imports `name` (at any depth of the file)."""
    found = set()
    for path in (ROOT / package).rglob("*.py"):
        if any(n == name or n.startswith(name + ".") for n in imported_names(path)):
            found.add(".".join(path.relative_to(ROOT).with_suffix("").parts))
    return found


def test_controller_needs_nothing_of_the_simulator() -> None:
    roots = imported_roots("controller")
    assert not roots & {"pybullet", "matplotlib", "simhost", "tqdm", "skfmm"}, roots & {"pybullet", "matplotlib", "simhost"}
    assert not roots & {"foxglove", "mcap", "websockets"}, "the live view is a separate command (python -m protocol.liveview)"
    assert "ray" not in roots, "the cluster backend is the simulator host's (simhost.experiments.ray_backend)"
    assert "protocol" in roots


def test_protocol_imports_neither_side() -> None:
    roots = imported_roots("protocol")
    assert not roots & {"controller", "simhost", "pybullet"}


def test_protocol_messages_are_plain_data() -> None:
    out = subprocess.run([sys.executable, "-c", "import sys, protocol.messages, protocol.codec;"
                          "print(' '.join(m.split('.')[0] for m in sys.modules))"],
                         cwd=ROOT, capture_output=True, text=True, check=True, timeout=60)
    assert "zenoh" not in out.stdout.split()


SETTINGS_MODULES = {"controller.settings", "controller.profiles"}  # plain data: what a controller can run


def test_simhost_runs_the_controller_only_through_its_in_process_transport() -> None:
    """simhost talks to the controller over the protocol; the one module that runs it in the same
    process (batch evaluation) is `simhost.transport.inproc`, itself imported only when
    an in-process link is opened. Elsewhere simhost may read the controller's settings — plain data,
    the names and profiles an EpisodeStart may carry (the benchmark picks its runs by the profile,
    the report names the rules) — and nothing else of it; the task layer not even that."""
    runtime = {m for m in modules_importing("simhost", "controller")
               if modules_importing_other_than(m, SETTINGS_MODULES)}
    assert runtime == {"simhost.transport.inproc"}
    loaded = imported_modules("simhost", "controller", skip=("simhost.transport.inproc",))
    assert loaded <= SETTINGS_MODULES | {"controller"}, loaded


def test_the_task_layer_reads_nothing_of_the_controller() -> None:
    """How a trial is scored is the task's (`simhost/task/tasks.py`), never the agent's: no module of
    simhost.task imports the controller, and importing them all loads none of it."""
    assert {m for m in modules_importing("simhost", "controller") if m.startswith("simhost.task")} == set()
    assert imported_modules("simhost.task", "controller") == set()


def test_the_task_test_sees_a_task_module_reading_the_agent(tmp_path, monkeypatch) -> None:
    """The check above reads real sources: a task module importing the controller's settings is found."""
    import shutil

    copy = tmp_path / "simhost"
    shutil.copytree(ROOT / "simhost", copy, ignore=shutil.ignore_patterns("data", "__pycache__"))
    (copy / "task" / "judge.py").write_text("from controller.profiles import PROFILES\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert "simhost.task.judge" in modules_importing("simhost", "controller")


PYBULLET_MODULES = {"simhost.world.engine", "simhost.world.robot_bodies"}  # the world and the robot bodies it builds


def test_only_the_world_talks_to_pybullet() -> None:
    """`World` (`simhost/world/engine.py`, with the robots' bodies it builds in `robot_bodies.py`) is the
    one gateway to pybullet: the robots and everything else in simhost use its accessors."""
    assert modules_importing("simhost", "pybullet") == PYBULLET_MODULES


def test_the_pybullet_test_sees_a_robot_calling_pybullet(tmp_path, monkeypatch) -> None:
    """The check above reads real sources: a robot module importing pybullet in a function is found."""
    import shutil

    copy = tmp_path / "simhost"
    shutil.copytree(ROOT / "simhost", copy, ignore=shutil.ignore_patterns("data", "__pycache__"))
    robot = copy / "world" / "discrete_robot.py"
    robot.write_text(robot.read_text() + "\n\ndef _direct(body: int) -> None:\n    import pybullet as p\n    p.removeBody(body)\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert modules_importing("simhost", "pybullet") == PYBULLET_MODULES | {"simhost.world.discrete_robot"}


def modules_importing_other_than(module: str, allowed: set[str]) -> bool:
    """Whether `module`'s source imports a controller module outside `allowed`."""
    names = imported_names((ROOT / Path(*module.split("."))).with_suffix(".py"))
    return any((n == "controller" or n.startswith("controller.")) and n not in allowed for n in names)


def imported_modules(package: str, prefix: str, skip: tuple[str, ...] = ()) -> set[str]:
    """Modules named `prefix`… in sys.modules after importing every module of `package` (fresh interpreter)."""
    code = WALK.format(package=package, skip=skip).replace(
        "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))",
        f"print(' '.join(sorted(m for m in sys.modules if m == {prefix!r} or m.startswith({prefix!r} + '.'))))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True, timeout=120)
    return set(out.stdout.split())


MODEL_MODULES = ["controller.settings", "controller.vision", "controller.mushroom_body",
                 "controller.memory_consolidation", "controller.memory_store",
                 "controller.central_complex", "controller.agent", "controller.timing"]


def test_model_code_needs_no_transport() -> None:
    """The model's mathematics is usable without Zenoh (a port or a notebook needs only numpy/cv2)."""
    code = "".join(f"import {m}\n" for m in MODEL_MODULES) + "import sys; print(' '.join(m.split('.')[0] for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True, timeout=120)
    assert not set(out.stdout.split()) & {"pybullet", "matplotlib", "simhost", "zenoh", "psutil"}


def test_the_processes_the_controller_starts_run_nothing_of_the_simulator() -> None:
    """The controller starts one child, the live view (`--live`): the command it builds runs a
    module that loads neither simhost nor the physics engine (the README's promise: a robot runs
    the controller and nothing else of ours but `protocol` and that view). Which controller modules
    start processes is read from their source, so a new one is covered or fails here."""
    starting = {m for m in modules_importing("controller", "subprocess")}
    assert starting == {"controller.live_view"}, starting
    from controller.live_view import live_view_command

    command = live_view_command("tcp/127.0.0.1:7447", "robot0", 8765)
    module = command[command.index("-m") + 1]
    code = (f"import sys, runpy, importlib; importlib.import_module({module!r}); "
            f"spec = importlib.util.find_spec({module!r} + '.__main__'); spec and importlib.import_module(spec.name);"
            " import protocol.liveview.server, protocol.liveview.channels, protocol.liveview.stream, protocol.liveview.markers;"
            " print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True,
                         timeout=60)
    roots = set(out.stdout.split())
    assert "foxglove" in roots and "protocol" in roots
    assert not roots & {"simhost", "pybullet", "matplotlib", "controller", "skfmm", "tqdm"}, roots

# simhost's own order (docs/architecture.md): a package imports only packages of a lower rank; the
# four of rank 3 are siblings that do not import one another, but for the one pair named below.
SIMHOST_RANKS = {"senses": -1, "world": 0, "task": 1, "transport": 2, "experiments": 3, "perf": 3, "viz": 3, "gym": 3,
                 "cli": 4}
SIBLING_IMPORTS = {("perf", "viz"): "the live-view benchmark (perf.live_view) times the live view it starts"}


def simhost_imports() -> set[tuple[str, str, str]]:
    """(importing module, its simhost package, the simhost package it imports), from the source."""
    found = set()
    for path in (ROOT / "simhost").rglob("*.py"):
        parts = path.relative_to(ROOT / "simhost").parts
        if len(parts) < 2:
            continue  # simhost/__main__.py, __init__.py: the entry point, above every package
        for name in imported_names(path):
            bits = name.split(".")
            if bits[0] == "simhost" and len(bits) > 1 and bits[1] != parts[0]:
                found.add((".".join(("simhost", *path.relative_to(ROOT / "simhost").with_suffix("").parts)),
                           parts[0], bits[1]))
    return found


def test_simhost_packages_import_only_down_the_order() -> None:
    assert {p.name for p in (ROOT / "simhost").iterdir() if (p / "__init__.py").exists()} == set(SIMHOST_RANKS)
    wrong = sorted(f"{module} imports simhost.{to}" for module, at, to in simhost_imports()
                   if SIMHOST_RANKS[to] > SIMHOST_RANKS[at]
                   or (SIMHOST_RANKS[to] == SIMHOST_RANKS[at] and (at, to) not in SIBLING_IMPORTS))
    assert not wrong, wrong


def test_the_order_test_sees_an_import_up_the_order(tmp_path, monkeypatch) -> None:
    """The check above reads real sources: an upward import placed in a copy is found."""
    import shutil

    copy = tmp_path / "simhost"
    shutil.copytree(ROOT / "simhost", copy, ignore=shutil.ignore_patterns("data", "__pycache__"))
    (copy / "world" / "upward.py").write_text("from simhost.cli import main\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert ("simhost.world.upward", "world", "cli") in simhost_imports()


def test_nothing_imports_a_command_line_module_for_its_helpers() -> None:
    """simhost.cli modules are entry points: what another module needs lives below them (no re-exports)."""
    outside = {m for m in modules_importing("simhost", "simhost.cli") if not m.startswith("simhost.cli")}
    outside |= modules_importing("deploy", "simhost.cli")
    assert outside <= {"simhost.__main__"}, outside
    for path in (ROOT / "simhost" / "cli").glob("*.py"):
        assert "__all__" not in path.read_text(), f"{path.name}: a command module re-exports"
