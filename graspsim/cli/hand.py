"""``graspsim hand list``: the hands usable here; ``graspsim hand add``: a user hand from its MJCF
and a spec; ``graspsim hand info``: the Barrett model's DOFs, actuators, virtual contacts and
strength."""

from __future__ import annotations

import argparse
import json

from graspsim.cli.common import add_json


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``graspsim hand`` and its actions."""
    parser = subparsers.add_parser("hand", help="the hands (list) and the Barrett model (info)")
    sub = parser.add_subparsers(dest="hand_command", metavar="ACTION", required=True)
    listing = sub.add_parser(
        "list", help="the hands usable on this machine (names for [dataset] hand and --hand)",
        description="The hands graspsim can simulate here: name, number of fingers, source.")
    add_json(listing, 'print {"hands": [{"name", "fingers", "source"}, ...]} only')
    listing.set_defaults(func=cmd_list)
    add = sub.add_parser(
        "add", help="register a user hand: its MJCF and a spec of palm, actuators and pads",
        description="Put a hand's MJCF (the hand alone, e.g. a MuJoCo Menagerie hand) on "
        "graspsim's wrist and register it under the spec's name for --hand and [dataset] hand. "
        "The spec (TOML) names the palm body or site (its +z the approach), the closing "
        "actuators with their open and close commands, and the pad geoms; see "
        "graspsim.assets.user_hands. Written to $GRASPSIM_HANDS_DIR or "
        "~/.local/share/graspsim/hands/NAME; nothing is written when a check fails.")
    add.add_argument("mjcf", metavar="FILE.xml", help="the hand's MJCF")
    add.add_argument("--spec", required=True, metavar="SPEC.toml", help="the hand's spec")
    add_json(add, 'print {"name", "fingers", "source"}')
    add.set_defaults(func=cmd_add)
    p = sub.add_parser(
        "info",
        help="DOFs, actuators, virtual contacts and fingertip force of models/barrett",
        description="Describe the Barrett hand model. With --measure, also run the physics "
        "checks (free closing, fingertip force against a block, wrist tracking of a +-5 cm 2 Hz "
        "shake holding 0.5 kg) and print what they measured; a few seconds.",
    )
    p.add_argument("--measure", action="store_true", help="run the physics measurements too")
    add_json(p)
    p.set_defaults(func=cmd_info)


def cmd_list(args: argparse.Namespace) -> int:
    """Print the usable hands (JSON only with --json)."""
    from graspsim.assets.hands import get_hand, hand_names

    hands = [get_hand(name).summary() for name in hand_names()]
    if args.json:
        print(json.dumps({"hands": hands}))
        return 0
    for h in hands:
        print(f"{h['name']:<12} {h['fingers']} fingers  {h['source']}")
    return 0


def cmd_add(args: argparse.Namespace) -> int:
    """Check, wrap and register a user hand; print where it went."""
    from graspsim.assets.hands import get_hand
    from graspsim.assets.user_hands import add_hand

    folder = add_hand(args.mjcf, args.spec)
    summary = get_hand(folder.name).summary()
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"added hand {summary['name']} ({summary['fingers']} fingers) in {folder}; use it "
              f"with --hand {summary['name']} or [dataset] hand = \"{summary['name']}\"")
    return 0


def cmd_info(args: argparse.Namespace) -> int:
    """Print the Barrett model's description (and, with --measure, its measured physics)."""
    from graspsim.assets.hand import hand_info

    info = hand_info()
    if args.measure:
        from graspsim.assets import hand_measure

        closing = hand_measure.free_closing()
        force = hand_measure.fingertip_force("f3", 0.6)
        shake = hand_measure.shake_tracking()
        info["measured"] = {
            "closing_time_s": closing["closing_time"],
            "fingertip_force_n": force["force_n"],
            "shake_max_error_mm": shake["max_error_mm"],
            "shake_object_drift_mm": shake["object_drift_mm"],
            "warnings": {**closing["warnings"], **force["warnings"], **shake["warnings"]},
        }
    if args.json:
        print(json.dumps(info))
        return 0
    print(f"Barrett hand: {info['model']}")
    print(f"  mass {info['mass']:.3f} kg, timestep {info['timestep']} s")
    print(f"  palm frame: {info['palm_frame']}")
    print("  DOFs:")
    for dof in info["dofs"]:
        rng = "unlimited" if dof["range"] is None else "{:.4g} .. {:.4g}".format(*dof["range"])
        print(f"    {dof['name']:<12} {rng}")
    print("  actuators (ctrl order):")
    for act in info["actuators"]:
        rng = "free" if act["ctrlrange"] is None else "{:.4g} .. {:.4g}".format(*act["ctrlrange"])
        print(f"    {act['index']:>2} {act['name']:<9} ctrl {rng:<16} "
              f"kp {act['kp']:g}  kv {act['kv']:g}")
    print(f"  virtual contacts: {info['virtual_contacts']}")
    print(f"  fingertip force: {info['fingertip_force']:g} N (design value)")
    if "measured" in info:
        meas = info["measured"]
        print(f"  measured: closing {meas['closing_time_s']:.3f} s, fingertip force "
              f"{meas['fingertip_force_n']:.1f} N, shake tracking error "
              f"{meas['shake_max_error_mm']:.2f} mm, object drift "
              f"{meas['shake_object_drift_mm']:.2f} mm")
    return 0
