"""Triangles that draw the walls (ParaView's ``walls.pvd``, ``lubdem snapshot``).

Finite elements are drawn whole; infinite planes and cylinders are cut to a box around what
the run shows (``view_box``). In 2D, where walls are lines and circles in the x-y plane, each is
drawn as a strip of the box's depth in z.
"""

from __future__ import annotations

import numpy as np

from lubdem.walls import geometry as geo
from lubdem.walls.table import WallsAt

#: Segments around a disc, cylinder or cone.
SEGMENTS = 48


def view_box(x: np.ndarray, radius: np.ndarray, lo=None, hi=None) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (3,) [m]: the particles' extent padded by a quarter of it (at least 4 radii),
    widened to the domain's finite bounds ``lo``/``hi`` where given."""
    lo3, hi3 = np.zeros(3), np.zeros(3)
    if x.shape[0]:
        d = x.shape[1]
        lo3[:d], hi3[:d] = x.min(axis=0), x.max(axis=0)
        pad = max(0.25 * float(np.max(hi3 - lo3)), 4.0 * float(radius.max()))
        lo3, hi3 = lo3 - pad, hi3 + pad
    else:
        lo3, hi3 = -np.ones(3), np.ones(3)
    for a in range(3):
        if lo is not None and hi is not None and a < len(lo) and hi[a] > lo[a]:
            lo3[a], hi3[a] = min(lo3[a], lo[a]), max(hi3[a], hi[a])
    return lo3, hi3


def _frame(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing n to an orthonormal frame."""
    u = np.cross(n, (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0.0, 1.0, 0.0))
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _quad(c, u, v, a, b):
    pts = np.array([c - a * u - b * v, c + a * u - b * v, c + a * u + b * v, c - a * u + b * v])
    return pts, np.array([[0, 1, 2], [0, 2, 3]])


def _fan(c, u, v, r):
    phi = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
    pts = np.vstack([c, c + r * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)])
    k = np.arange(SEGMENTS)
    return pts, np.column_stack([np.zeros(SEGMENTS, int), 1 + k, 1 + (k + 1) % SEGMENTS])


def _band(p0, p1, r0, r1, axis):
    u, v = _frame(axis)
    phi = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
    ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    pts = np.vstack([p0 + r0 * ring, p1 + r1 * ring])
    k = np.arange(SEGMENTS)
    k1 = (k + 1) % SEGMENTS
    tris = np.vstack([np.column_stack([k, k1, SEGMENTS + k]),
                      np.column_stack([k1, SEGMENTS + k1, SEGMENTS + k])])
    return pts, tris


def _element(kind: int, g: np.ndarray, lo: np.ndarray, hi: np.ndarray, dim: int):
    p, n, d1 = g[geo.P0:geo.P0 + 3], g[geo.D0:geo.D0 + 3], g[geo.D1:geo.D1 + 3]
    s = g[geo.S0:]
    centre, size = 0.5 * (lo + hi), float(np.linalg.norm(hi - lo))
    if kind == geo.PLANE:
        c = centre - ((centre - p) @ n) * n
        if dim == 2:  # a line in x-y, as a strip across z
            u = np.array([-n[1], n[0], 0.0])
            return _quad(c, u, np.array([0.0, 0.0, 1.0]), 0.5 * size, 0.5 * (hi[2] - lo[2]))
        u, v = _frame(n)
        return _quad(c, u, v, 0.5 * size, 0.5 * size)
    if kind == geo.RECTANGLE:
        return _quad(p, d1, np.cross(n, d1), s[0], s[1])
    if kind == geo.DISC:
        return _fan(p, d1, np.cross(n, d1), s[0]) if s[1] == 0.0 else _band(p, p, s[1], s[0], n)
    if kind == geo.TRIANGLE:
        return np.array([g[geo.P0:geo.P0 + 3], g[geo.P1:geo.P1 + 3], g[geo.P2:geo.P2 + 3]]), \
            np.array([[0, 1, 2]])
    if kind == geo.REVOLUTION:
        if np.isfinite(s[4]):
            t0, t1 = s[4], s[5]
        else:  # an infinite cylinder: the stretch across the box (all of z in 2D)
            a = (centre - p) @ n
            t0, t1 = a - 0.5 * size, a + 0.5 * size
            if dim == 2:
                p = p.copy()
                p[2] = 0.0
                t0, t1 = lo[2] - p[2], hi[2] - p[2]
        return _band(p + (s[0] + t0 * s[2]) * n, p + (s[0] + t1 * s[2]) * n,
                     s[1] + t0 * s[3], s[1] + t1 * s[3], n)
    return np.zeros((0, 3)), np.zeros((0, 3), int)


def triangles(at: WallsAt, body: np.ndarray, lo: np.ndarray, hi: np.ndarray, dim: int):
    """(points (np, 3) [m], triangles (nt, 3) point indices, body (nt,) of each triangle) of
    the walls ``at`` (``Walls.at``; removed ones left out), the infinite ones cut to the box
    [lo, hi]."""
    pts, tris, owner = [np.zeros((0, 3))], [np.zeros((0, 3), np.int64)], [np.zeros(0, np.int64)]
    base = 0
    for e in range(at.kind.shape[0]):
        q, t = _element(int(at.kind[e]), at.geom[e], lo, hi, dim)
        pts.append(q)
        tris.append(t + base)
        owner.append(np.full(t.shape[0], body[e], np.int64))
        base += q.shape[0]
    return np.vstack(pts), np.vstack(tris).astype(np.int64), np.concatenate(owner)
