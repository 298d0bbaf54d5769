"""``graspsim view``: a dataset of labelled grasps as an interactive page that works offline.

The page (:func:`write_page`) is one HTML file with plotly.js inlined (no network): a scatter of
every labelled grasp, on the plane of the first two principal components of its standardised
metrics by default (the thesis' Figure 4.1 plane, :class:`graspsim.report.figures.DisplayPlane`)
or any two numeric columns, coloured by success rate or by the surrogate label (contact energy
below ``threshold``) and, asked for (``trust_splits``), by where the surrogate is trusted
(:func:`trusted_share`, the report's surrogate maps: the trusted region); filters by object,
label and energy range; and for a clicked grasp its picture, its per-trial outcomes with their
reasons, its energies and metrics.

Pictures are rendered once (``render_grasp``, the hand closed on the object: about 0.3-1 s a
grasp) into ``<dataset>/_view/thumbnails/<grasp id>.png`` and reused. Up to ``embed_limit``
grasps they are inlined into the page (one self-contained file); beyond it the page loads each on
demand, when its grasp is clicked, from that folder by its path relative to where the page was
written (do not move the page) or, with ``--serve``, from the local server, which renders a
missing one when it is first asked for (no rendering up front). Up to 5,000 grasps are SVG
points; more are drawn with WebGL (``scattergl``), so a page of 20,000 grasps stays responsive.
"""

from __future__ import annotations

import base64
import json
import math
import os
import tempfile
import threading
import urllib.parse
from pathlib import Path

import numpy as np

from graspsim.assets.hand_names import DEFAULT_HAND
from graspsim.schema import ENERGY_COLUMNS, METRIC_NAMES, SURROGATE_COLUMN

#: Grasps whose pictures are inlined in the page; more are loaded on demand.
EMBED_LIMIT = 2000
THUMBNAIL_SIZE = (240, 180)
VIEW_DIR = "_view"


def _finite(value):
    return value if isinstance(value, int | float) and math.isfinite(value) else None


def dataset_hand(root: Path) -> str:
    """The hand a dataset was generated with (its manifest's config; the Barrett by default)."""
    from graspsim.data import read_manifest

    return read_manifest(root)["config"]["dataset"].get("hand", DEFAULT_HAND)


def labelled_rows(root: str | Path) -> list[dict]:
    """The dataset's labelled records, in its order (read once per page or server)."""
    from graspsim.data import read_dataset

    return [r for r in read_dataset(root).to_pylist() if r["status"] == "ok"]


def page_data(root: str | Path, threshold: float = 30.0, trust_splits: int = 0,
              rows: list[dict] | None = None) -> dict:
    """The page's data: one record per labelled grasp (identity, PCs, success rate, label,
    surrogate label, energies, metrics, trials; with ``trust_splits`` > 0 also ``trusted``,
    :func:`trusted_share` over that many splits) and the numeric columns the axes may take.
    ``rows``: :func:`labelled_rows` of the dataset, if already read."""
    from graspsim.errors import ConfigError
    from graspsim.report.figures import DisplayPlane

    root = Path(root)
    rows = labelled_rows(root) if rows is None else rows
    if not rows:
        raise ConfigError(f"{root}: no labelled grasps to view (generate some first)")
    metrics = [m for m in METRIC_NAMES if all(_finite(r[m]) is not None for r in rows)]
    features = np.array([[r[m] for m in metrics] for r in rows], dtype=float)
    pcs = DisplayPlane.fit(features).project(features) if len(rows) > 2 and metrics \
        else np.zeros((len(rows), 2))
    grasps = []
    for r, (pc1, pc2) in zip(rows, pcs, strict=True):
        energy = _finite(r[SURROGATE_COLUMN])
        grasps.append({
            "id": r["grasp_id"], "object": r["object"], "pc1": float(pc1), "pc2": float(pc2),
            "success_rate": _finite(r["success_rate"]), "label": bool(r["label"]),
            "surrogate": None if energy is None else bool(energy < threshold),
            "energies": {c: _finite(r[c]) for c in ENERGY_COLUMNS},
            "metrics": {m: _finite(r[m]) for m in METRIC_NAMES},
            "trials": [{"status": s, "reason": why} for s, why in
                       zip(r["trial_status"] or [], r["trial_reason"] or [], strict=False)],
        })
    numeric = ["pc1", "pc2", "success_rate", *ENERGY_COLUMNS, *metrics]
    if trust_splits:
        columns = {name: [r[name] for r in rows] for name in
                   (*metrics, SURROGATE_COLUMN, "success_rate")}
        shares = trusted_share(columns, features=metrics, threshold=threshold,
                               n_splits=trust_splits)
        for g, share in zip(grasps, shares, strict=True):
            g["trusted"] = share
        numeric.append("trusted")
    return {"dataset": str(root), "hand": dataset_hand(root), "threshold": threshold,
            "trusted": bool(trust_splits),
            "surrogate": SURROGATE_COLUMN, "numeric": numeric, "grasps": grasps,
            "objects": sorted({g["object"] for g in grasps})}


