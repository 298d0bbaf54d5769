"""``graspsim score --object NAME (--grasp FILE | --reference NAME) [--json]``.

Close the hand on a grasp as a shake trial does, then print the four GraspIt! energies (contact in
mm, potential_quality, guided_potential_quality, autograsp_quality), the raw 6-D L1 epsilon
(gws_epsilon, -1 without force closure) and volume of the real contacts, and the eleven
metrics of the thesis' Table 3.1.
"""

from __future__ import annotations

import argparse
import json

from graspsim.cli.common import add_command, add_grasp_arguments, add_json, grasp_from_args


def register(subparsers) -> None:
    """Add ``graspsim score`` to the command line."""
    p = add_command(
        subparsers, "score", cmd_score, __doc__,
        help="close the hand on a grasp; print its energies, gws_epsilon, volume and metrics")
    add_grasp_arguments(p)
    add_json(p)


def cmd_score(args: argparse.Namespace) -> int:
    """Score the grasp and print its energies, wrench space and metrics (or JSON)."""
    from graspsim.scoring import score

    result = score(grasp_from_args(args)).to_dict()
    if args.json:
        print(json.dumps(result))
        return 0
    grasp = result["grasp"]
    print(f"{result['object']} {grasp.get('name') or ''}".rstrip())
    print("energies (lower is better):")
    for name, value in result["energies"].items():
        unit = " mm" if name == "contact" else ""
        print(f"  {name:26s} {value:10.4f}{unit}")
    print(f"wrench space of the {result['diagnostics']['n_contacts']} real contacts (6-D L1): "
          f"gws_epsilon {result['gws_epsilon']:.4f}, volume {result['volume']:.4g}")
    print("metrics:")
    for name, value in result["metrics"].items():
        shown = "   missing (not a metric of this hand)" if value is None else f"{value:10.4f}"
        print(f"  {name:26s} {shown}")
    return 0
