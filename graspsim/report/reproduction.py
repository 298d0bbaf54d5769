"""What a reproduction reads and where it writes: its settings, its output folder, its stage log
and its provenance (``reproduce.json``). :mod:`graspsim.report.reproduce` runs the stages.

Configs: ``--config`` is a generation TOML (``[dataset]``, ``[sampler]``, ``[shake]``, read by
:func:`graspsim.data.load_config`); an optional ``[evaluate]`` table in the same file sets the
experiment (the keys of :class:`graspsim.learn.ExperimentConfig`), which otherwise takes the
thesis' defaults (as ``experiments/evaluate.toml``). ``--quick`` reads ``experiments/quick.toml``
(unless ``--config`` is given), raises ``grasps_per_object`` to at least
:data:`QUICK_GRASPS_PER_OBJECT` so the experiment has rows to split, and shrinks the grid
(:data:`QUICK_EXPERIMENT`).
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import os
import shutil
import sys
import time
from pathlib import Path

from graspsim.errors import ConfigError, GraspsimError
from graspsim.jsonfile import json_ready
from graspsim.paths import EXPERIMENTS_DIR
from graspsim.report.thesis import (
    THESIS_BIN_SIZE,
    THESIS_ENERGY_THRESHOLD,
    THESIS_ENERGY_THRESHOLDS,
)
from graspsim.tomlfile import read_toml

THESIS_CONFIG = EXPERIMENTS_DIR / "thesis.toml"
QUICK_CONFIG = EXPERIMENTS_DIR / "quick.toml"
#: ``--quick`` raises the config's grasps per object to at least this.
QUICK_GRASPS_PER_OBJECT = 20
#: ``--quick``'s experiment grid (the thesis' table setting 30 / 30 stays in it).
QUICK_EXPERIMENT = {"n_splits": 10, "bin_sizes": (10, THESIS_BIN_SIZE),
                    "energy_thresholds": THESIS_ENERGY_THRESHOLDS}
FORMAT = "graspsim-reproduce"
#: What ``DIR`` may hold: the dataset, and (with ``reproduce.json``) an earlier reproduction.
OUTPUTS = ("figures", "tables", "experiment", "findings.json", "fidelity.json", "trust.json",
           "report.md", "reproduce.json")
STAGES = ("objects", "dataset", "experiment", "figures", "fidelity", "trust", "report")


class ReproduceDirError(GraspsimError):
    """An output folder that holds something other than a reproduction."""


@dataclasses.dataclass(frozen=True)
class ReproduceSettings:
    """The generation config, the experiment config and where they came from."""

    generate: object  # graspsim.data.GenerateConfig
    experiment: object  # graspsim.learn.ExperimentConfig
    config_path: Path
    quick: bool


def load_settings(config: str | Path | None = None, *, quick: bool = False,
                  workers: int | None = None) -> ReproduceSettings:
    """Read the generation config and its optional ``[evaluate]`` table; apply ``--quick``."""
    from graspsim.data import GenerateConfig
    from graspsim.learn.config import config_from_document

    path = Path(config) if config is not None else (QUICK_CONFIG if quick else THESIS_CONFIG)
    document = read_toml(path)
    generate = GenerateConfig.from_dict(document, where=str(path))
    experiment = config_from_document(document, where=str(path))
    if quick:
        n = max(generate.dataset.grasps_per_object, QUICK_GRASPS_PER_OBJECT)
        generate = generate.replace_dataset(grasps_per_object=n)
        experiment = experiment.replace(
            n_splits=min(experiment.n_splits, QUICK_EXPERIMENT["n_splits"]),
            bin_sizes=QUICK_EXPERIMENT["bin_sizes"],
            energy_thresholds=QUICK_EXPERIMENT["energy_thresholds"],
            table_bin_size=THESIS_BIN_SIZE, table_energy_threshold=THESIS_ENERGY_THRESHOLD,
        )
    if workers is not None:
        if workers < 1:
            raise ConfigError(f"--workers must be at least 1, got {workers}")
        experiment = experiment.replace(n_jobs=workers)
    return ReproduceSettings(generate, experiment, path, quick)


def check_out_dir(out: str | Path) -> Path:
    """Refuse an ``out`` that is a file or holds anything but a dataset or a reproduction."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ReproduceDirError(f"--out {out} is a file; give a folder")
    if not out.exists():
        return out
    names = {p.name for p in out.iterdir() if not p.name.startswith(".reproduce-")}
    ours = False
    if "reproduce.json" in names:
        try:
            ours = json.loads((out / "reproduce.json").read_text()).get("format") == FORMAT
        except (OSError, json.JSONDecodeError, AttributeError):
            ours = False
    allowed = {"dataset", *OUTPUTS} if ours else {"dataset"}
    foreign = sorted(names - allowed)
    if foreign:
        raise ReproduceDirError(
            f"--out {out} holds {foreign[:5]}{' ...' if len(foreign) > 5 else ''}, which is not "
            "a graspsim reproduction; give a new or empty folder, or one that holds only a "
            "graspsim dataset in dataset/")
    return out


