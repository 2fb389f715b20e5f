"""Op by op: which of the vision's operations give other bits on aarch64 than on x86-64.

    python -m tests.cross_arch.ops run OUT.npz                 # on each machine (the same inputs)
    python -m tests.cross_arch.ops compare X86.npz ARM.npz [--json PATH]

Each cv2 and numpy operation the vision and the MB make, on the same seeded inputs at 64 and 256 px
(uniform noise, and the benchmark's textured frames with blocks), and the portable versions of the
four that differ (``controller/portable_cv2.py``). ``compare`` prints, per operation, the share of
output values that differ between the two files and the largest difference.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from controller.timing import make_frames
from controller.mushroom_body import kwta, quantise
from controller.portable_cv2 import AreaF32, GreyF32, LinearF32, LinearU8
from protocol.helpers.cli_errors import OneLineParser, run_main


def inputs(size: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(size)
    return {"noise": rng.integers(0, 256, (size, size, 3), dtype=np.uint8),
            "frame": make_frames(3, size, size, size)[2]}


def operations(rgb: np.ndarray) -> dict[str, Callable[[], np.ndarray]]:
    """name → the operation on this frame (the vision's steps, each on its own input)."""
    grey8 = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    grey = grey8.astype(np.float32) * np.float32(1 / 255)  # the same float grey on both machines
    dog8 = cv2.GaussianBlur(grey8, (13, 13), 1.0) - cv2.GaussianBlur(grey8, (13, 13), 2.0)
    signed = cv2.GaussianBlur(grey, (13, 13), 1.0) - cv2.GaussianBlur(grey, (13, 13), 2.0)
    energy = np.square(cv2.GaussianBlur(grey, (0, 0), 1.0, borderType=cv2.BORDER_REFLECT)
                       - cv2.GaussianBlur(grey, (0, 0), 2.0, borderType=cv2.BORDER_REFLECT))
    shape = grey8.shape
    resize_u8 = LinearU8(shape, (33, 33))
    q = np.zeros((33, 33), np.uint16)
    x = (energy[:33, :33] / max(float(energy.max()), 1e-12)).reshape(-1).copy()
    activations = np.random.default_rng(1).integers(0, 3000, 32000).astype(np.uint16)
    return {
        "cvtColor RGB2GRAY uint8": lambda: cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY),
        "cvtColor RGB2GRAY float32": lambda: cv2.cvtColor(rgb.astype(np.float32), cv2.COLOR_RGB2GRAY),
        "GaussianBlur uint8 13x13": lambda: cv2.GaussianBlur(grey8, (13, 13), 2.0),
        "GaussianBlur float32 13x13": lambda: cv2.GaussianBlur(grey, (13, 13), 2.0),
        "GaussianBlur float32 reflect": lambda: cv2.GaussianBlur(grey, (0, 0), 2.0, borderType=cv2.BORDER_REFLECT),
        "resize INTER_LINEAR uint8": lambda: cv2.resize(dog8, (33, 33), interpolation=cv2.INTER_LINEAR),
        "resize INTER_LINEAR_EXACT uint8": lambda: cv2.resize(dog8, (33, 33), interpolation=cv2.INTER_LINEAR_EXACT),
        "resize INTER_LINEAR float32": lambda: cv2.resize(signed, (33, 33), interpolation=cv2.INTER_LINEAR),
        "resize INTER_AREA float32": lambda: cv2.resize(energy, (33, 33), interpolation=cv2.INTER_AREA),
        "portable grey float32": lambda: GreyF32().new(rgb),
        "portable resize INTER_LINEAR uint8": lambda: resize_u8(dog8[resize_u8.source_rows]),
        "portable resize INTER_LINEAR float32": lambda: LinearF32(shape, (33, 33))(signed),
        "portable resize INTER_AREA float32": lambda: AreaF32(shape, (33, 33))(energy),
        "numpy quantise (PN rates to 8 bits)": lambda: quantise(x.copy(), q.reshape(-1)).copy(),
        "kWTA (numpy partition)": lambda: kwta(activations, 320, np.empty(32000, np.int32), np.empty(320, np.int32)),
    }


def run(out: Path) -> None:
    arrays = {}
    for size in (64, 256):
        for kind, rgb in inputs(size).items():
            for name, op in operations(rgb).items():
                arrays[f"{size}|{kind}|{name}"] = op()
    np.savez_compressed(out, machine=np.array(platform.machine()), **arrays)


def compare(a_path: Path, b_path: Path) -> dict:
    a, b = np.load(a_path), np.load(b_path)
    rows: dict[str, dict] = {}
    for key in a.files:
        if key == "machine":
            continue
        size, kind, name = key.split("|")
        x, y = a[key], b[key]
        if x.shape != y.shape or x.dtype != y.dtype:
            raise ValueError(f"{key}: {x.dtype} {x.shape} against {y.dtype} {y.shape}")
        bytes_x = np.ascontiguousarray(x).view(np.uint8).reshape(x.size, -1)
        bytes_y = np.ascontiguousarray(y).view(np.uint8).reshape(y.size, -1)
        differ = int(np.count_nonzero((bytes_x != bytes_y).any(axis=1)))  # values whose bits differ
        row = rows.setdefault(name, {"values": 0, "differ": 0, "max_abs_diff": 0.0})
        row["values"] += int(x.size)
        row["differ"] += differ
        if differ:
            row["max_abs_diff"] = max(row["max_abs_diff"], float(np.max(np.abs(x.astype(np.float64) - y))))
    for row in rows.values():
        row["share_differ"] = round(row["differ"] / row["values"], 4)
    return {"machines": [str(a["machine"]), str(b["machine"])], "sizes": [64, 256],
            "inputs": ["uniform noise RGB", "controller.timing frame (seed = size)"], "ops": rows}


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.ops", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("out", type=Path)
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    c.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    if args.command == "run":
        run(args.out)
        return 0
    result = compare(args.a, args.b)
    print(f"{'operation':40} {'values':>7} {'differ':>7} {'share':>7} {'max |Δ|':>10}   ({' vs '.join(result['machines'])})")
    for name, row in result["ops"].items():
        print(f"{name:40} {row['values']:>7} {row['differ']:>7} {row['share_differ']:>7.2%} {row['max_abs_diff']:>10.3g}")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.ops", main))
