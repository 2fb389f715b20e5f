"""The options the commands share, each defined once: the motor kind, the task, a run's frames and
trials, the controller's agent settings, the camera, the robot's chassis, the link to a controller
and the output. Each `add_*` puts one option (or one group) on a parser; the `*_from` functions
turn the parsed values into the settings the layers below take whole (`SimBodySettings`, `Task`).

Every mistake is a `UsageError` naming the option (one line and exit status 2, `protocol.helpers.cli_errors`).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from controller.settings import AgentSettings
from protocol.helpers.cli_errors import UsageError, add_renamed_option
from protocol.messages import FRAME_SIDE, MAX_IMAGE_SIDE
from protocol.motors import DEFAULT_MOTOR
from simhost.senses.parse import parse_senses
from simhost.senses.settings import SenseSettings
from simhost.world.motors import sim_motor, sim_motor_names
from simhost.task.tasks import MAX_FRAMES, TASKS, Task, task_named
from simhost.world.camera import DEFAULT_RENDERER, MIN_SIDE, RENDERER_CHOICES, CameraSettings, resolve_renderer
from simhost.world.engine import WorldSettings
from simhost.world.sim_body import SimBodySettings

ALL_MOTORS = "all"  # --motor all: every kind the command can run (the old spelling "both" still works)
OLD_CHASSIS = {"published": "freight", "scaled": "puck"}  # --velocity-robot's values, as --chassis names them


# --- the motor kind ------------------------------------------------------------------------------

def add_motor_option(p: argparse.ArgumentParser, default: str = DEFAULT_MOTOR, every: bool = False,
                     help: str = "") -> None:
    """`--motor KIND` (old spelling `--robot`), from the registry (`simhost.world.motors`); `every`: also
    `all` (each kind in turn)."""
    choices = (*sim_motor_names(), *((ALL_MOTORS, "both") if every else ()))
    add_renamed_option(p, "--motor", "--robot", choices=choices, default=default,
                       help=help or "the motor kind" + (f" ({ALL_MOTORS}: every one)" if every else ""))


def motors_from(args: argparse.Namespace) -> tuple[str, ...]:
    """The kinds `--motor` names: one, or every registered kind for `all`."""
    return sim_motor_names() if args.motor in (ALL_MOTORS, "both") else (args.motor,)


# --- the task and the length of a run ---------------------------------------------------------------

def add_task_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--task", choices=tuple(TASKS), default=None,
                   help="how trials are scored (simhost/task/tasks.py); default each motor kind's own: "
                        + ", ".join(f"{m} {sim_motor(m).task}" for m in sim_motor_names()))


def add_frames_option(p: argparse.ArgumentParser, default: int | None = None, help: str = "") -> None:
    """`--frames N`: the frames a trial may take (default: the task's, 500)."""
    p.add_argument("--frames", type=_positive_int, default=default, metavar="N",
                   help=help or f"max frames per trial (default {default if default is not None else 'the task''s'},"
                                f" {MAX_FRAMES} in every task)")


def add_trials_option(p: argparse.ArgumentParser, default: int | None, help: str = "") -> None:
    p.add_argument("--trials", type=_positive_int, default=default, metavar="N",
                   help=help or f"max trials of an episode (default {default})")


def task_from(args: argparse.Namespace, motor: str, frames: int | None = None) -> Task:
    """The task a run of `motor` is scored by: `--task`, else the kind's default; its frame limit
    `frames` (or `--frames`) when given."""
    task = task_named(getattr(args, "task", None) or sim_motor(motor).task)
    limit = frames if frames is not None else getattr(args, "frames", None)
    return replace(task, max_frames=limit) if limit is not None else task


# --- the controller's settings ---------------------------------------------------------------------

def agent_settings_arg(text: str) -> dict:
    """`--agent`: a JSON object of controller settings beyond the variant (`controller/settings.py`
    checks each by name now, not when the episode starts)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc.msg} at character {exc.pos})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object, got {type(value).__name__}")
    try:  # names and types checked now (variant: the run's own)
        for motor in sim_motor_names():  # a legacy value may read per motor (controller.settings.current_names)
            AgentSettings.from_mapping({**value, "variant": value.get("variant", "full")}, motor)
    except (ValueError, TypeError) as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return value


def add_agent_option(p: argparse.ArgumentParser, help: str = "", owned: tuple[str, ...] = ()) -> None:
    """`--agent JSON`; `owned`: settings each run of the command sets itself, refused here."""
    def parse(text: str) -> dict:
        value = agent_settings_arg(text)
        clash = sorted(k for k in value if k in owned)
        if clash:
            raise argparse.ArgumentTypeError(f"{', '.join(clash)} is set by each run of this command; leave it out")
        return value

    p.add_argument("--agent", type=parse, default={}, metavar="JSON",
                   help=help or 'more controller settings, a JSON object, e.g. \'{"profile": "mbcx"}\' or'
                                ' \'{"phi_lowpass": 0.95}\' (controller/settings.py)')


# --- the body: camera and chassis ------------------------------------------------------------------

def camera_side(text: str) -> int:
    """A camera side in pixels from the command line (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a whole number of pixels, {MIN_SIDE} to {MAX_IMAGE_SIDE}, got {text!r}") from None
    if not MIN_SIDE <= value <= MAX_IMAGE_SIDE:
        raise argparse.ArgumentTypeError(f"expected a whole number of pixels, {MIN_SIDE} to {MAX_IMAGE_SIDE}, got {value}")
    return value


def add_camera_options(p: argparse.ArgumentParser, renderer: bool = True) -> None:
    """`--size PX` and (for a body that pybullet draws) `--renderer gl|tiny|auto`."""
    p.add_argument("--size", type=camera_side, default=FRAME_SIDE, metavar="PX",
                   help=f"[px] the camera's side (default {FRAME_SIDE}, the authors' frames; 64: faster to evaluate"
                        " on a CPU, docs/model-choices.md \"The frame size\")")
    if not renderer:
        return
    p.add_argument("--renderer", choices=RENDERER_CHOICES, default=DEFAULT_RENDERER,
                   help="the camera: gl (OpenGL through EGL: Mesa's llvmpipe without a GPU), tiny (pybullet's"
                        " TinyRenderer, on the CPU: the renderer of the results marked tiny) or auto (default: gl"
                        " where an EGL context can be created, else tiny, saying why)")


def add_senses_options(p: argparse.ArgumentParser) -> None:
    """`--senses ideal|typical|FILE.json` and `--sense SECTION.SETTING=VALUE` (repeated): what the
    robot measures, apart from what the world is (docs/senses.md)."""
    p.add_argument("--senses", default="ideal", metavar="SET",
                   help="what the robot measures (docs/senses.md): ideal (default: the truth, exact steps), typical"
                        " (each robot's real counterpart: odometry with a gyro, bumper zones, a noisy camera,"
                        " noisy motors) or a FILE.json of {section: {setting: value}} over ideal")
    p.add_argument("--sense", action="append", default=[], metavar="SECTION.SETTING=VALUE",
                   help="one setting over --senses, e.g. odometry.gyro_drift_deg_min=0 (repeat for more)")


def senses_from(args: argparse.Namespace, motor: str) -> SenseSettings:
    """The senses `--senses` and `--sense` give `motor`'s robot (a UsageError naming what is wrong)."""
    try:
        return parse_senses(args.senses, args.sense, motor)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def senses_record(bodies: list[SimBodySettings]) -> dict:
    """What run.json records of the bodies' senses: {motor: the settings away from ideal} for each
    body that is not ideal ({} when all are: a directory made before senses reads the same)."""
    return {"senses": {b.motor: b.senses.changes() for b in bodies if not b.senses.is_ideal}}


def renderer_from(args: argparse.Namespace) -> str:
    """"gl" or "tiny": what `--renderer` resolves to on this machine (a UsageError saying why when
    gl was asked for and cannot run)."""
    try:
        return resolve_renderer(args.renderer)
    except ValueError as exc:
        raise UsageError(f"--renderer: {exc}") from None


def _all_chassis() -> dict[str, str]:
    """Every build's name -> the kind it is of."""
    return {name: m for m in sim_motor_names() for name in sim_motor(m).chassis}


def _chassis(text: str) -> str:
    name = OLD_CHASSIS.get(text, text)
    if name not in _all_chassis():
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(_all_chassis())}, got {text!r}")
    return name


def add_chassis_option(p: argparse.ArgumentParser) -> None:
    """`--chassis NAME` (old spelling `--velocity-robot`): the build of the kind that has it; every
    other kind keeps its default."""
    add_renamed_option(p, "--chassis", "--velocity-robot", type=_chassis, default=None, metavar="NAME",
                       help="a robot's build (default each kind's first): "
                            + "; ".join(f"{m}: {', '.join(sim_motor(m).chassis)}" for m in sim_motor_names())
                            + " (velocity: freight, the authors' full-mass Freight at 0.3 scale, docs/model.md V9-V10;"
                              " puck, its mass scaled with its size; the old values published and scaled still read)")


def chassis_from(args: argparse.Namespace, motor: str):
    """The robot settings of `--chassis` for `motor`, or None (its default) when the build is another kind's."""
    name = getattr(args, "chassis", None)
    record = sim_motor(motor)
    return record.build(name) if name is not None and name in record.chassis else None


def camera_from(args: argparse.Namespace, enabled: bool = True) -> CameraSettings:
    return CameraSettings(width=args.size, height=args.size, enabled=enabled)


def body_from(args: argparse.Namespace, motor: str, seed: int = 0) -> SimBodySettings:
    """The simulated body `args` describe for `motor`: the camera (`--size`), the world's renderer
    (`--renderer`, resolved here), the robot's build (`--chassis`), its senses (`--senses`, `--sense`)."""
    return SimBodySettings(motor=motor, robot=chassis_from(args, motor), camera=camera_from(args),
                           world=WorldSettings(renderer=renderer_from(args)), senses=senses_from(args, motor), seed=seed)


# --- the link to a controller, and the output -------------------------------------------------------

def add_robot_id_option(p: argparse.ArgumentParser, default: str = "robot0") -> None:
    """`--robot-id`: the namespace mbcx/<robot-id> (`--robot` is the old spelling of `--motor` here)."""
    p.add_argument("--robot-id", default=default, help=f"namespace mbcx/<robot-id> (default {default})")


def add_link_options(p: argparse.ArgumentParser, robot_id: str = "robot0") -> None:
    """`--robot-id`, `--connect` and `--wait`: the link to a controller the command starts, or to one running."""
    add_robot_id_option(p, robot_id)
    p.add_argument("--connect", default=None, metavar="ENDPOINT",
                   help="drive a controller already running there (e.g. tcp/127.0.0.1:7447) instead of"
                        " starting one")
    p.add_argument("--wait", type=float, default=30.0, metavar="SECONDS",
                   help="[s] how long to wait for the controller (with --connect: one you started) before giving up")


def add_out_option(p: argparse.ArgumentParser, default: Path | None, help: str = "") -> None:
    p.add_argument("--out", type=Path, default=default, help=help or f"where results go (default {default})")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {value}")
    return value


positive_int = _positive_int  # argparse type of any count ≥ 1
