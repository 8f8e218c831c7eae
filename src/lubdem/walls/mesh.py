"""Triangle meshes as walls: loading (STL through numpy-stl, or vertices and faces), and the
topology that gives a sphere one contact per touching region (``geometry.mesh_contact``).

A mesh's triangles become elements of kind ``TRIANGLE``. Besides its row (vertices, unit
normal, the outward in-plane normal of each edge, its size), each triangle has a topology row
(``TOPO`` columns): the triangle across each edge (-1 on the mesh's boundary, or where more
than two triangles share an edge), that triangle's own index of the shared edge, the vertex each
edge's side test is taken from, and its vertices' ids; and each vertex lists its triangles
(``vertex_start``/``vertex_triangles``, compressed rows).

Where two triangles meet flat (normals parallel to ``FLAT_TOLERANCE``) the second one's
in-plane normal of the shared edge is stored as the exact negative of the first one's, and
both take the side test from the same vertex, so that every centre lies beyond the edge for
exactly one of them: a sphere sliding across it passes from one face to the other without
a step in which both or neither touch it.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from lubdem.walls import geometry as geo

#: |n_1 x n_2| below this: two triangles meet flat.
FLAT_TOLERANCE = 1e-9


class Mesh(NamedTuple):
    vertices: np.ndarray  # (nv, 3) [m]
    faces: np.ndarray  # (nt, 3) vertex indices


def read_stl(path: str | Path, *, scale: float = 1.0, offset=(0.0, 0.0, 0.0)) -> Mesh:
    """The triangles of an ASCII or binary STL file (numpy-stl), their shared corners merged
    into vertices, scaled by ``scale`` then shifted by ``offset`` [m]."""
    from stl import mesh as stl_mesh

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"mesh file {path} not found")
    try:
        tris = np.asarray(stl_mesh.Mesh.from_file(str(path)).vectors, float)
    except Exception as exc:  # (numpy-stl raises several kinds on a bad file)
        raise ValueError(f"mesh file {path} is not a readable STL file: {exc}") from None
    if tris.shape[0] == 0:
        raise ValueError(f"mesh file {path} holds no triangles")
    vertices, inverse = np.unique(tris.reshape(-1, 3), axis=0, return_inverse=True)
    return transformed(Mesh(vertices, inverse.reshape(-1, 3)), scale, offset)


def transformed(mesh: Mesh, scale: float, offset) -> Mesh:
    off = np.zeros(3)
    off[: len(offset)] = offset
    return Mesh(np.asarray(mesh.vertices, float) * scale + off, np.asarray(mesh.faces, np.int64))


def check(mesh: Mesh, name: str) -> None:
    v, f = mesh
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
        raise ValueError(f"wall '{name}': vertices must be finite (x, y, z) triples")
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] == 0:
        raise ValueError(f"wall '{name}': faces must be one or more vertex-index triples")
    if f.min() < 0 or f.max() >= v.shape[0]:
        raise ValueError(f"wall '{name}': a face names a vertex that does not exist "
                         f"(indices 0-{v.shape[0] - 1})")
    area = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]),
                                axis=1)
    bad = np.flatnonzero(area <= 1e-12 * np.max(np.ptp(v, axis=0)) ** 2)
    if bad.size:
        raise ValueError(f"wall '{name}': triangle {int(bad[0])} has no area (degenerate)")


def elements(mesh: Mesh):
    """(rows (nt, NG), topology (nt, TOPO), vertex_start (nv + 1,), vertex_triangles) of a
    mesh's triangles, indices local to the mesh (module doc)."""
    v, f = mesh
    nt = f.shape[0]
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    rows = np.zeros((nt, geo.NG))
    rows[:, geo.P0:geo.P0 + 3], rows[:, geo.P1:geo.P1 + 3], rows[:, geo.P2:geo.P2 + 3] = a, b, c
    rows[:, geo.D0:geo.D0 + 3] = normal
    corners = (a, b, c)
    longest = np.zeros(nt)
    for k in range(3):
        edge = corners[(k + 1) % 3] - corners[k]
        m = np.cross(edge, normal)
        rows[:, geo.D1 + 3 * k:geo.D1 + 3 * k + 3] = m / np.linalg.norm(m, axis=1)[:, None]
        longest = np.maximum(longest, np.linalg.norm(edge, axis=1))
    rows[:, geo.S0] = longest
    topo = np.full((nt, geo.TOPO), -1, np.int32)
    topo[:, geo.T_ORIGIN:geo.T_ORIGIN + 3] = np.arange(3)  # edge k's test from its start
    topo[:, geo.T_VERTEX:geo.T_VERTEX + 3] = f
    # Edges by their sorted vertex pair: the triangles on each.
    ev = np.stack([f, np.roll(f, -1, axis=1)], axis=2).reshape(-1, 2)  # edge k: v_k -> v_k+1
    key = np.sort(ev, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    sk = key[order]
    start = np.flatnonzero(np.r_[True, np.any(sk[1:] != sk[:-1], axis=1)])
    counts = np.diff(np.r_[start, sk.shape[0]])
    for s in start[counts == 2]:
        e1, e2 = sorted((order[s], order[s + 1]))  # (triangle * 3 + edge), lower first
        t1, k1, t2, k2 = e1 // 3, e1 % 3, e2 // 3, e2 % 3
        topo[t1, k1], topo[t1, geo.T_EDGE + k1] = t2, k2
        topo[t2, k2], topo[t2, geo.T_EDGE + k2] = t1, k1
        if np.linalg.norm(np.cross(normal[t1], normal[t2])) <= FLAT_TOLERANCE:
            m1 = geo.D1 + 3 * k1
            m2 = geo.D1 + 3 * k2
            # (the edges run opposite ways round a consistently oriented pair, the same way
            # where the orientation flips: either way the in-plane normals are opposite)
            rows[t2, m2:m2 + 3] = -rows[t1, m1:m1 + 3]
            origin = f[t1, k1]  # both test from the first triangle's start vertex
            topo[t2, geo.T_ORIGIN + k2] = int(np.flatnonzero(f[t2] == origin)[0])
    nv = v.shape[0]
    incident = np.bincount(f.ravel(), minlength=nv)
    vstart = np.r_[0, np.cumsum(incident)].astype(np.int64)
    vtris = (np.argsort(f.ravel(), kind="stable") // 3).astype(np.int32)
    return rows, topo, vstart, vtris
