"""Arguments shared by the commands that take a grasp (shake, score, render)."""

from __future__ import annotations

import argparse

from graspsim.sim.grasp import Grasp, GraspError, load_grasp, reference_grasp


def add_grasp_arguments(parser: argparse.ArgumentParser) -> None:
    """``--object NAME (--grasp FILE.json | --reference NAME)``."""
    parser.add_argument("--object", required=True, help="object name (graspsim objects list)")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--grasp", metavar="FILE.json", help="a grasp as JSON (see README)")
    source.add_argument("--reference", metavar="NAME",
                        help="one of the object's reference grasps (objects/NAME/grasps.json)")


def grasp_from_args(args: argparse.Namespace) -> Grasp:
    """The grasp the arguments name; a grasp file's object must match ``--object``."""
    if args.reference:
        return reference_grasp(args.object, args.reference)
    grasp = load_grasp(args.grasp)
    if grasp.object != args.object:
        raise GraspError(f"{args.grasp} grasps {grasp.object!r}, not --object {args.object!r}: "
                         "pass the grasp's own object")
    return grasp
