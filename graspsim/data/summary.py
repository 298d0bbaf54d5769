"""The summary of a generation job: per-object counts of grasps by status, labels, base rate,
trial statuses and mean wall seconds (the manifest's ``summary`` and the table that
``graspsim generate`` prints)."""

from __future__ import annotations

from collections.abc import Iterable

from graspsim.schema import RECORD_STATUSES, TRIAL_STATUSES


def summarize(records: Iterable[dict], objects: Iterable[str]) -> dict:
    """Counts per object and in all: grasps done, by status; labelled grasps; the success base
    rate (fraction of labelled grasps labelled successful); the mean success rate; trials by
    status (unstable and invalid among them); and the mean wall seconds per grasp of sampling,
    scoring and shaking. A planned dataset's counts also have "untested" (scored, not shaken)."""
    objects = list(objects)
    records = list(records)
    untested = {"untested": 0} if any(r["status"] == "untested" for r in records) else {}
    statuses = {s: 0 for s in RECORD_STATUSES if s != "untested"}
    blank = {"grasps": 0, **statuses, **untested,
             "successes": 0, "rate_sum": 0.0,
             **{f"trials_{s}": 0 for s in TRIAL_STATUSES}}
    per = {name: dict(blank) for name in objects}
    seconds = {"sample_seconds": [], "score_seconds": [], "shake_seconds": []}
    for r in records:
        p = per[r["object"]]
        p["grasps"] += 1
        p[r["status"]] += 1
        if r["status"] == "ok":
            p["successes"] += bool(r["label"])
            p["rate_sum"] += r["success_rate"]
        for s in TRIAL_STATUSES:
            p[f"trials_{s}"] += r.get(f"n_{s}") or 0
        for key, values in seconds.items():
            if r.get(key) is not None:
                values.append(r[key])
    total = {k: sum(p[k] for p in per.values()) for k in blank}

    def finish(p: dict) -> dict:
        out = {k: v for k, v in p.items() if k not in ("successes", "rate_sum")}
        out["labelled"] = p["ok"]
        out["success_base_rate"] = p["successes"] / p["ok"] if p["ok"] else None
        out["mean_success_rate"] = p["rate_sum"] / p["ok"] if p["ok"] else None
        return out

    return {
        "objects": {name: finish(p) for name, p in per.items()},
        "total": finish(total),
        "mean_seconds": {k: (sum(v) / len(v) if v else None) for k, v in seconds.items()},
    }


def format_summary(summary: dict) -> str:
    """The summary as a small text table."""
    head = (f"{'object':16s} {'grasps':>6s} {'labelled':>8s} {'base rate':>9s} "
            f"{'unlabelled':>10s} {'unsampled':>9s} {'errors':>6s} {'unstable':>8s} "
            f"{'invalid':>7s}")
    planned = "untested" in summary["total"]
    if planned:
        head += f" {'untested':>8s}"
    lines = [head]

    def row(name: str, p: dict) -> str:
        base = "-" if p["success_base_rate"] is None else f"{p['success_base_rate']:.2f}"
        return (f"{name:16s} {p['grasps']:6d} {p['labelled']:8d} {base:>9s} "
                f"{p['unlabelled']:10d} {p['unsampled']:9d} {p['error']:6d} "
                f"{p['trials_unstable']:8d} {p['trials_invalid']:7d}"
                + (f" {p['untested']:8d}" if planned else ""))

    for name, p in summary["objects"].items():
        lines.append(row(name, p))
    lines.append(row("total", summary["total"]))
    lines.append("(unstable and invalid count trials; base rate: labelled grasps whose label is "
                 "success)")
    secs = summary.get("mean_seconds", {})
    if any(v is not None for v in secs.values()):
        lines.append("mean wall seconds per grasp: " + ", ".join(
            f"{k.split('_')[0]} {v:.2f}" for k, v in secs.items() if v is not None))
    return "\n".join(lines)
