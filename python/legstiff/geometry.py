"""Small rotations the scenario layers share: URDF roll-pitch-yaw, Rodrigues, and a wall's default tilt axis."""
from __future__ import annotations

import math

import numpy as np


def rpy_matrix(r, p, y):
    """The rotation of URDF roll-pitch-yaw angles (rad): Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def rotate(v, axis, angle: float) -> np.ndarray:
    """v rotated by angle (rad) about axis (Rodrigues)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    v = np.asarray(v, float)
    return v * math.cos(angle) + np.cross(axis, v) * math.sin(angle) + axis * axis.dot(v) * (1 - math.cos(angle))


def tilt_axis(n, planar: bool) -> np.ndarray:
    """The axis a wall of normal n (3-D) is tilted about by default: z for a planar model, else perpendicular to n
    and to the vertical (to x when n is nearly vertical)."""
    n = np.asarray(n, float)
    if planar:
        return np.array([0.0, 0.0, 1.0])
    return np.cross(n, [0, 0, 1.0] if abs(n[2]) < 0.9 * np.linalg.norm(n) else [1.0, 0, 0])
