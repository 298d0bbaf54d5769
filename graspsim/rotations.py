"""Rotations and poses: quaternions (w, x, y, z), 3x3 matrices, 4x4 poses, Euler angles.

One home for graspsim's rotation maths (numpy; MuJoCo's own routines only where named ``mj_``).
Two quaternion <-> matrix pairs are kept on purpose, because datasets are bit-exact and a shake
trial's chaos amplifies a last-bit difference:

- :func:`quat_to_mat` / :func:`mat_to_quat` (numpy): a grasp's palm orientation
  (:class:`graspsim.sim.Grasp`), the object's pose in the shake scene, the reports;
- :func:`mj_quat_to_mat` / :func:`mj_mat_to_quat` (``mju_quat2Mat`` / ``mju_mat2Quat``): what
  MuJoCo itself computes from ``model.body_quat`` and friends, for the wrist mount
  (:func:`pose_matrix`, :class:`graspsim.assets.mounted.MountedHand`) and the kinematic chain
  (:mod:`graspsim.assets.kinematics`).

Their results agree to about 1e-16, not bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

#: The quaternion (w, x, y, z) of no rotation.
IDENTITY_QUAT = (1.0, 0.0, 0.0, 0.0)


def quat_to_mat(q) -> np.ndarray:
    """(3, 3) rotation of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def mat_to_quat(mat) -> np.ndarray:
    """Unit quaternion (w, x, y, z), w >= 0, of a (3, 3) rotation."""
    m = np.asarray(mat, dtype=float)
    tr = np.trace(m)
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def mj_quat_to_mat(quat) -> np.ndarray:
    """(3, 3) rotation of a unit quaternion (w, x, y, z), by MuJoCo (``mju_quat2Mat``)."""
    import mujoco

    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return mat.reshape(3, 3)


def mj_mat_to_quat(mat) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a (3, 3) rotation, by MuJoCo (``mju_mat2Quat``)."""
    import mujoco

    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(mat, dtype=float).ravel())
    return quat


def pose_matrix(position, quat) -> np.ndarray:
    """4x4 pose from a position (3,) metres and a unit quaternion (4,) w, x, y, z (rotation by
    :func:`mj_quat_to_mat`, as MuJoCo poses a body)."""
    pose = np.eye(4)
    pose[:3, :3] = mj_quat_to_mat(quat)
    pose[:3, 3] = position
    return pose


def euler_xyz_to_mat(angles) -> np.ndarray:
    """Rotation Rx(a) Ry(b) Rz(c) (intrinsic X-Y'-Z'') for angles (..., 3) rad: (..., 3, 3)."""
    a, b, c = np.moveaxis(np.asarray(angles, dtype=float), -1, 0)
    sa, ca, sb, cb, sc, cc = np.sin(a), np.cos(a), np.sin(b), np.cos(b), np.sin(c), np.cos(c)
    return np.stack([
        np.stack([cb * cc, -cb * sc, sb], -1),
        np.stack([ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb], -1),
        np.stack([sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb], -1),
    ], -2)


def mat_to_euler_xyz(mat) -> np.ndarray:
    """Inverse of :func:`euler_xyz_to_mat`: (..., 3, 3) -> (..., 3) rad, pitch in [-pi/2, pi/2]."""
    mat = np.asarray(mat, dtype=float)
    a = np.arctan2(-mat[..., 1, 2], mat[..., 2, 2])
    b = np.arcsin(np.clip(mat[..., 0, 2], -1.0, 1.0))
    c = np.arctan2(-mat[..., 0, 1], mat[..., 0, 0])
    return np.stack([a, b, c], -1)


def axis_rotation(axis, angle) -> np.ndarray:
    """(..., 3, 3) rotations by ``angle`` (..., rad) about ``axis`` (3,), normalised here
    (Rodrigues: I + sin(angle) K + (1 - cos(angle)) K^2)."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    angle = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def rotation_between(a, b) -> np.ndarray:
    """(3, 3) the smallest rotation taking the direction of ``a`` (3,) to that of ``b`` (3,);
    opposite directions turn half way about an axis perpendicular to ``a``."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    v, c = np.cross(a, b), float(np.dot(a, b))
    if c < -1.0 + 1e-12:  # opposite: turn half way about any perpendicular axis
        axis = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(a, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def quat_angle_deg(q0, q1) -> np.ndarray:
    """Angle (deg) of the rotation between unit quaternions (..., 4) (either sign)."""
    dot = np.clip(np.abs(np.sum(np.asarray(q0) * np.asarray(q1), axis=-1)), 0.0, 1.0)
    return np.rad2deg(2.0 * np.arccos(dot))
