"""Open-loop trajectories of a shake trial: the palm's world pose and the finger commands per step.

Everything is computed up front as arrays, so a trial runs in ``mujoco.rollout`` without Python in
the loop. :func:`timeline` gives the phases' step ranges, :func:`palm_trajectory` the palm poses.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from graspsim.rotations import axis_rotation
from graspsim.sim.config import ShakeConfig

AXES = {"x": 0, "y": 1, "z": 2}


@dataclasses.dataclass(frozen=True)
class Timeline:
    """Step ranges [start, stop) of each phase; ``steps`` in all; ``dt`` seconds per step."""

    dt: float
    phases: dict[str, tuple[int, int]]

    @property
    def steps(self) -> int:
        """Steps of the whole trial."""
        return max(stop for _, stop in self.phases.values())

    def start(self, phase: str) -> int:
        """First step of ``phase``."""
        return self.phases[phase][0]

    def stop(self, phase: str) -> int:
        """Step after the last of ``phase``."""
        return self.phases[phase][1]


def timeline(config: ShakeConfig, dt: float) -> Timeline:
    """The phases of a trial in steps of ``dt`` s: approach, close, settle, lift, shake, hold."""
    lengths = [
        ("approach", config.approach_time),
        ("close", config.close_time),
        ("settle", config.settle_time),
        ("lift", config.lift_time),
        ("shake", len(config.shake_axes) * config.shake_cycles / config.shake_frequency),
        ("twist", config.twist_cycles / config.shake_frequency),
        ("hold", config.hold_time),
    ]
    phases, step = {}, 0
    for name, seconds in lengths:
        n = int(round(seconds / dt))
        phases[name] = (step, step + n)
        step += n
    return Timeline(dt, phases)


def segments(config: ShakeConfig, line: Timeline) -> list[tuple[str, int, int]]:
    """The trial after the lift as named step ranges [start, stop): ``shake_x``, ``shake_y``,
    ``shake_z`` (one per shake axis, in order), ``twist`` and ``hold`` (outcome reasons say in
    which of them an object was lost)."""
    s0, s1 = line.phases["shake"]
    per_axis = (s1 - s0) // max(len(config.shake_axes), 1)
    out = [(f"shake_{axis}", s0 + i * per_axis, s0 + (i + 1) * per_axis)
           for i, axis in enumerate(config.shake_axes)]
    if out:
        out[-1] = (out[-1][0], out[-1][1], s1)
    return out + [("twist", *line.phases["twist"]), ("hold", *line.phases["hold"])]


def smooth_ramp(n: int) -> np.ndarray:
    """(n,) 0 -> 1 with zero slope at both ends (half a cosine)."""
    if n <= 1:
        return np.ones(n)
    return (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n))) / 2.0


def envelope(n: int, edge: int) -> np.ndarray:
    """(n,) 1 in the middle, rising over the first ``edge`` steps and fading over the last."""
    env = np.ones(n)
    edge = min(edge, n // 2)
    if edge > 0:
        ramp = smooth_ramp(edge)
        env[:edge] = ramp
        env[n - edge:] = ramp[::-1]
    return env


def shake_signal(n: int, dt: float, frequency: float, phase: float) -> np.ndarray:
    """(n,) sin(2 pi f t + phase), enveloped over a quarter period at each end; unit amplitude."""
    t = np.arange(n) * dt
    edge = int(round(0.25 / frequency / dt))
    return np.sin(2.0 * np.pi * frequency * t + phase) * envelope(n, edge)


def palm_trajectory(grasp_pose: np.ndarray, config: ShakeConfig, line: Timeline,
                    shake_phases: np.ndarray | None = None) -> np.ndarray:
    """(T, 4, 4) the palm's commanded world pose at every step.

    grasp_pose : (4, 4) world metres, the palm at the grasp. shake_phases : (len(axes) + 1,) rad,
    the phase of each shake axis and of the twist (zeros if None).
    """
    n_seg = len(config.shake_axes) + 1
    phases = np.zeros(n_seg) if shake_phases is None else np.asarray(shake_phases, dtype=float)
    T = line.steps
    approach = grasp_pose[:3, 2]
    offset = np.zeros((T, 3))  # world translation of the palm from the grasp pose
    twist = np.zeros(T)  # rad about the approach axis
    a0, a1 = line.phases["approach"]
    offset[:a0] = -config.backoff * approach
    offset[a0:a1] = -config.backoff * approach * (1.0 - smooth_ramp(a1 - a0))[:, None]
    lift = np.array([0.0, 0.0, config.lift_height])
    l0, l1 = line.phases["lift"]
    offset[l0:l1] += lift * smooth_ramp(l1 - l0)[:, None]
    offset[l1:] += lift
    s0, s1 = line.phases["shake"]
    per_axis = (s1 - s0) // max(len(config.shake_axes), 1)
    for i, axis in enumerate(config.shake_axes):
        start = s0 + i * per_axis
        signal = shake_signal(per_axis, line.dt, config.shake_frequency, phases[i])
        offset[start:start + per_axis, AXES[axis]] += config.shake_amplitude * signal
    t0, t1 = line.phases["twist"]
    twist[t0:t1] = np.deg2rad(config.twist_amplitude) * shake_signal(
        t1 - t0, line.dt, config.shake_frequency, phases[-1])
    poses = np.repeat(np.asarray(grasp_pose, dtype=float)[None], T, axis=0)
    poses[:, :3, :3] = poses[:, :3, :3] @ axis_rotation(np.array([0.0, 0.0, 1.0]), twist)
    poses[:, :3, 3] += offset
    return poses


def perturbation(rng: np.random.Generator, config: ShakeConfig) -> dict:
    """One trial's random perturbation: palm offset (3,) m, palm rotation (3, 3), mass and
    friction factors, and the shake phases (rad)."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.deg2rad(config.angle_noise) * rng.normal()
    return {
        "offset": config.pose_noise * rng.normal(size=3),
        "rotation": axis_rotation(axis, angle),
        "angle_deg": float(np.rad2deg(abs(angle))),
        "mass_factor": float(1.0 + config.mass_noise * rng.uniform(-1.0, 1.0)),
        "friction_factor": float(1.0 + config.friction_noise * rng.uniform(-1.0, 1.0)),
        "shake_phases": rng.uniform(0.0, 2.0 * np.pi, size=len(config.shake_axes) + 1),
    }


