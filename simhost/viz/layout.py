"""The Foxglove / Lichtblick layout for this project's channels (`viz/channels.py`), built with the
SDK's layout types: the 3D scene (walls, obstacles, goal, collisions, the robot's frame and its
path) beside the camera, the MB signals z_L, z_R and φ plotted over time, and the events.

    python -m simhost.viz.layout --out docs/foxglove/layout.json [--robot-id robot0]

Import the file in Foxglove or Lichtblick (Layouts → Import) and open a recording or the live view.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from foxglove import layouts as L

from protocol.helpers.atomic_files import write_text
from protocol.helpers.cli_errors import OneLineParser, add_renamed_option, run_main
from protocol.liveview.channels import BASE_LINK

DEFAULT_OUT = Path("docs/foxglove/layout.json")


def panels(robot_id: str = "robot0") -> dict[str, object]:
    """The four panels, by the classic layout's panel ids (`<type>!<name>`), as SDK layout types."""
    mb = f"/{robot_id}/mb"
    three_d = L.ThreeDeePanel(title="scene, pose and path", config=L.ThreeDeeConfig(
        follow_tf=BASE_LINK, follow_mode="follow-position",
        camera_state=L.ThreeDeeCameraState(distance=9.0, perspective=True, phi=35.0, theta_offset=90.0),
        topics={
            "/scene": L.BaseRendererSceneUpdateTopicSettings(visible=True),
            f"/{robot_id}/path": L.BaseRendererPosesTopicSettings(visible=True, type="line", line_width=0.04,
                                                               gradient=("#1f77b4", "#1f77b4")),
            f"/{robot_id}/goal": L.BaseRendererPoseTopicSettings(visible=True, type="arrow", color="#f0b400"),
        }))
    camera = L.ImagePanel(title="camera", config=L.ImageConfig(image_mode=L.ImageModeConfig(image_topic=f"/{robot_id}/camera")))
    series = [("z_left", "z_L", "#1f77b4", "solid"), ("z_right", "z_R", "#ff7f0e", "solid"),
              ("phi", "φ [rad]", "#9467bd", "solid"), ("dan_left", "DAN L", "#2ca02c", "dotted"),
              ("dan_right", "DAN R", "#d62728", "dotted")]
    plot = L.PlotPanel(title="MB: z_L, z_R, φ", config=L.PlotConfig(
        paths=[L.PlotSeries(value=f"{mb}.{field}", label=label, color=colour, line_style=style, enabled=True,
                            timestamp_method="receiveTime") for field, label, colour, style in series],
        show_legend=True, legend_display="top", min_y_value=-1.0, max_y_value=1.2))
    events = L.LogPanel(title="events", config=L.LogConfig(topic_to_render=f"/{robot_id}/events"))
    return {"3D!mbcx-scene": three_d, "Image!mbcx-camera": camera, "Plot!mbcx-mb": plot,
            "RosOut!mbcx-events": events}


def _config(panel: object) -> dict:
    """A panel's settings as the viewer stores them (camelCase JSON), from the SDK's own encoding."""
    return json.loads(L.Layout(content=panel).to_json())["content"]["config"]  # type: ignore[arg-type]


def layout(robot_id: str = "robot0") -> dict:
    """The layout in the format Foxglove and Lichtblick import (`configById` + a split tree):
    the 3D panel on the left; camera, MB plot and events stacked on the right."""
    ids = list(panels(robot_id))
    return {
        "configById": {pid: {**_config(panel), "foxglovePanelTitle": panel.title}  # type: ignore[attr-defined]
                       for pid, panel in panels(robot_id).items()},
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {"direction": "row", "splitPercentage": 58, "first": ids[0],
                   "second": {"direction": "column", "splitPercentage": 40, "first": ids[1],
                              "second": {"direction": "column", "splitPercentage": 62, "first": ids[2],
                                         "second": ids[3]}}},
    }


def layout_json(robot_id: str = "robot0") -> str:
    """The layout as the indented JSON file that is committed (`docs/foxglove/layout.json`)."""
    return json.dumps(layout(robot_id), indent=1, ensure_ascii=False, sort_keys=True) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m simhost.viz.layout", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    add_renamed_option(p, "--robot-id", "--robot", default="robot0")
    args = p.parse_args(argv)
    write_text(args.out, layout_json(args.robot_id))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main("simhost.viz.layout", main))
