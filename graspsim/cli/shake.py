"""``graspsim shake``: run perturbed grasp-and-shake trials of one grasp.

Close the hand on the object, lift it 0.15 m and shake it (+-5 cm along x, y, z at 2 Hz, then
+-30 deg about the approach axis), in perturbed trials.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from graspsim.cli.common import (
    add_backend,
    add_command,
    add_config,
    add_grasp_arguments,
    add_json,
    backend_changes,
    grasp_from_args,
)
from graspsim.errors import ConfigError
from graspsim.tomlfile import read_toml


def register(subparsers) -> None:
    """Add ``graspsim shake`` to the command line."""
    p = add_command(
        subparsers, "shake", cmd_shake, __doc__,
        help="grasp, lift and shake an object: trials, success rate, label")
    add_grasp_arguments(p)
    p.add_argument("--trials", type=int, default=10, help="number of trials (default 10)")
    p.add_argument("--seed", type=int, default=0, help="seed of the perturbations (default 0)")
    add_config(p, "TOML file with shake settings (a [shake] table or top-level keys)")
    p.add_argument("--threads", type=int, default=None, help="C threads (default: all cores)")
    add_backend(p)
    add_json(p)


def load_shake_config(path: Path | None):
    """A ShakeConfig from a TOML file (``[shake]`` table or top-level keys), or the defaults."""
    from graspsim.sim.config import ShakeConfig

    if path is None:
        return ShakeConfig()
    data = read_toml(path)
    return ShakeConfig.from_dict(data.get("shake", data))


def cmd_shake(args: argparse.Namespace) -> int:
    """Shake the grasp in perturbed trials and print each trial and the label (or JSON)."""
    from graspsim.sim.trials import shake

    if args.trials < 1:
        raise ConfigError("--trials must be at least 1")
    grasp = grasp_from_args(args)
    config = load_shake_config(args.config)
    if backend_changes(args):
        config = dataclasses.replace(config, **backend_changes(args))
    result = shake(grasp, trials=args.trials, seed=args.seed, config=config,
                   nthread=args.threads)
    if args.json:
        out = result.to_dict()
        out.pop("config")
        print(json.dumps(out))
        return 0
    rate = "n/a" if result.success_rate is None else f"{result.success_rate:.0%}"
    print(f"{grasp.object} {grasp.name or '(grasp file)'}: success rate {rate} over "
          f"{sum(t.valid for t in result.trials)} valid trials, label {result.label}, "
          f"{result.seconds:.1f} s" + ("" if result.backend == "mujoco" else
                                       f" on {result.backend} ({config.warp_device})"))
    for i, t in enumerate(result.trials):
        slip = ("" if t.slip_total is None else
                f"slip {1000 * t.slip_total[0]:.1f} mm / {t.slip_total[1]:.1f} deg")
        print(f"  trial {i}: {t.status:8s} {slip}  {t.reason}")
    return 0
