"""``graspsim view DATASET``: the dataset as an interactive page (a file, or served locally).

Write one self-contained HTML page of a graspsim generate folder (plotly inlined, no network): a
scatter of every labelled grasp on its PC plane or any two columns, coloured by success rate or
surrogate label, filters by object, label and energy, and for a clicked grasp its picture, trials,
energies and metrics. Pictures are rendered once into DATASET/_view/thumbnails/ and inlined up to
2,000 grasps (beyond, the page loads them from there: do not move it). With --serve the page is
served on localhost and pictures are rendered when first asked for.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from graspsim.cli.common import add_command, add_out


def register(subparsers) -> None:
    """Add ``graspsim view`` to the command line."""
    p = add_command(
        subparsers, "view", cmd_view, __doc__,
        help="an interactive page of a dataset's grasps (offline HTML or local server)")
    p.add_argument("dataset", type=Path, help="the dataset folder")
    where = p.add_mutually_exclusive_group()
    add_out(where, "where to write the page (default DATASET/_view/index.html)",
            metavar="FILE.html")
    where.add_argument("--serve", action="store_true", help="serve it on http://127.0.0.1:PORT/")
    p.add_argument("--port", type=int, default=8000, help="port for --serve (default 8000)")
    p.add_argument("--threshold", type=float, default=30.0,
                   help="surrogate label: contact energy below this is success (default 30)")
    p.add_argument("--trust", type=int, default=None, metavar="SPLITS",
                   help="draw where the surrogate is trusted (the guaranteed filter at "
                   "precision 0.9 over SPLITS splits, as the report's surrogate maps) as a "
                   "colour: the trusted region. Default: with a trust result beside the "
                   "dataset (../trust.json, as graspsim reproduce writes), over its splits; "
                   "0: never")
    p.add_argument("--no-thumbnails", action="store_true",
                   help="do not render the grasps' pictures (faster for a first look)")


def cmd_view(args: argparse.Namespace) -> int:
    """Write the dataset's page (or serve it until Ctrl-C) and say where it is."""
    import sys

    from graspsim.report.view import serve, write_page

    if not args.serve and args.port != 8000:
        print("graspsim: error: --port goes with --serve", file=sys.stderr)
        return 2
    if args.serve:
        server = serve(args.dataset, args.port, threshold=args.threshold,
                       trust_splits=args.trust)
        print(f"serving {args.dataset} on http://127.0.0.1:{server.server_address[1]}/ "
              "(Ctrl-C stops)")
        try:
            server.serve_forever()
        except KeyboardInterrupt:
            pass
        finally:
            server.server_close()
        return 0
    page = write_page(args.dataset, args.out, threshold=args.threshold,
                      thumbnails=not args.no_thumbnails, trust_splits=args.trust)
    print(f"{page}: open it in a browser")
    return 0