def trusted_share(columns, *, features=None, threshold: float = 30.0, n_splits: int = 100,
                  seed: int = 0) -> list[float | None]:
    """Per labelled grasp (row of ``columns``: a table or a mapping of column arrays), the share
    of the splits that had it as a test point in which the guaranteed filter trusted the
    contact-energy surrogate at precision 0.9 (delta 0.1, the global LR: the report's surrogate
    maps, :func:`graspsim.report.trust.surrogate_comparison`); None where it never was one."""
    from graspsim.learn.dataset import grasps_from_columns
    from graspsim.learn.trust import trust_records
    from graspsim.report.trust import COMPARED_CLASSIFIER, DELTA, TABLE_TARGET

    grasps = grasps_from_columns(columns, features=features, surrogate=SURROGATE_COLUMN,
                                 source="dataset")
    acceptance: dict = {}
    trust_records(grasps, surrogate=SURROGATE_COLUMN, threshold=threshold,
                  targets=(TABLE_TARGET,), delta=DELTA, n_splits=n_splits, seed=seed,
                  classifiers=(COMPARED_CLASSIFIER,), acceptance=acceptance)
    accepted, tested = acceptance[("guaranteed", COMPARED_CLASSIFIER, TABLE_TARGET)]
    return [float(a / t) if t else None for a, t in zip(accepted, tested, strict=True)]


def trust_beside(root: Path) -> int:
    """The splits of a ``graspsim trust`` / ``graspsim reproduce`` result beside the dataset
    (``<dataset>/../trust.json``, its contact-energy records), or 0 when there is none."""
    path = Path(root).parent / "trust.json"
    if not path.is_file():
        return 0
    try:
        records = json.loads(path.read_text())["results"]
    except (ValueError, KeyError, TypeError):
        return 0
    splits = [r.get("n_splits") for r in records if r.get("surrogate") == SURROGATE_COLUMN]
    return int(splits[0]) if splits and splits[0] else 0


def thumbnail_path(root: Path, grasp_id: str) -> Path:
    return Path(root) / VIEW_DIR / "thumbnails" / f"{grasp_id}.png"


_LOCKS: dict[str, threading.Lock] = {}
_LOCKS_GUARD = threading.Lock()


def render_thumbnail(root: Path, grasp_id: str, hand: str | None = None,
                     row: dict | None = None) -> Path:
    """The grasp's picture, rendered once (the hand closed on the object) and cached; one
    rendering per grasp at a time (the server's threads), written whole or not at all.
    ``row``: the grasp's dataset record, if at hand (else read from the dataset)."""
    from PIL import Image

    from graspsim.data import read_dataset
    from graspsim.data.record import record_grasp
    from graspsim.report.render import render_grasp

    path = thumbnail_path(root, grasp_id)
    with _LOCKS_GUARD:
        lock = _LOCKS.setdefault(str(path), threading.Lock())
    with lock:
        if path.is_file():
            return path
        if row is None:
            rows = [r for r in read_dataset(root).to_pylist() if r["grasp_id"] == grasp_id]
            if not rows:
                raise KeyError(f"{root} has no labelled grasp {grasp_id!r}")
            row = rows[0]
        image = render_grasp(record_grasp(row, hand or dataset_hand(root)), *THUMBNAIL_SIZE)
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, tmp = tempfile.mkstemp(dir=path.parent, suffix=".png.tmp")
        os.close(handle)
        try:
            Image.fromarray(image).save(tmp, format="PNG")
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
    return path


