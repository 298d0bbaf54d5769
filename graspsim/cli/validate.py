"""``graspsim validate``: the shake scene's contact physics against hand-solved answers.

Friction-limited pinches (static and accelerating), torsional friction, creep and acceleration lag
of a held object, fingertip force and closing time, each simulated with the shake scene's own
physics settings and compared with the analytic or design value. Exit status 0 when every check
passes, 1 when one fails.
"""

from __future__ import annotations

import argparse
import json

from graspsim.cli.common import add_command, add_config, add_json


def register(subparsers) -> None:
    """Add ``graspsim validate`` to the command line."""
    p = add_command(
        subparsers, "validate", cmd_validate, __doc__,
        help="check the contact physics against analytic answers")
    add_config(p, "TOML file whose [shake] / [shake.scene] settings to validate (default: "
               "graspsim's defaults)")
    add_json(p)


def cmd_validate(args: argparse.Namespace) -> int:
    """Run the physics checks and print their table (or JSON); 1 if one fails."""
    from graspsim.cli.shake import load_shake_config
    from graspsim.sim.validate import validate

    report = validate(load_shake_config(args.config))
    if args.json:
        print(json.dumps(report.to_dict()))
    else:
        print(report.table())
        failed = [c.name for c in report.checks if not c.passed]
        print(f"{len(report.checks) - len(failed)} of {len(report.checks)} checks passed in "
              f"{report.seconds:.1f} s" + (f"; failed: {', '.join(failed)}" if failed else ""))
    return 0 if report.passed else 1
