"""Every parameter of a grasp-and-shake trial and of the grasp sampler, in one place, with its
default and its reason: :class:`ShakeConfig` (``[shake]``), :class:`SamplerConfig` (``[sampler]``).
"""

from __future__ import annotations

import dataclasses
import math
import re

from graspsim.errors import ConfigError, check_field_types, refuse_unknown_keys
from graspsim.schema import SUCCESS_THRESHOLD
from graspsim.sim.scene import SceneSettings

#: What can step the labelled trials ([shake] backend).
BACKENDS = ("mujoco", "warp")


@dataclasses.dataclass(frozen=True)
class ShakeConfig:
    """The shake protocol (lengths in metres, times in seconds, angles in degrees).

    Phases, in order (graspsim.sim.trajectory):

    1. start ``backoff`` behind the grasp pose along the approach axis (-z of the palm), fingers
       at the grasp's pre-shape, spread set; ``approach_time`` to move to the grasp pose;
    2. close: every finger commanded to fully closed (GraspIt!'s autoGrasp; the servos are torque
       limited so fingers stop on contact and squeeze), ``close_time`` (the hand closes freely in
       0.96 s); then ``settle_time`` with everything still;
    3. lift ``lift_height`` straight up in ``lift_time``;
    4. shake: for each world axis in ``shake_axes``, ``shake_cycles`` cycles of
       +-``shake_amplitude`` at ``shake_frequency``; then ``twist_cycles`` cycles of
       +-``twist_amplitude`` about the approach axis (defaults: +-5 cm along x, y, z at 2 Hz, two
       cycles each, then +-30 deg, as Get a Grip shakes +-5 cm and the thesis "vigorously");
       each segment's sinusoid rises and fades over a quarter of its first and last cycle so the
       wrist starts and stops at rest;
    5. hold still for ``hold_time``.

    Outcome (graspsim.sim.outcome): a trial succeeds when, at the end, the object is off the
    table (no table contact and raised at least ``min_lift`` above its resting height), still
    touched by the hand, and its pose in the palm frame has moved less than ``max_slip`` metres
    and ``max_rotation`` degrees since the lift began.

    Perturbations per trial (seeded): palm position, Gaussian ``pose_noise`` m per axis; palm
    orientation, a rotation about a random axis by a Gaussian angle of ``angle_noise`` deg;
    object mass and friction, uniform factors in 1 +- ``mass_noise`` / ``friction_noise``;
    shake and twist phases, uniform in [0, 2 pi).

    Label: success rate over valid trials (unstable and invalid trials are left out) >=
    ``success_threshold`` (the thesis: 8 of 10).

    ``max_object_speed``: an object faster than this (m/s) means the contact solver blew up; the
    trial is ``unstable`` (the shake's own peak speed is under 0.8 m/s).

    ``mass_scale`` and ``friction_scale`` multiply the object's nominal mass (and inertia) and
    friction before the per-trial noise: studies of heavier or more slippery objects.

    ``nominal_trial``: also run the unperturbed trial (the grasp as sampled, nominal mass and
    friction, zero shake phases), recorded apart from the labelled trials (dataset columns
    ``nominal_status``, ``nominal_held``): a cheap simulated surrogate, one trial's cost, that
    never enters the success rate or the label.

    ``sequential_decision``: run a grasp's trials in rounds (in order: trial i is perturbed as
    without it) and stop once its label can no longer change, whatever the remaining trials
    give (:func:`graspsim.schema.label_settled`). The label is the one all the trials would
    give; the recorded success rate, over the trials run, is not (a grasp that always holds
    stops at 8 of 10 and records 8/8), so it is off by default.

    ``backend``: what steps the labelled trials: ``"mujoco"`` (MuJoCo's C library through
    ``mujoco.rollout``, float64; the default) or ``"warp"`` (MuJoCo Warp: every trial of a
    chunk of grasps one world of a batch, float32, :mod:`graspsim.sim.warp_batch`; needs the
    ``gpu`` extra). Sampling, the nominal closing the scores read and ``nominal_trial`` stay on
    MuJoCo's C library either way. ``warp_device``: Warp's device for ``"warp"``: ``"cuda"``
    (or ``"cuda:N"``), or ``"cpu"`` (Warp's CPU device: slow, for tests and debugging).
    """

    backoff: float = 0.06
    approach_time: float = 0.5
    close_time: float = 1.2
    settle_time: float = 0.3
    lift_height: float = 0.15
    lift_time: float = 1.0
    shake_amplitude: float = 0.05
    shake_frequency: float = 2.0
    shake_cycles: int = 2
    shake_axes: tuple[str, ...] = ("x", "y", "z")
    twist_amplitude: float = 30.0
    twist_cycles: int = 2
    hold_time: float = 0.5
    pose_noise: float = 0.003
    angle_noise: float = 2.0
    mass_noise: float = 0.15
    friction_noise: float = 0.15
    min_lift: float = 0.05
    max_slip: float = 0.03
    max_rotation: float = 20.0
    max_object_speed: float = 20.0
    success_threshold: float = SUCCESS_THRESHOLD
    mass_scale: float = 1.0
    friction_scale: float = 1.0
    scene: SceneSettings = SceneSettings()
    nominal_trial: bool = False
    sequential_decision: bool = False
    backend: str = "mujoco"
    warp_device: str = "cuda"

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "backend":
                if value not in BACKENDS:
                    raise ConfigError(f"backend must be one of {list(BACKENDS)}, got {value!r}")
            elif f.name == "warp_device":
                if not isinstance(value, str) or not re.fullmatch(r"cpu|cuda(:\d+)?", value):
                    raise ConfigError(f"warp_device must be \"cuda\", \"cuda:N\" or \"cpu\", got "
                                      f"{value!r}")
            elif f.name == "shake_axes":
                if not all(a in ("x", "y", "z") for a in value):
                    raise ConfigError(f"shake_axes must be a list of 'x', 'y', 'z', got {value!r}")
                object.__setattr__(self, "shake_axes", tuple(value))
            elif f.name == "scene":
                if not isinstance(value, SceneSettings):
                    raise ConfigError("scene must be a SceneSettings")
            elif f.name in ("nominal_trial", "sequential_decision"):
                if not isinstance(value, bool):
                    raise ConfigError(f"{f.name} must be true or false, got {value!r}")
            elif f.name in ("shake_cycles", "twist_cycles"):
                if not isinstance(value, int) or value < 0:
                    raise ConfigError(f"{f.name} must be a whole number >= 0, got {value!r}")
            elif not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
                raise ConfigError(f"{f.name} must be a finite number >= 0, got {value!r}")
        if not 0.0 < self.success_threshold <= 1.0:
            raise ConfigError("success_threshold must lie in (0, 1]")
        if self.close_time <= 0 or self.shake_frequency <= 0:
            raise ConfigError("close_time and shake_frequency must be > 0")
        if self.mass_scale <= 0 or self.friction_scale <= 0:
            raise ConfigError("mass_scale and friction_scale must be > 0")
        if self.backend == "warp" and self.sequential_decision:
            raise ConfigError("sequential_decision stops a grasp's trials early to save CPU time; "
                              "backend = \"warp\" runs every trial of a batch at once: turn one "
                              "of them off")

    @classmethod
    def from_dict(cls, data: dict) -> ShakeConfig:
        """A config from plain values (TOML/JSON); unknown keys are refused by name. A
        ``preset`` key (:data:`PRESETS`) starts from that protocol; the other keys override it
        (``scene`` keys one by one)."""
        data = dict(data)
        name = data.pop("preset", None)
        refuse_unknown_keys(data, cls, "shake setting(s)")
        if name is not None:
            base = preset_values(name)
            scene = {**base.get("scene", {}), **data.get("scene", {})} \
                if isinstance(data.get("scene", {}), dict) else data["scene"]
            data = {**base, **data, **({"scene": scene} if scene else {})}
        if "scene" in data:
            scene = data["scene"]
            if not isinstance(scene, dict):
                raise ConfigError("scene must be a table of scene settings ([shake.scene])")
            refuse_unknown_keys(scene, SceneSettings, "scene setting(s)")
            data["scene"] = SceneSettings(**scene)
        return cls(**data)

    @classmethod
    def preset(cls, name: str, **overrides) -> ShakeConfig:
        """The named protocol of :data:`PRESETS`, with ``overrides`` (plain values)."""
        return cls.from_dict({"preset": name, **overrides})

    def to_dict(self) -> dict:
        """Plain values; ``nominal_trial`` and ``sequential_decision`` only when on, ``backend``
        and ``warp_device`` only when not the defaults, so configs without them keep their
        hash."""
        out = dataclasses.asdict(self)
        out["shake_axes"] = list(self.shake_axes)
        for key in ("nominal_trial", "sequential_decision"):
            if not out[key]:
                del out[key]
        if out["backend"] == "mujoco":
            del out["backend"]
        if out["warp_device"] == "cuda":
            del out["warp_device"]
        return out


