"""The Barrett against its lab, as the contact friction and the pose noise change.

For every contact friction in ``--frictions`` (the hand-object Coulomb coefficient: the objects'
pad friction, which governs hand-object contacts, is scaled per object to this value) and every
pose noise in ``--noises`` (m, per axis, each trial's palm offset), generates the same seeded
grasps of the nine thesis objects (``--grasps`` per object, ``--trials`` each, the thesis
config otherwise) and reports the base rate and the per-object ranking against the OSU
physical replication's (Spearman over the objects; :mod:`graspsim.physical.osu`).

    .venv/bin/python experiments/barrett_sensitivity.py [--grasps 10] [--trials 5]
        [--seed 20261222] [--frictions 0.4,0.6,0.8,1.0] [--noises 0.003,0.01] [--workers 2]
        [--out FILE.json]

Prints one JSON line (and writes it to ``--out``): per setting the base rate, its per-object
rates and the Spearman correlation with the replication; the replication's own rates beside.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from graspsim.assets.objects import load
from graspsim.data import GenerateConfig, generate, read_dataset
from graspsim.paths import EXPERIMENTS_DIR
from graspsim.physical.osu import read_osu, spearman
from graspsim.tomlfile import read_toml


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grasps", type=int, default=10)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--seed", type=int, default=20261222)
    parser.add_argument("--frictions", type=_floats, default=[0.4, 0.6, 0.8, 1.0])
    parser.add_argument("--noises", type=_floats, default=[0.003, 0.01])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None,
                        help="write the JSON line here too (experiments/physical/"
                        "barrett_sensitivity.json is what the fidelity report shows)")
    args = parser.parse_args()

    thesis = read_toml(EXPERIMENTS_DIR / "thesis.toml")
    objects = thesis["dataset"]["objects"]
    physical = {}
    for r in read_osu():
        physical.setdefault(r["object"], []).append(r["rate"] >= 0.8)
    physical_rates = {o: sum(v) / len(v) for o, v in physical.items()}
    settings = []
    start = time.perf_counter()
    for friction in args.frictions:
        for noise in args.noises:
            per_object = {}
            with tempfile.TemporaryDirectory() as tmp:
                for name in objects:
                    config = GenerateConfig.from_dict({
                        **thesis,
                        "dataset": {**thesis["dataset"], "name": f"sens_{name}",
                                    "objects": [name], "grasps_per_object": args.grasps,
                                    "trials": args.trials, "seed": args.seed},
                        "shake": {**thesis.get("shake", {}), "pose_noise": noise,
                                  "friction_scale": friction / load(name).friction},
                    })
                    generate(config, Path(tmp) / name, workers=args.workers, progress=False)
                    labels = read_dataset(Path(tmp) / name).column("label").to_pylist()
                    per_object[name] = sum(labels) / len(labels) if labels else None
            rates = [v for v in per_object.values() if v is not None]
            common = [o for o in objects if per_object.get(o) is not None]
            settings.append({
                "friction": friction, "pose_noise": noise,
                "base_rate": sum(rates) / len(rates) if rates else None,
                "per_object": per_object,
                "spearman_vs_physical": spearman([physical_rates[o] for o in common],
                                                 [per_object[o] for o in common])})
    result = {"grasps_per_object": args.grasps, "trials": args.trials, "seed": args.seed,
              "physical_base_rate": (sum(map(sum, physical.values()))
                                     / sum(map(len, physical.values()))),
              "physical_per_object": physical_rates, "settings": settings,
              "seconds": round(time.perf_counter() - start, 1)}
    line = json.dumps(result)
    if args.out is not None:
        args.out.write_text(line + "\n")
    print(line)


if __name__ == "__main__":
    main()
