"""``graspsim render``: an offscreen picture of a closed grasp, or a strip of its key frames.

Simulate the grasp's nominal approach and closing (as a shake trial does) and render it offscreen
with MuJoCo: the closed grasp, or with --phases a strip of approach, closed, lifted and shaking
frames side by side. Needs no display: set MUJOCO_GL=egl (the default) or osmesa.
"""

from __future__ import annotations

import argparse
import json

from graspsim.cli.common import add_command, add_grasp_arguments, add_json, add_out, grasp_from_args
from graspsim.errors import ConfigError


def register(subparsers) -> None:
    """Add ``graspsim render`` to the command line."""
    p = add_command(
        subparsers, "render", cmd_render, __doc__,
        help="a PNG of the hand closed on the object, or of a trial's key frames")
    add_grasp_arguments(p)
    add_out(p, "PNG file to write", required=True, metavar="FILE.png")
    p.add_argument("--width", type=int, default=None,
                   help="pixels of the picture, or of each frame with --phases "
                   "(default 640, with --phases 320)")
    p.add_argument("--height", type=int, default=None,
                   help="pixels (default 480, with --phases 240)")
    p.add_argument("--phases", action="store_true",
                   help="a strip of the key frames approach, closed, lifted, shaking")
    p.add_argument("--azimuth", type=float, default=None,
                   help="camera azimuth, deg (default: 110 deg from the approach direction)")
    p.add_argument("--elevation", type=float, default=-35.0,
                   help="camera elevation, deg, negative looks down (default -35)")
    p.add_argument("--distance", type=float, default=None,
                   help="camera distance, m (default: fit the hand and object)")
    add_json(p)


def cmd_render(args: argparse.Namespace) -> int:
    """Simulate the grasp, render it (or its key frames) and write the PNG."""
    from graspsim.report.render import PHASES, Camera, render_grasp, render_phases, save_png

    if args.out.suffix.lower() != ".png":
        raise ConfigError(f"--out {args.out}: give a .png file name")
    if not args.out.parent.is_dir():
        raise ConfigError(f"--out {args.out}: folder {args.out.parent} does not exist")
    if args.distance is not None and args.distance <= 0:
        raise ConfigError(f"--distance must be > 0 m, got {args.distance}")
    width = args.width if args.width is not None else (320 if args.phases else 640)
    height = args.height if args.height is not None else (240 if args.phases else 480)
    grasp = grasp_from_args(args)
    camera = Camera(azimuth=args.azimuth, elevation=args.elevation, distance=args.distance)
    if args.phases:
        image = render_phases(grasp, width, height, camera=camera)
        frames = len(PHASES)
    else:
        image = render_grasp(grasp, width, height, camera=camera)
        frames = 1
    save_png(image, args.out)
    if args.json:
        print(json.dumps({"out": str(args.out), "width": int(image.shape[1]),
                          "height": int(image.shape[0]), "frames": frames}))
    else:
        print(f"{args.out}: {image.shape[1]} x {image.shape[0]} px, {frames} frame(s) of "
              f"{grasp.object} {grasp.name or '(grasp file)'}")
    return 0