#: Named shake protocols: the settings each changes from the defaults, and the trials per grasp
#: it is meant for (``[dataset] trials``). "reference" is the default; each was measured by
#: ``experiments/benchmarks/label_cost.py`` (216 grasps over the nine objects) against
#: "reference" and its noise floor (two reference runs agree on 0.963 of the labels):
#:
#: - "reference": the protocol the first labels were made with, every phase as documented on
#:   :class:`ShakeConfig`, 10 trials.
#: - "short": the same shake, rule, perturbations, 2 ms step and closing (1.2 s: the hand
#:   closes freely in 0.96 s) with a shorter approach, settling, lift and hold and one cycle
#:   per shake segment; 10 trials. A label costs 1/1.75 of the reference's shake CPU time and
#:   agrees with the reference's on 0.945 of the grasps (target: floor - 0.02 = 0.943).
#: - "fast": "short" with 0.3 s settling, a 3 ms step and 5 trials (at least 4 must hold: the
#:   same 0.8), for quick iterations: 1/4.36 of the reference's cost, agreement 0.939, just
#:   short of the target. Closing in 0.9 s instead of 1.2 (this preset until now: 4.96x at
#:   0.935) cost most of its agreement: fingers that had not finished closing were lifted.
#: - "fast_xy": "short" at a 3 ms step with 5 trials, shaken along x and y only (no vertical
#:   shake segment; the twist kept): 1/5.09 of the reference's cost, agreement 0.935 by the
#:   pairs of runs, 0.941 resampled from all trials (noise floor 0.963 and 0.956): the first
#:   protocol at 5x within the target by the resampled estimate (gap 0.014 +- 0.007), not by
#:   the pairs' (0.028). Dropping the vertical segment changed 0.4% of the trial outcomes and no
#:   label of 90 grasps shaken with the same perturbations. Not the same labels everywhere: on
#:   the remote it agrees on 0.70 (base rate 0.26 -> 0.49; a reference rerun: 0.83), through
#:   the shorter phases and the 3 ms step (README, "Protocols and what a label costs").
#: - "lean": "fast_xy" without the twist, with 6 trials (at least 5 must hold: the rule whose
#:   chance of a success label follows 8 of 10's most closely; 4 of 5 labels marginal grasps a
#:   success more often, raising the remote's base rate by 0.09 from the rule alone): 1/5.16
#:   of the reference's cost, agreement 0.940 by the pairs (short of the target's 0.943), 0.939
#:   resampled (gap 0.016 +- 0.008, of which the trial count alone explains 0.007). The remote
#:   still moves (base rate 0.26 -> 0.40).
_SHORT = {"approach_time": 0.2, "backoff": 0.03, "close_time": 1.2, "settle_time": 0.1,
          "lift_time": 0.5, "shake_cycles": 1, "twist_cycles": 1, "hold_time": 0.1}