def write_page(root: str | Path, out: str | Path | None = None, *, threshold: float = 30.0,
               thumbnails: bool = True, embed_limit: int = EMBED_LIMIT,
               thumbnail_url: str | None = None, trust_splits: int | None = None,
               rows: list[dict] | None = None) -> Path:
    """Write the page (default ``<dataset>/_view/index.html``); returns its path.

    thumbnails : render (once) and show each grasp's picture; embed_limit : inline them up to
    this many grasps, else load them on demand from ``thumbnail_url`` + "<id>.png" (default: the
    cache folder's path relative to the page). trust_splits : draw the trusted region over
    that many splits; None: as many as a trust result beside the dataset has
    (:func:`trust_beside`), none without one.
    """
    root = Path(root)
    if trust_splits is None:
        trust_splits = trust_beside(root)
    rows = labelled_rows(root) if rows is None else rows
    data = page_data(root, threshold, trust_splits, rows)
    out = Path(out) if out is not None else root / VIEW_DIR / "index.html"
    images: dict[str, str] = {}
    if thumbnails and thumbnail_url is None:
        inline = len(data["grasps"]) <= embed_limit
        hand = data["hand"]
        by_id = {r["grasp_id"]: r for r in rows}
        for g in data["grasps"]:
            path = render_thumbnail(root, g["id"], hand, by_id[g["id"]])
            if inline:
                images[g["id"]] = "data:image/png;base64," + base64.b64encode(
                    path.read_bytes()).decode()
        if not inline:
            thumbs = (root / VIEW_DIR / "thumbnails").resolve()
            thumbnail_url = urllib.parse.quote(_relative(thumbs, out.resolve().parent)) + "/"
    data["images"] = images
    data["thumbnail_url"] = thumbnail_url if thumbnails else None
    return render_page(data, out)


def render_page(data: dict, out: str | Path) -> Path:
    """Write the page of ``data`` (:func:`page_data`'s dict with ``images`` and
    ``thumbnail_url``) to ``out``, whole or not at all."""
    from plotly.offline import get_plotlyjs

    from graspsim.report.view_template import PAGE

    out = Path(out)
    html = PAGE.replace("/*PLOTLY*/", get_plotlyjs()).replace(
        "/*DATA*/", json.dumps(data, separators=(",", ":")).replace("</", "<\\/"))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    try:
        tmp.write_text(html, encoding="utf-8")
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def _relative(target: Path, start: Path) -> str:
    import os

    return Path(os.path.relpath(target, start)).as_posix()


def serve(root: str | Path, port: int = 8000, *, threshold: float = 30.0,
          host: str = "127.0.0.1", trust_splits: int | None = None):
    """Serve the page on http://host:port/ (localhost only by default); pictures under
    /thumbnails/<id>.png are rendered when first asked for. Returns the server (call
    ``serve_forever()``; the CLI does)."""
    import http.server

    root = Path(root)
    labelled = labelled_rows(root)
    page = write_page(root, root / VIEW_DIR / "served.html", threshold=threshold,
                      thumbnail_url="thumbnails/", trust_splits=trust_splits, rows=labelled)
    body = page.read_bytes()
    hand = dataset_hand(root)
    rows = {r["grasp_id"]: r for r in labelled}

    class Handler(http.server.BaseHTTPRequestHandler):
        def _send(self, code: int, kind: str, payload: bytes) -> None:
            self.send_response(code)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(payload)))
            self.end_headers()
            self.wfile.write(payload)

        def do_GET(self):  # noqa: N802 - http.server's name
            path = urllib.parse.unquote(urllib.parse.urlsplit(self.path).path)
            if path in ("/", "/index.html"):
                return self._send(200, "text/html; charset=utf-8", body)
            if path.startswith("/thumbnails/") and path.endswith(".png"):
                grasp_id = path[len("/thumbnails/"):-4]
                if grasp_id not in rows:  # only the dataset's own grasps: no other file
                    return self._send(404, "text/plain", b"no such grasp")
                try:
                    png = render_thumbnail(root, grasp_id, hand, rows[grasp_id]).read_bytes()
                except Exception as exc:  # noqa: BLE001 - say why instead of dropping
                    return self._send(500, "text/plain", f"{type(exc).__name__}: {exc}".encode())
                return self._send(200, "image/png", png)
            return self._send(404, "text/plain", b"not found")

        def log_message(self, *args):  # quiet
            pass

    return http.server.ThreadingHTTPServer((host, port), Handler)
