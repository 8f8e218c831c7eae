"""Prescribed rigid motion of wall bodies: constant velocity and angular velocity.

A body with velocity v [m/s], angular velocity omega [rad/s] about the centre c0 [m] (at t = 0)
is at time t translated by v t and rotated by R(t) = exp(t [omega]x) about c(t) = c0 + v t:
a point p0 of its geometry at t = 0 is at c(t) + R(t) (p0 - c0). Poses are computed from t,
never accumulated, so they are exact and a restarted run sees the same walls.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from lubdem.walls.geometry import DIRECTION_SLOTS, POINT_SLOTS


def rotation(omega: np.ndarray, t: float) -> np.ndarray:
    """(3, 3) R = exp(t [omega]x) (Rodrigues' formula)."""
    w = np.asarray(omega, float)
    speed = float(np.linalg.norm(w))
    if speed == 0.0 or t == 0.0:
        return np.eye(3)
    k = w / speed
    theta = speed * t
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(theta) * kx + (1.0 - np.cos(theta)) * (kx @ kx)


@njit(cache=True)
def place_elements(ref, body, moving, rot, center0, center, out):
    """Element rows ``out`` (ne, NG) at the poses (rot (nb, 3, 3), centre ``center``) of their
    bodies (``body`` (ne,)), from the rows ``ref`` at t = 0 and the bodies' centres then;
    rows of bodies that do not move (``moving`` False) are left as they are."""
    for e in range(ref.shape[0]):
        b = body[e]
        if not moving[b]:
            continue
        for s in POINT_SLOTS:
            for a in range(3):
                acc = center[b, a]
                for c in range(3):
                    acc += rot[b, a, c] * (ref[e, s + c] - center0[b, c])
                out[e, s + a] = acc
        for s in DIRECTION_SLOTS:
            for a in range(3):
                acc = 0.0
                for c in range(3):
                    acc += rot[b, a, c] * ref[e, s + c]
                out[e, s + a] = acc