def _commanded_peak(config: ShakeConfig, dt: float | None, n_phases: int, phase: str,
                    signal) -> tuple[float, float]:
    """(peak second, peak first derivative) of ``signal(palm poses) -> (n, k)`` over the steps
    of ``phase``, the largest over ``n_phases`` shake phases evenly spaced in [0, 2 pi)."""
    dt = dt or config.scene.timestep
    line = timeline(config, dt)
    s0, s1 = line.phases[phase]
    if s1 - s0 < 3:
        return 0.0, 0.0
    accel = speed = 0.0
    for shift in np.linspace(0.0, 2.0 * np.pi, n_phases, endpoint=False):
        phases = np.full(len(config.shake_axes) + 1, shift)
        values = signal(palm_trajectory(np.eye(4), config, line, phases)[s0 - 1:s1 + 1])
        rate = np.diff(values, axis=0) / dt
        speed = max(speed, float(np.linalg.norm(rate, axis=1).max()))
        accel = max(accel, float(np.linalg.norm(np.diff(rate, axis=0), axis=1).max() / dt))
    return accel, speed


def shake_peak(config: ShakeConfig, dt: float | None = None,
               n_phases: int = 24) -> tuple[float, float]:
    """(acceleration m/s^2, speed m/s): the largest the commanded palm position reaches while
    shaking, over ``n_phases`` shake phases evenly spaced in [0, 2 pi).

    The sinusoid's rise and fade (a half cosine over a quarter period) add curvature at the ends
    of each segment, so the peak acceleration is up to three times amplitude x (2 pi f)^2
    (24.4 against 7.9 m/s^2 with the defaults).
    """
    return _commanded_peak(config, dt, n_phases, "shake", lambda poses: poses[:, :3, 3])


def twist_peak(config: ShakeConfig, dt: float | None = None,
               n_phases: int = 24) -> tuple[float, float]:
    """(angular acceleration rad/s^2, angular speed rad/s): the largest the commanded twist about
    the approach axis reaches, over ``n_phases`` phases (255 and 7.7 with the defaults)."""
    return _commanded_peak(config, dt, n_phases, "twist", lambda poses: np.unwrap(
        np.arctan2(poses[:, 1, 0], poses[:, 0, 0]))[:, None])
