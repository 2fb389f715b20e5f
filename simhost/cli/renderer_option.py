"""`--renderer gl|tiny|auto`, the one option every command that renders takes (`simhost.world.camera`)."""

from __future__ import annotations

import argparse

from simhost.world.camera import RENDERER_CHOICES, resolve_renderer


def add_renderer_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--renderer", choices=RENDERER_CHOICES, default="auto",
                   help="the camera: gl (OpenGL through EGL: Mesa's llvmpipe without a GPU), tiny (pybullet's"
                        " TinyRenderer, the renderer of the results before the GL camera) or auto (default: gl"
                        " where an EGL context can be created, else tiny, saying why)")


def renderer_from(args: argparse.Namespace) -> str:
    """"gl" or "tiny": what `--renderer` resolves to on this machine; exits with the reason when gl
    was asked for and cannot run."""
    try:
        return resolve_renderer(args.renderer)
    except ValueError as exc:
        raise SystemExit(f"--renderer: {exc}") from None
