"""Prescribed rigid motion of wall bodies: constant velocity and angular velocity, or a time
series of them.

A body with velocity v [m/s], angular velocity omega [rad/s] about the centre c0 [m] (at t = 0)
is at time t translated by v t and rotated by R(t) = exp(t [omega]x) about c(t) = c0 + v t:
a point p0 of its geometry at t = 0 is at c(t) + R(t) (p0 - c0). Poses are computed from t,
never accumulated, so they are exact and a restarted run sees the same walls.

A time series gives v and omega at times t_0 < t_1 < ... [s]: linear between them, held at the
first value before t_0 and at the last after the last time. The body is then translated by
the integral of v from 0 to t and rotated by R = exp([theta]x), theta the integral of omega:
exact for a rotation about one axis, which is why a series keeps omega on one axis (its
rate may vary and change sign).
"""

from __future__ import annotations

from typing import NamedTuple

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


class MotionSeries(NamedTuple):
    """A time series of a body's motion (module doc; ``motion_series`` checks one)."""

    times: np.ndarray  # (m,) increasing [s]
    velocity: np.ndarray  # (m, 3) [m/s]
    omega: np.ndarray  # (m, 3) [rad/s], all along one axis


def motion_series(times, velocity=None, angular_velocity=None, *, name: str = "") -> MotionSeries:
    """A checked ``MotionSeries``: ``times`` [s] increasing, and for each of them a velocity
    [m/s] (2 or 3 components) and an angular velocity [rad/s] (3), each list optional (zero);
    the angular velocities all along one axis. A ValueError names the wall otherwise."""
    t = np.asarray(times, float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"wall '{name}': motion.times must be increasing finite times [s]")
    rows = []
    for key, value in (("velocity", velocity), ("angular_velocity", angular_velocity)):
        out = np.zeros((t.size, 3))
        if value is not None:
            v = np.asarray(value, float)
            if v.ndim != 2 or v.shape[0] != t.size or v.shape[1] not in (2, 3) or not np.all(
                    np.isfinite(v)):
                raise ValueError(f"wall '{name}': motion.{key} must give one finite vector "
                                 f"for each of the {t.size} motion.times")
            out[:, : v.shape[1]] = v
        rows.append(out)
    w = rows[1]
    norm = np.linalg.norm(w, axis=1)
    if norm.max() > 0.0:
        axis = w[np.argmax(norm)] / norm.max()
        if np.any(np.linalg.norm(np.cross(w, axis), axis=1) > 1e-12 * norm.max()):
            raise ValueError(f"wall '{name}': motion.angular_velocity must keep one axis "
                             "(its rate may change)")
    return MotionSeries(t, rows[0], w)


def series_value(times: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """(3,) the value at t [s] of the series ``values`` (m, 3) given at ``times`` (m,):
    linear between the times, held beyond them."""
    return np.array([np.interp(t, times, values[:, a]) for a in range(values.shape[1])])


def _antiderivative(times: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """(3,) the integral of ``series_value`` from times[0] to t (negative before it)."""
    if t <= times[0]:
        return values[0] * (t - times[0])
    k = int(np.searchsorted(times, t, side="right")) - 1  # times[k] <= t
    area = (0.5 * np.diff(times)[:k, None] * (values[1:k + 1] + values[:k])).sum(axis=0)
    if k == times.shape[0] - 1:
        return area + values[-1] * (t - times[-1])
    s = t - times[k]
    slope = (values[k + 1] - values[k]) / (times[k + 1] - times[k])
    return area + values[k] * s + 0.5 * slope * s * s


def series_integral(times: np.ndarray, values: np.ndarray, t: float) -> np.ndarray:
    """(3,) the integral of ``series_value`` from 0 to t [s]: exact (piecewise quadratic)."""
    return _antiderivative(times, values, t) - _antiderivative(times, values, 0.0)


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
