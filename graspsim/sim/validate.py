"""``graspsim validate``: the shake scene's contact physics against answers solved by hand.

Each check builds a rig (:mod:`graspsim.sim.rigs`) with the physics options of the
:class:`~graspsim.sim.config.ShakeConfig` being validated (its ``scene``: timestep, integrator,
cone, impratio, noslip) and the object library's contact parameters, measures one number, and
compares it with the analytic one:

- ``pinch_static``: two pads squeezing a box with normal force F and friction mu hold a static
  load up to m g = 2 mu F (Coulomb). Measured: the heaviest box (bisection, 0.1% steps) that
  slips under 1 mm; for mu in {0.3, 0.6, 1.0} and F in {5, 15} N; within 10%.
- ``pinch_accel``: the same while the pads accelerate upward at a, the shake's peak
  acceleration (the largest the commanded palm reaches,
  :func:`graspsim.sim.trajectory.shake_peak`: 24.4 m/s^2 by default, three times
  amplitude x (2 pi f)^2 where each segment's sinusoid rises and fades): m (g + a) = 2 mu F;
  within 10%.
- ``twist``: two single-point pads (condim 4) resist a twist about the pinch axis up to
  2 mu_t F, mu_t the object's torsional coefficient; F in {5, 15} N; within 20%.
- ``hand_creep``: the Barrett hand holding a 0.5 kg box by friction alone creeps under 1 mm in
  10 s.
- ``hand_accel_lag``: while the wrist accelerates, MuJoCo sizes contact forces against the mass
  matrix before an implicit integrator (``implicitfast``) integrates the wrist servo's damping,
  so a held object lags its hand in proportion to the speed gained and slips where friction is
  near its limit (mujoco issue 3443, limitation 1; the scene's ``Euler`` integrates actuator
  damping explicitly and shows almost none). Measured: the lag at the shake's peak speed (0.74
  m/s by default); bound: a tenth of the slip a trial may show (``max_slip``).
- ``hand_twist_lag``: the same artefact about the approach axis while the wrist twists at the
  twist's peak angular acceleration and speed (255 rad/s^2, 7.7 rad/s by default); bound: a
  tenth of ``max_rotation``. With ``implicitfast`` and a wrist without rotational armature (the
  arm's wrist drive's inertia) the box lags 2.9 degrees here, and marginal grasps' labels changed
  with the time step.
- ``fingertip_force``: each finger closing on a fixed block pushes 15 N (the design value of
  ``models/barrett``), within 15%.
- ``closing_time``: the hand closes freely in about 1 s (Barrett's specification), within 20%.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from graspsim.assets import hand_measure
from graspsim.assets.hand import FINGERS, FINGERTIP_FORCE_N
from graspsim.sim import rigs
from graspsim.sim.config import ShakeConfig
from graspsim.sim.trajectory import shake_peak, twist_peak

#: Friction coefficients and squeezing forces (N) of the pinch checks.
PINCH_MU = (0.3, 0.6, 1.0)
PINCH_FORCES = (5.0, 15.0)
#: Slip (m) under which a pinched box counts as held; rotation (deg) for the twist.
HELD_SLIP = 1e-3
HELD_ROTATION = 1.0
#: The Barrett's free closing time (s): about 1 s per Barrett Technology's BH8-series
#: (BH8-280/282) specification.
CLOSING_TIME_S = 1.0


@dataclasses.dataclass(frozen=True)
class Check:
    """One validation: ``measured`` against ``expected``.

    kind "relative": passes when |measured / expected - 1| <= tolerance; "max": passes when
    measured <= expected (a bound; ``tolerance`` is 0).
    """

    name: str
    measured: float
    expected: float
    tolerance: float
    unit: str
    kind: str = "relative"
    detail: str = ""

    @property
    def passed(self) -> bool:
        """The measurement lies within the tolerance (or under the bound)."""
        if not np.isfinite(self.measured):
            return False
        if self.kind == "max":
            return self.measured <= self.expected
        return abs(self.measured / self.expected - 1.0) <= self.tolerance

    def to_dict(self) -> dict:
        """JSON-ready; a measurement that could not be made (NaN: MuJoCo warned) is null."""
        measured = float(self.measured) if np.isfinite(self.measured) else None
        return {"name": self.name, "measured": measured,
                "expected": float(self.expected), "tolerance": float(self.tolerance),
                "unit": self.unit, "kind": self.kind, "passed": self.passed,
                "detail": self.detail}


@dataclasses.dataclass(frozen=True)
class ValidationReport:
    """Every check of a :func:`validate` run, the config it validated and its wall seconds."""

    checks: tuple[Check, ...]
    config: ShakeConfig
    seconds: float

    @property
    def passed(self) -> bool:
        """Every check passed."""
        return all(c.passed for c in self.checks)

    def to_dict(self) -> dict:
        """JSON-ready: the checks, the validated scene settings, the seconds."""
        return {"passed": self.passed, "checks": [c.to_dict() for c in self.checks],
                "scene": dataclasses.asdict(self.config.scene),
                "seconds": round(self.seconds, 2)}

    def table(self) -> str:
        """A Markdown table of the checks (the README and the fidelity report print it)."""
        rows = ["| check | measured | expected | tolerance | unit | passed |",
                "|---|---|---|---|---|---|"]
        for c in self.checks:
            tol = "bound" if c.kind == "max" else f"{100 * c.tolerance:.0f}%"
            rows.append(f"| {c.name} | {c.measured:.4g} | {c.expected:.4g} | {tol} | {c.unit} "
                        f"| {'yes' if c.passed else 'NO'} |")
        return "\n".join(rows)


def _largest_held(name: str, holds, expected: float, tolerance: float, unit: str,
                  detail: str) -> Check:
    """The largest load for which ``holds(load)`` is true (:func:`rigs.largest_held`, a
    bisection around ``expected``), checked against ``expected``."""
    return Check(name, rigs.largest_held(holds, expected), expected, tolerance, unit,
                 detail=detail)


def pinch_checks(config: ShakeConfig) -> list[Check]:
    """``pinch_static`` and ``pinch_accel`` (module docstring), with ``config``'s physics."""
    settings, pad = config.scene, rigs.Pad.barrett_distal()
    accel, _ = shake_peak(config)
    return [_largest_held(
        f"{name} mu={mu:g} F={force:g}N",
        lambda m, mu=mu, force=force, a=a: rigs.pinch_slip(settings, mu, force, m, pad, a)
        < HELD_SLIP, 2.0 * mu * force / (rigs.GRAVITY + a), 0.10, "kg",
        f"heaviest box held (slip < {1000 * HELD_SLIP:g} mm) against 2 mu F / (g + a), "
        f"a = {a:.2f} m/s^2")
        for name, a in (("pinch_static", 0.0), ("pinch_accel", accel))
        for mu in PINCH_MU for force in PINCH_FORCES]


