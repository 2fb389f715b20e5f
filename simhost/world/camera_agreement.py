"""Do the two renderers see the same world in the same place? Segmentation (the body seen in each
pixel) from `tiny` and from `gl` at the same camera poses, and a side-by-side picture.

`python -m simhost.world.camera_agreement --out docs/figures/gl_vs_tiny.png` draws the picture
(and prints the agreement per validation scene); `tests/simhost/world/test_gl_camera.py` requires the
agreement.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from protocol.helpers.cli_errors import OneLineParser, run_main
from simhost.world.engine import World, WorldSettings
from simhost.world.occupancy import RobotShape, inflate, occupancy_for_robot
from simhost.world.discrete_robot import DiscreteSettings
from simhost.world.velocity_robot import VelocitySettings
from simhost.world.scene_model import Scene

CAMERA_HEIGHTS = (DiscreteSettings().camera_height, VelocitySettings().camera_height)  # [m] the robots' cameras


@dataclass(frozen=True)
class CameraPose:
    x: float
    y: float
    z: float
    yaw: float


CLEARANCE = 0.15  # [m] beyond the discrete robot's radius, see sample_poses


def sample_poses(scene: Scene, n: int, seed: int) -> list[CameraPose]:
    """`n` camera poses where a robot can stand (free cells of the discrete robot's grid, kept
    CLEARANCE further from obstacles), half at each robot's camera height, yaw uniform.

    Why the clearance: within ~0.2 m of a wide surface TinyRenderer drops triangles that reach far
    outside its view (a box face 0.17 m ahead of the camera vanishes from its frame, GL draws it),
    and one such pose weighs on a scene's agreement. Those are TinyRenderer's errors, not
    disagreements about where the world is."""
    cylinder = DiscreteSettings()  # the discrete robot's footprint: poses where a robot can be
    grid = inflate(occupancy_for_robot(scene, RobotShape(cylinder.radius, cylinder.height)), CLEARANCE)
    free = np.argwhere(~grid.occupied)
    if len(free) == 0:
        raise ValueError(f"{scene.scene_id}: no free cell to put a camera in")
    rng = np.random.default_rng(seed)
    poses = []
    heights = list(CAMERA_HEIGHTS)
    for k in range(n):
        row, col = free[rng.integers(len(free))]
        x, y = grid.cell_to_world(int(row), int(col))
        poses.append(CameraPose(x, y, heights[k % len(heights)], float(rng.uniform(-np.pi, np.pi))))
    return poses


def segmentation_agreement(world: World, poses: list[CameraPose], size: int = 64) -> np.ndarray:
    """Per pose, the share of pixels where both renderers see the same body (or both nothing)."""
    out = []
    for c in poses:
        a = world.segmentation(c.x, c.y, c.z, c.yaw, width=size, height=size, renderer="tiny")
        b = world.segmentation(c.x, c.y, c.z, c.yaw, width=size, height=size, renderer="gl")
        out.append(float(np.mean(a == b)))
    return np.asarray(out)


def side_by_side(scenes: list[Scene], path: Path, size: int = 128, seed: int = 0) -> None:
    """One row a scene: tiny's frame, gl's frame, and the pixels whose body differs (red)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(scenes), 3, figsize=(7.5, 2.6 * len(scenes)), dpi=110, squeeze=False)
    for row, scene in zip(axes, scenes):
        pose = sample_poses(scene, 1, seed)[0]
        with World(scene, WorldSettings(renderer="tiny")) as tiny, World(scene, WorldSettings(renderer="gl")) as gl:
            a = tiny.render(pose.x, pose.y, pose.z, pose.yaw, width=size, height=size)
            b = gl.render(pose.x, pose.y, pose.z, pose.yaw, width=size, height=size)
            sa = gl.segmentation(pose.x, pose.y, pose.z, pose.yaw, width=size, height=size, renderer="tiny")
            sb = gl.segmentation(pose.x, pose.y, pose.z, pose.yaw, width=size, height=size, renderer="gl")
        diff = np.where((sa != sb)[..., None], np.array([220, 30, 30], np.uint8), (b // 3).astype(np.uint8))
        for ax, img, title in zip(row, (a, b, diff), ("tiny (TinyRenderer)", "gl (moderngl, EGL)",
                                                        f"body differs: {np.mean(sa != sb):.1%} of pixels")):
            ax.imshow(img)
            ax.set_title(f"{scene.scene_id}: {title}" if title.startswith("tiny") else title, fontsize=8)
            ax.axis("off")
    fig.suptitle(f"The same camera ({size}×{size} px, 90° field of view) drawn by both renderers", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    from simhost.world.scene_sets import validation_scene, validation_scene_seeds

    p = OneLineParser(description=__doc__)
    p.add_argument("--out", type=Path, default=Path("docs/figures/gl_vs_tiny.png"))
    p.add_argument("--poses", type=int, default=20, help="poses per validation scene")
    args = p.parse_args(argv)
    ids = list(validation_scene_seeds())
    for sid in ids:
        scene = validation_scene(sid)
        with World(scene, WorldSettings(renderer="gl")) as world:
            agree = segmentation_agreement(world, sample_poses(scene, args.poses, seed=1))
        print(f"{sid}: segmentation agrees on {agree.mean():.2%} of pixels (worst pose {agree.min():.2%})")
    side_by_side([validation_scene(s) for s in ("val_00", "val_05", "val_11")], args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main("simhost.world.camera_agreement", main))


__all__ = ["CameraPose", "sample_poses", "segmentation_agreement", "side_by_side"]