PRESETS = {
    "reference": {"trials": 10, "shake": {}},
    "short": {"trials": 10, "shake": dict(_SHORT)},
    "fast": {"trials": 5, "shake": {**_SHORT, "settle_time": 0.3,
                                    "scene": {"timestep": 0.003}}},
    "fast_xy": {"trials": 5, "shake": {**_SHORT, "shake_axes": ("x", "y"),
                                       "scene": {"timestep": 0.003}}},
    "lean": {"trials": 6, "shake": {**_SHORT, "shake_axes": ("x", "y"), "twist_cycles": 0,
                                    "scene": {"timestep": 0.003}}},
}


def preset_values(name: str) -> dict:
    """The [shake] values of preset ``name`` (ConfigError naming the presets otherwise)."""
    if name not in PRESETS:
        raise ConfigError(f"[shake] preset: unknown protocol {name!r}; choose one of "
                          f"{sorted(PRESETS)}")
    return {k: (dict(v) if isinstance(v, dict) else v)
            for k, v in PRESETS[name]["shake"].items()}


def preset_trials(name: str) -> int:
    """Trials per grasp the preset is meant for."""
    preset_values(name)
    return int(PRESETS[name]["trials"])


#: The grasp sampler's strategies (:mod:`graspsim.sim.sampling`).
STRATEGIES = ("plausible", "broad")
#: The spread presets' TOML keys (``[sampler]``) -> :class:`SamplerConfig` attributes. The TOML
#: keys are what :meth:`SamplerConfig.to_dict` writes, so that the config hash of every dataset
#: made before the attributes were renamed stays the same; TOML takes the attribute names too.
SPREAD_PRESET_KEYS = {"preshapes": "spreads", "wrap_preshapes": "wrap_spreads",
                      "end_preshapes": "end_spreads"}