def move_into_place(staging: Path, out: Path) -> None:
    """Replace each output of ``out`` by its new version from ``staging``."""
    old = staging / ".old"
    old.mkdir()
    for name in OUTPUTS:
        if (out / name).exists():
            os.replace(out / name, old / name)
    for name in OUTPUTS:
        os.replace(staging / name, out / name)
    shutil.rmtree(staging, ignore_errors=True)


def written_files(out: Path) -> list[Path]:
    """Every file of the outputs in ``out``, sorted."""
    return sorted(p for name in OUTPUTS for p in
                  ([out / name] if (out / name).is_file() else (out / name).rglob("*"))
                  if p.is_file())


class StageLog:
    """Stage lines on ``stream`` ("reproduce [2/7] dataset: ...") and each stage's seconds."""

    def __init__(self, stream, enabled: bool):
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.seconds: dict[str, float] = {}
        self._start = None

    def stage(self, name: str, text: str) -> None:
        """Start stage ``name`` (one of :data:`STAGES`) and say what it does."""
        self._start = (name, time.perf_counter())
        self.say(f"[{STAGES.index(name) + 1}/{len(STAGES)}] {name}: {text}")

    def done(self, text: str = "") -> None:
        """End the stage begun last: record and say its seconds, and ``text``."""
        name, start = self._start
        self.seconds[name] = time.perf_counter() - start
        self.say(f"      {name} done in {self.seconds[name]:.1f} s{'; ' + text if text else ''}")

    def say(self, text: str) -> None:
        """One line, unless the log is quiet."""
        if self.enabled:
            self.stream.write(f"reproduce {text}\n")
            self.stream.flush()


def provenance(settings: ReproduceSettings, generated, manifest, result, seconds,
               dropped) -> dict:
    """``reproduce.json``: configs, config hash, versions, dataset counts, stage seconds, and
    the dataset's provenance (its objects' physics and digests, the hand's digest, the machine:
    :mod:`graspsim.data.provenance`)."""
    from graspsim import __version__

    return json_ready({
        "format": FORMAT,
        "graspsim_version": __version__,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "quick": settings.quick,
        "config": str(settings.config_path),
        "generate": {"config": settings.generate.to_dict(), "hash": settings.generate.hash,
                     "new": generated.new, "resumed": generated.resumed,
                     "complete": generated.complete, "seconds": generated.seconds,
                     "executor": generated.executor, "counts": manifest.get("counts")},
        "experiment": result.provenance(),
        "energy_thresholds_left_out": {f"{t:g}": why for t, why in dropped.items()},
        "seconds": seconds,
        "machine": {"cpus": os.cpu_count()},
        "provenance": manifest.get("provenance"),
    })
