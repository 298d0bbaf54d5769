"""The generation job's configuration: one TOML file, three tables, every key checked.

::

    [dataset]                 # DatasetSettings
    name = "thesis"
    objects = ["soda_can", ...]
    grasps_per_object = 58
    trials = 10
    seed = 0

    [sampler]                 # graspsim.sim.config.SamplerConfig (all optional)
    [shake]                   # graspsim.sim.ShakeConfig (all optional)
    [shake.scene]             # graspsim.sim.SceneSettings (all optional)
    [plan]                    # PlanSettings (optional): shake only the grasps a planner picks

Only ``[dataset] objects`` is required. An unknown table or key, a value of the wrong type, an
unknown object name, ``grasps_per_object < 1`` or ``trials < 1`` raise
:class:`graspsim.errors.ConfigError` naming the key (``[dataset] trials: ...``).

The *resolved* configuration (every default filled in, :meth:`GenerateConfig.to_dict`) is what
the dataset's manifest stores and what :attr:`GenerateConfig.hash` (SHA-256 of its canonical
JSON) identifies: two files that spell the same settings differently have the same hash.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import numbers
from pathlib import Path

from graspsim.assets.hand_names import DEFAULT_HAND, is_default_hand
from graspsim.errors import ConfigError, check_kind, refuse_unknown_keys, whole_number
from graspsim.sim.config import SamplerConfig, ShakeConfig
from graspsim.sim.scene import SceneSettings
from graspsim.tomlfile import read_toml

TABLES = ("dataset", "sampler", "shake", "plan")


@dataclasses.dataclass(frozen=True)
class DatasetSettings:
    """What to generate.

    name : a label for people (stored in the manifest).
    objects : object names (built-in or built user objects), in dataset order.
    grasps_per_object : grasps sampled per object (>= 1; the thesis: 58, 522 in all).
    trials : shake trials per grasp (>= 1; the thesis: 10).
    seed : the dataset seed (>= 0); every grasp's and trial's randomness derives from it
        (see :mod:`graspsim.data.jobs`).
    hand : the hand (``graspsim hand list``; :mod:`graspsim.assets.hands`), "barrett" by
        default; a config that leaves it at the default keeps its hash.
    """

    objects: tuple[str, ...]
    name: str = "dataset"
    grasps_per_object: int = 58
    trials: int = 10
    seed: int = 0
    hand: str = DEFAULT_HAND

    def __post_init__(self):
        where = "[dataset]"
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"{where} name: expected a non-empty string, got {self.name!r}")
        objects = self.objects
        if isinstance(objects, str) or not isinstance(objects, list | tuple) or not objects \
                or not all(isinstance(o, str) and o for o in objects):
            raise ConfigError(f"{where} objects: expected a non-empty list of object names, got "
                              f"{objects!r}")
        if len(set(objects)) != len(objects):
            raise ConfigError(f"{where} objects: names repeat in {list(objects)}")
        object.__setattr__(self, "objects", tuple(objects))
        for key in ("grasps_per_object", "trials"):
            whole_number(f"{where} {key}", getattr(self, key), 1)
        whole_number(f"{where} seed", self.seed, 0)
        if not isinstance(self.hand, str):
            raise ConfigError(f"{where} hand: expected a hand name, got {self.hand!r}")

    def check_known(self) -> None:
        """The objects and the hand against the registries (the object library, the hands):
        ConfigError naming the unknown ones and the known ones. The constructor checks values
        only; :func:`load_config`, :meth:`GenerateConfig.from_dict` and ``generate`` call this."""
        where = "[dataset]"
        from graspsim.assets.hands import UnknownHandError, get_hand
        from graspsim.objects import builtin_names, user_names

        known = builtin_names() + [n for n in user_names() if n not in builtin_names()]
        unknown = [o for o in self.objects if o not in known]
        if unknown:
            raise ConfigError(f"{where} objects: unknown object(s) {unknown}; known objects are "
                              f"{known} (build your own with 'graspsim objects build')")
        try:
            get_hand(self.hand)
        except UnknownHandError as exc:
            raise ConfigError(f"{where} hand: {exc}") from None


@dataclasses.dataclass(frozen=True)
class PlanSettings:
    """Which grasps to shake (:mod:`graspsim.data.planned`): every one (``tests = 0``, the
    default), or ``tests`` of them chosen by :class:`graspsim.learn.TestPlanner` to certify
    the largest region where the surrogate label can stand in for the shake.

    tests : shake trials' budget, in grasps (0: shake every grasp).
    batch : grasps per planner batch (the planner refits after each exploration batch).
    target, delta : the precision to certify and the allowed probability of missing it.
    certify_fraction : share of the budget (and of the pool) kept for certification.
    surrogate : the surrogate column; ``threshold`` and ``higher_is_success`` default to its
        documented definition (:mod:`graspsim.learn.surrogates`); give both for another column.
    classifier, bin_size : the classifier trained on the surrogate labels and the kd-tree's
        leaf size (as in ``graspsim active``).
    strategy : "active", "random" or "random_positive" (the baselines of ``graspsim active``).
    """

    tests: int = 0
    batch: int = 50
    target: float = 0.9
    delta: float = 0.1
    certify_fraction: float = 0.5
    surrogate: str = "energy_contact"
    threshold: float | None = None
    higher_is_success: bool | None = None
    classifier: str = "local_lr"
    bin_size: int = 30
    strategy: str = "active"

    def __post_init__(self):
        where = "[plan]"
        whole_number(f"{where} tests", self.tests, 0)
        whole_number(f"{where} batch", self.batch, 1)
        whole_number(f"{where} bin_size", self.bin_size, 2)
        for key in ("target", "delta", "certify_fraction"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not 0.0 < float(value) < 1.0:
                raise ConfigError(f"{where} {key}: expected a number strictly between 0 and 1, "
                                  f"got {value!r}")
            object.__setattr__(self, key, float(value))
        if self.threshold is not None:
            if isinstance(self.threshold, bool) or not isinstance(self.threshold, numbers.Real):
                raise ConfigError(f"{where} threshold: expected a number, got "
                                  f"{self.threshold!r}")
            object.__setattr__(self, "threshold", float(self.threshold))
        if self.higher_is_success is not None and not isinstance(self.higher_is_success, bool):
            raise ConfigError(f"{where} higher_is_success: expected true or false, got "
                              f"{self.higher_is_success!r}")

    def check_known(self) -> None:
        """The strategy, classifier and surrogate against learn's registries (only for an
        enabled plan: the default loads no scikit-learn); ConfigError with the known names. The
        constructor checks values only; :meth:`GenerateConfig.check_known` calls this."""
        where = "[plan]"
        if not self.enabled:
            return
        from graspsim.learn.active import STRATEGIES
        from graspsim.learn.classifiers import CLASSIFIER_LABELS
        from graspsim.learn.surrogates import SURROGATES
        from graspsim.schema import METRIC_NAMES
        from graspsim.surrogates import SCORED

        for key, known in (("strategy", STRATEGIES), ("classifier", tuple(CLASSIFIER_LABELS))):
            if getattr(self, key) not in known:
                raise ConfigError(f"{where} {key}: unknown {key} {getattr(self, key)!r}; "
                                  f"choose from {list(known)}")
        # the registry's scored surrogates, the metrics and the raw epsilon: what a record holds
        scored = tuple(dict.fromkeys((*(s.column for s in SCORED), *METRIC_NAMES, "gws_epsilon")))
        if self.surrogate not in scored:
            raise ConfigError(f"{where} surrogate: {self.surrogate!r} is not a score a grasp "
                              f"record holds; choose from {list(scored)}")
        if self.surrogate not in SURROGATES and self.threshold is not None \
                and self.higher_is_success is None:
            raise ConfigError(f"{where} higher_is_success: required for the undocumented "
                              f"surrogate {self.surrogate!r} (true when higher values are "
                              "better, as for epsilon)")
        try:
            self.surrogate_definition()
        except ConfigError as exc:
            raise ConfigError(f"{where} surrogate: {exc} (in the config: threshold = ..., "
                              "higher_is_success = ...)") from None

    @property
    def enabled(self) -> bool:
        """Whether the job is planned (``tests`` > 0: shake only the grasps the planner picks)."""
        return self.tests > 0

    def surrogate_definition(self):
        """The :class:`graspsim.learn.surrogates.Surrogate` this plan labels with."""
        from graspsim.learn.surrogates import surrogate

        return surrogate(self.surrogate, self.threshold, self.higher_is_success)


@dataclasses.dataclass(frozen=True)
class GenerateConfig:
    """The whole job: what to generate, how to sample grasps, how to shake them, and (only
    with ``[plan] tests``) which of them to shake."""

    dataset: DatasetSettings
    sampler: SamplerConfig = SamplerConfig()
    shake: ShakeConfig = ShakeConfig()
    plan: PlanSettings = dataclasses.field(default_factory=PlanSettings)

    def to_dict(self) -> dict:
        """JSON-ready, every default filled in (the manifest's ``config``). ``plan`` appears
        only when it is enabled, so a config that shakes every grasp keeps its hash."""
        dataset = {**dataclasses.asdict(self.dataset), "objects": list(self.dataset.objects)}
        if is_default_hand(dataset["hand"]):
            del dataset["hand"]  # configs written before there were other hands keep their hash
        out = {
            "dataset": dataset,
            "sampler": self.sampler.to_dict(),
            "shake": _plain(self.shake.to_dict()),
        }
        if self.plan.enabled:
            out["plan"] = dataclasses.asdict(self.plan)
        return out

    @property
    def hash(self) -> str:
        """SHA-256 (hex) of the canonical JSON of :meth:`to_dict`."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def n_tasks(self) -> int:
        """Grasps in the dataset: objects x grasps per object."""
        return len(self.dataset.objects) * self.dataset.grasps_per_object

    def replace_dataset(self, **changes) -> GenerateConfig:
        """A copy with some [dataset] settings changed (checked again)."""
        return dataclasses.replace(self, dataset=dataclasses.replace(self.dataset, **changes)) \
            .check_known()

    def replace_plan(self, **changes) -> GenerateConfig:
        """A copy with some [plan] settings changed (checked again)."""
        return dataclasses.replace(self, plan=dataclasses.replace(self.plan, **changes)) \
            .check_known()

    def replace_shake(self, **changes) -> GenerateConfig:
        """A copy with some [shake] settings changed (``backend=``, ``warp_device=``: the
        command line's ``--backend`` / ``--warp-device``), checked again."""
        return dataclasses.replace(self, shake=dataclasses.replace(self.shake, **changes)) \
            .check_known()

    def check_known(self) -> GenerateConfig:
        """Check every name against its registry (:meth:`DatasetSettings.check_known`,
        :meth:`PlanSettings.check_known`); returns the config, ConfigError with the fix."""
        self.dataset.check_known()
        self.plan.check_known()
        return self

    @classmethod
    def from_dict(cls, document: dict, where: str = "config") -> GenerateConfig:
        """From a parsed TOML document (or :meth:`to_dict`'s output)."""
        if not isinstance(document, dict):
            raise ConfigError(f"{where}: expected tables {list(TABLES)}")
        # an [evaluate] table belongs to the experiment (graspsim evaluate / reproduce), so one
        # file can configure the whole pipeline
        unknown = sorted(set(document) - set(TABLES) - {"evaluate"})
        if unknown:
            raise ConfigError(f"{where}: unknown table(s) or key(s) {unknown}; known tables are "
                              f"{[f'[{t}]' for t in TABLES]}")
        tables = {}
        for name in TABLES:
            table = document.get(name, {})
            if not isinstance(table, dict):
                raise ConfigError(f"{where}: '{name}' must be a table ([{name}])")
            tables[name] = table
        if "dataset" not in document:
            raise ConfigError(f"{where}: missing the [dataset] table (at least: objects = [...])")
        dataset = tables["dataset"]
        _known_keys("[dataset]", DatasetSettings, dataset)
        if "objects" not in dataset:
            raise ConfigError("[dataset] objects: missing; list the objects to grasp, e.g. "
                              "objects = [\"soda_can\", \"pitcher\"]")
        dataset = DatasetSettings(**dataset)
        sampler_table = SamplerConfig.attribute_keys(tables["sampler"])  # TOML names too
        _known_keys("[sampler]", SamplerConfig, sampler_table)
        _check_types("[sampler]", SamplerConfig, sampler_table)
        shake_table = dict(tables["shake"])
        preset = shake_table.pop("preset", None)
        if preset is not None and not isinstance(preset, str):
            raise ConfigError(f"[shake] preset: expected a protocol name, got {preset!r}")
        _known_keys("[shake]", ShakeConfig, shake_table)
        scene = shake_table.get("scene", {})
        if not isinstance(scene, dict):
            raise ConfigError("[shake] scene: must be a table ([shake.scene])")
        scene = dict(scene)
        _known_keys("[shake.scene]", SceneSettings, scene)
        _check_types("[shake.scene]", SceneSettings, scene)
        shake_values = {k: v for k, v in shake_table.items() if k != "scene"}
        _check_types("[shake]", ShakeConfig, shake_values)
        shake_table = {**shake_values, **({"scene": scene} if "scene" in shake_table else {})}
        try:
            sampler = SamplerConfig.from_dict(sampler_table)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"[sampler]: {exc}") from None
        if preset is not None:
            shake_table["preset"] = preset
        try:
            shake = ShakeConfig.from_dict(shake_table)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"[shake]: {exc}") from None
        plan_table = dict(tables["plan"])
        _known_keys("[plan]", PlanSettings, plan_table)
        _check_types("[plan]", PlanSettings, plan_table)
        return cls(dataset, sampler, shake, PlanSettings(**plan_table)).check_known()


def load_config(path: str | Path) -> GenerateConfig:
    """Read a generation config from a TOML file (see the module docstring)."""
    return GenerateConfig.from_dict(read_toml(path), where=str(path))


# -- checks -------------------------------------------------------------------------------------


def _known_keys(where: str, cls, table: dict) -> None:
    refuse_unknown_keys(table, cls, "key(s)", where=where)


def _check_types(where: str, cls, table: dict) -> None:
    """Each value has its default's kind (:func:`graspsim.errors.check_kind`, any number for a
    float; a list for a tuple); an integer where a float is expected becomes a float (in place,
    so that ``1`` and ``1.0`` give the same config hash)."""
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    for key, value in table.items():
        default = defaults.get(key, dataclasses.MISSING)
        check_kind(f"{where} {key}", default, value, finite=False)
        if isinstance(default, float):
            table[key] = float(value)
        elif isinstance(default, tuple) and not isinstance(value, list | tuple):
            raise ConfigError(f"{where} {key}: expected a list, got {value!r}")


def _plain(value):
    """Tuples as lists, recursively (JSON-ready, and equal after a JSON round trip)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value