@dataclasses.dataclass(frozen=True)
class SamplerConfig:
    """Parameters of the grasp sampler (angles in degrees, lengths in metres).

    strategy : "plausible" (grasps as a person picks them, :mod:`graspsim.sim.plausible`) or
        "broad" (the earlier sampler: approach directions over the whole upper view sphere).

    Both strategies: ``min_elevation`` / ``max_elevation`` (approach directions, 0 horizontal,
    90 straight down; never from below the support), ``roll_jitter``, ``spread_jitter``,
    ``aim_jitter`` (of the mean cross-section), ``curl_range`` (the pre-shape, each finger's
    pre-curl, of fingertip-led candidates, rad), ``standoff`` (stop short of first contact),
    ``min_fingers`` (fingers that must touch after closing), ``max_attempts``.

    Broad only: ``curl_probability`` (share of pre-shaped candidates), ``axis_offset`` (aim
    along e1, fraction of its length), ``aligned_roll`` (share of
    candidates with the fingers curling around e1), ``spreads`` (spread presets, deg, with
    their probabilities; the rest uniform up to the largest).

    Plausible only (the reasons are in :mod:`graspsim.sim.plausible`): ``wrap_probability``
    (share of approaches perpendicular to e1), ``power_probability`` (share of power grasps:
    open fingers, the palm within ``max_palm_gap`` m of the object after closing; the others are
    precision grasps pre-curled within ``curl_range``), ``max_end_aspect`` (objects at least
    this elongated are only wrapped), ``flat_thickness`` (thinner objects are approached onto
    their broad face only, m), ``approach_jitter`` (deg off the principal axis), ``min_width`` /
    ``max_width`` (the object's extent along the closing line that the hand spans),
    ``around_probability`` (a wrap closes around the long axis when it can), ``centre_offset``
    (aim along the free axis, fraction of the extent), ``wrap_spreads`` / ``end_spreads``
    (spread presets of wraps and end grasps), ``require_antipodal`` (two real contacts on
    different links face each other within the friction cone), ``max_centre_offset`` (the
    contacts' centroid from the centre of mass along e1, fraction of its length).

    The spread presets' TOML keys are ``preshapes``, ``wrap_preshapes`` and ``end_preshapes``
    (:data:`SPREAD_PRESET_KEYS`; the attribute names are accepted too): :meth:`to_dict` keeps
    them, and with them every earlier dataset's config hash.
    """

    strategy: str = "plausible"
    min_elevation: float = 0.0
    max_elevation: float = 90.0
    axis_offset: float = 0.3
    aim_jitter: float = 0.1
    aligned_roll: float = 0.5
    roll_jitter: float = 15.0
    spreads: tuple[tuple[float, float], ...] = ((0.0, 0.35), (60.0, 0.3), (90.0, 0.15))
    spread_jitter: float = 5.0
    curl_probability: float = 0.4
    curl_range: tuple[float, float] = (0.3, 1.2)
    standoff: float = 0.005
    min_fingers: int = 2
    max_attempts: int = 3000
    wrap_probability: float = 0.75
    power_probability: float = 0.6
    max_palm_gap: float = 0.02
    max_end_aspect: float = 1.6
    flat_thickness: float = 0.03
    approach_jitter: float = 10.0
    min_width: float = 0.015
    max_width: float = 0.2
    around_probability: float = 0.8
    centre_offset: float = 0.15
    wrap_spreads: tuple[tuple[float, float], ...] = ((0.0, 0.6), (60.0, 0.3))
    end_spreads: tuple[tuple[float, float], ...] = ((60.0, 0.6), (0.0, 0.3))
    require_antipodal: bool = True
    max_centre_offset: float = 0.25

    def __post_init__(self):
        check_field_types(self, "[sampler]")
        negative = [f.name for f in dataclasses.fields(self)
                    if isinstance(f.default, float) and getattr(self, f.name) < 0]
        if negative:
            raise ConfigError(f"[sampler] {negative[0]}: must be >= 0, got "
                              f"{getattr(self, negative[0])!r}")
        if self.strategy not in STRATEGIES:
            raise ConfigError(f"sampler strategy must be one of {list(STRATEGIES)}, got "
                              f"{self.strategy!r}")
        for key, attribute in SPREAD_PRESET_KEYS.items():
            presets = getattr(self, attribute)
            total = sum(p for _, p in presets)
            if not 0 <= total <= 1 or any(not 0 <= s <= 180 for s, _ in presets):
                raise ConfigError(f"sampler {key} ({attribute}) must be [spread deg 0..180, "
                                  "probability] pairs whose probabilities sum to at most 1")
        for key in ("wrap_probability", "around_probability", "power_probability"):
            if not 0 <= getattr(self, key) <= 1:
                raise ConfigError(f"sampler {key} must lie in 0..1")
        if not 0 < self.min_width <= self.max_width:
            raise ConfigError("sampler widths must satisfy 0 < min_width <= max_width (m)")
        if self.max_end_aspect < 1 or self.flat_thickness < 0:
            raise ConfigError("sampler max_end_aspect must be >= 1 and flat_thickness >= 0")
        if self.centre_offset < 0 or self.max_centre_offset <= 0 or self.approach_jitter < 0:
            raise ConfigError("sampler centre_offset and approach_jitter must be >= 0 and "
                              "max_centre_offset > 0")
        if not 0 <= self.min_elevation <= self.max_elevation <= 90:
            raise ConfigError("sampler elevations must satisfy 0 <= min_elevation <= "
                              "max_elevation <= 90 (approaching from below the table is not "
                              "possible)")
        if not (0 <= self.curl_probability <= 1
                and 0 <= self.curl_range[0] <= self.curl_range[1] <= 2.4):
            raise ConfigError("sampler curl_probability must lie in 0..1 and curl_range be "
                              "[low, high] rad within 0..2.4")
        if self.max_attempts < 1 or not 1 <= self.min_fingers <= 3:
            raise ConfigError("sampler max_attempts must be >= 1 and min_fingers 1..3")

    @staticmethod
    def attribute_keys(data: dict) -> dict:
        """``[sampler]`` values with the spread presets' TOML keys (:data:`SPREAD_PRESET_KEYS`)
        renamed to the attributes; ConfigError when a table gives both names of one setting."""
        both = [key for key, attribute in SPREAD_PRESET_KEYS.items()
                if key in data and attribute in data]
        if both:
            raise ConfigError(f"sampler {both[0]} and {SPREAD_PRESET_KEYS[both[0]]} are one "
                              "setting: give one of them")
        return {SPREAD_PRESET_KEYS.get(k, k): v for k, v in data.items()}

    @classmethod
    def from_dict(cls, data: dict) -> SamplerConfig:
        """A config from ``[sampler]`` values (TOML/JSON; :meth:`to_dict`'s output); unknown
        keys are refused by name."""
        refuse_unknown_keys(data, {f.name for f in dataclasses.fields(cls)}
                            | set(SPREAD_PRESET_KEYS), "sampler setting(s)")
        data = cls.attribute_keys(data)
        if "curl_range" in data:
            data["curl_range"] = tuple(float(v) for v in data["curl_range"])
        for key, attribute in SPREAD_PRESET_KEYS.items():
            if attribute in data:
                try:
                    data[attribute] = tuple((float(s), float(p)) for s, p in data[attribute])
                except (TypeError, ValueError) as exc:
                    raise ConfigError(f"sampler {key} ({attribute}) must be a list of "
                                      "[spread_deg, probability] pairs") from exc
        try:
            return cls(**data)
        except TypeError as exc:
            raise ConfigError(f"bad sampler setting: {exc}") from exc

    def to_dict(self) -> dict:
        """Plain values under the TOML keys (the spread presets' as before their attributes
        were renamed: the config hash is computed over this)."""
        toml_key = {attribute: key for key, attribute in SPREAD_PRESET_KEYS.items()}
        out = {toml_key.get(k, k): v for k, v in dataclasses.asdict(self).items()}
        for key, attribute in SPREAD_PRESET_KEYS.items():
            out[key] = [list(p) for p in getattr(self, attribute)]
        out["curl_range"] = list(self.curl_range)
        return out