def twist_checks(config: ShakeConfig) -> list[Check]:
    """``twist`` (module docstring), with ``config``'s physics."""
    settings, pad = config.scene, rigs.Pad.barrett_distal()
    return [_largest_held(
        f"twist F={force:g}N",
        lambda tq, force=force: rigs.twist_rotation(settings, 0.6, force, tq, pad)
        < HELD_ROTATION, 2.0 * rigs.TORSIONAL_FRICTION * force, 0.20, "N m",
        f"largest torque turning the box under {HELD_ROTATION:g} deg against 2 mu_t F, "
        f"mu_t = {rigs.TORSIONAL_FRICTION:g} m")
        for force in PINCH_FORCES]


def hand_checks(config: ShakeConfig) -> list[Check]:
    """The Barrett's checks (``hand_creep``, ``hand_accel_lag``, ``hand_twist_lag``,
    ``fingertip_force``, ``closing_time``), with ``config``'s physics."""
    accel, speed = shake_peak(config)
    twist_accel, twist_speed = twist_peak(config)
    held = rigs.hand_hold(config.scene, accel=accel, speed=speed, twist_accel=twist_accel,
                          twist_speed=twist_speed)
    if not held["held"]:  # the box fell out of the hand: neither number means anything
        held["warnings"] = held["warnings"] or 1
    checks = [
        Check("hand_creep 0.5kg 10s", 1000 * held["creep_m"] if not held["warnings"]
              else float("nan"), 1.0, 0.0, "mm", kind="max",
              detail="displacement of a 0.5 kg box in the palm frame over 10 s of holding"),
        Check("hand_accel_lag", 1000 * held["lag_per_speed"] * speed if not held["warnings"]
              else float("nan"), 1000 * config.max_slip / 10, 0.0, "mm", kind="max",
              detail=f"lag of the held box behind the wrist at the shake's peak speed "
              f"{speed:.2f} m/s ({1000 * held['lag_per_speed']:.2f} mm per m/s); bound: a "
              "tenth of max_slip"),
        Check("hand_twist_lag", held["twist_lag_deg"] if not held["warnings"]
              else float("nan"), config.max_rotation / 10, 0.0, "deg", kind="max",
              detail=(f"rotation of the held box in the palm while the wrist twists at the "
                      f"twist's peak ({twist_accel:.0f} rad/s^2 up to {twist_speed:.1f} rad/s)"
                      if twist_speed > 0 else "the protocol has no twist (twist_cycles = 0): "
                      "the wrist does not turn") + "; bound: a tenth of max_rotation"),
    ]
    for finger in FINGERS:
        force = hand_measure.fingertip_force(finger, 0.6, options=config.scene)
        checks.append(Check(
            f"fingertip_force {finger}", force["force_n"] if not force["warnings"]
            else float("nan"), FINGERTIP_FORCE_N, 0.15, "N",
            detail="contact force of the distal link closing on a fixed block"))
    closing = hand_measure.free_closing(options=config.scene)
    measured = closing["closing_time"]
    checks.append(Check(
        "closing_time", float("nan") if measured is None or closing["warnings"] else measured,
        CLOSING_TIME_S, 0.20, "s", detail="free closing from open, every joint at its limit"))
    return checks


def validate(config: ShakeConfig | None = None) -> ValidationReport:
    """Run every check with ``config``'s physics (the defaults: the shake scene's)."""
    config = config or ShakeConfig()
    start = time.perf_counter()
    checks = pinch_checks(config) + twist_checks(config) + hand_checks(config)
    return ValidationReport(tuple(checks), config, time.perf_counter() - start)
