"""Wall elements: their row layout and the closest point of each to a sphere's centre.

Every wall is made of elements of a few kinds, each a row of ``NG`` numbers: up to three
points (P0, P1, P2), two directions (D0, D1) and scalars (S, from ``S0`` on). One kernel,
``wall_contact``, gives the contact of a particle centre with any element:

    (dist, nx, ny, nz)

dist [m] the distance from the centre to the element's surface along the unit normal n, which
points from the particle towards the wall (the contact point lies at x + dist n, the lever arm
is dist). One-sided elements (planes and infinite cylinders) give a signed distance (< 0 once the
centre has crossed the surface: the contact still pushes it back); two-sided ones (rectangles,
discs, finite cylinders, cones and mesh triangles) the distance to the nearest point. Kinds:

- ``PLANE``: P0 a point, D0 the unit normal into the particles' side.
- ``RECTANGLE``: P0 the centre, D0 the unit normal, D1 the unit in-plane axis of the first
  extent; S0, S1 the half extents along D1 and D0 x D1 [m].
- ``DISC``: P0 the centre, D0 the unit normal, D1 a unit in-plane axis; S0 the radius, S1
  the inner radius (0 for a full disc; an annulus, a plate with a round hole, otherwise) [m].
- ``REVOLUTION`` (cylinders and cones): P0 the axis point where the surface starts, D0 the unit
  axis; the surface is the generatrix swept about the axis, a segment in the (axial a, radial
  rho) half-plane from (S0, S1) along the unit direction (S2, S3) for t in [S4, S5]
  (-inf, inf for an infinite cylinder); S6 = +1 if the particles are inside, -1 outside. An
  infinite cylinder is one-sided (its particles cannot reach its other side); a finite one,
  or a cone, is a shell open at its ends, touched from either side (particles leave through
  the ends: one-sided, one that came round to the outside would be thrown back in).
- ``TRIANGLE`` (a mesh's): P0, P1, P2 the vertices, D0 the unit normal, D1, D2, D3 the unit
  in-plane normals pointing out of edges 0 (P0 to P1), 1 and 2; S0 its longest edge [m]; the
  mesh's topology in ``topo`` and the vertices' triangles in ``vstart``/``vtris``
  (``walls.mesh``). Two-sided; its contact yields to a neighbour's where they touch the
  sphere at the same edge or vertex (``mesh_contact``).
- ``REMOVED``: a wall taken out of the run (never in contact).

Points move with the wall (``motion``); directions rotate with it; scalars are fixed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# The finite kinds' and the triangles' contacts are called from ``wall_contact``, not inlined:
# inlined into every compiled contact loop, they made a fresh run's compile 2:44 min instead of
# 1:26 (examples/collision.toml, an empty kernel cache; 1:05 before walls had kinds).

PLANE, RECTANGLE, DISC, REVOLUTION, TRIANGLE, REMOVED = range(6)

#: Slots of an element row: three points, four directions, then the scalars.
P0, P1, P2, D0, D1, D2, D3, S0 = 0, 3, 6, 9, 12, 15, 18, 21
NSCALARS = 7
NG = S0 + NSCALARS
#: The row's point and direction slots (what a wall's motion moves and rotates).
POINT_SLOTS = (P0, P1, P2)
DIRECTION_SLOTS = (D0, D1, D2, D3)

#: Columns of a triangle's topology row (``walls.mesh``): the triangle across each edge (-1:
#: none), its index of that edge, the vertex (0-2) each edge's side test is taken from, and
#: the ids of its vertices.
T_NEIGHBOUR, T_EDGE, T_ORIGIN, T_VERTEX = 0, 3, 6, 9
TOPO = 12
#: Where a triangle's nearest point lies, in the order in which a region's contact is given to
#: the triangle that touches it there: over its face, on an edge, at a vertex.
FACE, EDGE, VERTEX = 0, 1, 2
#: An edge's parameter this close to an end is that end (its vertex), for both triangles.
SNAP = 1e-12
#: Distances to a shared edge or vertex that agree to this fraction (of the distance plus the
#: triangle's size) are the same contact.
MESH_TIE = 1e-12


@njit(cache=True, inline="always", error_model="numpy")
def _towards(dx, dy, dz, fx, fy, fz):
    """(|d|, d / |d|) for the vector d from the centre to the contact point; the fallback
    unit vector f where the centre lies on the point itself."""
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist == 0.0:
        return 0.0, fx, fy, fz
    inv = 1.0 / dist
    return dist, dx * inv, dy * inv, dz * inv


@njit(cache=True, error_model="numpy")
def _flat_contact(kind, g, e, px, py, pz):
    """``wall_contact`` of a rectangle or disc: over the face, the distance to its plane and
    the normal towards it; beyond the rim, the nearest rim point."""
    ex, ey, ez = px - g[e, P0], py - g[e, P0 + 1], pz - g[e, P0 + 2]
    nx, ny, nz = g[e, D0], g[e, D0 + 1], g[e, D0 + 2]
    ux, uy, uz = g[e, D1], g[e, D1 + 1], g[e, D1 + 2]
    vx, vy, vz = ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux
    s = ex * nx + ey * ny + ez * nz
    cu = ex * ux + ey * uy + ez * uz
    cv = ex * vx + ey * vy + ez * vz
    if kind == RECTANGLE:
        qu = min(max(cu, -g[e, S0]), g[e, S0])
        qv = min(max(cv, -g[e, S0 + 1]), g[e, S0 + 1])
        over = qu == cu and qv == cv
    else:
        rho = math.sqrt(cu * cu + cv * cv)
        q = min(max(rho, g[e, S0 + 1]), g[e, S0])
        over = q == rho
        if rho > 0.0:
            qu, qv = cu * (q / rho), cv * (q / rho)
        else:  # on an annulus' axis: every point of its inner rim is nearest; take one
            qu, qv = q, 0.0
    side = 1.0 if s >= 0.0 else -1.0  # the normal points from the particle's side
    if over:
        return abs(s), -side * nx, -side * ny, -side * nz
    # From the centre to the rim point q = P0 + qu u + qv v.
    return _towards(qu * ux + qv * vx - ex, qu * uy + qv * vy - ey, qu * uz + qv * vz - ez,
                    -side * nx, -side * ny, -side * nz)


@njit(cache=True, error_model="numpy")
def _revolution_contact(g, e, px, py, pz):
    """``wall_contact`` of a cylinder or cone, in the half-plane through the axis and the
    centre: signed across the generatrix, the nearest end circle beyond it."""
    ex, ey, ez = px - g[e, P0], py - g[e, P0 + 1], pz - g[e, P0 + 2]
    axx, axy, axz = g[e, D0], g[e, D0 + 1], g[e, D0 + 2]
    a = ex * axx + ey * axy + ez * axz
    rx, ry, rz = ex - a * axx, ey - a * axy, ez - a * axz
    rho = math.sqrt(rx * rx + ry * ry + rz * rz)
    if rho > 0.0:
        erx, ery, erz = rx / rho, ry / rho, rz / rho
    else:  # on the axis: any radial direction (the distance is the same for all)
        erx, ery, erz = (axz, 0.0, -axx) if abs(axy) < 0.9 else (0.0, axz, -axy)
        nrm = math.sqrt(erx * erx + ery * ery + erz * erz)
        erx, ery, erz = erx / nrm, ery / nrm, erz / nrm
    da, dr = g[e, S0 + 2], g[e, S0 + 3]
    qa, qr = a - g[e, S0], rho - g[e, S0 + 1]
    t = qa * da + qr * dr
    side = g[e, S0 + 6]
    # Outward (away from the axis) normal of the generatrix in the half-plane: (-dr, da).
    ma, mr = -dr, da
    if g[e, S0 + 4] <= t <= g[e, S0 + 5]:
        sigma = qa * ma + qr * mr  # > 0 outside the surface
        if g[e, S0 + 4] != -np.inf and sigma != 0.0:  # a finite shell: from either side
            side = 1.0 if sigma < 0.0 else -1.0
        na, nr = side * ma, side * mr
        return (-side * sigma, na * axx + nr * erx, na * axy + nr * ery,
                na * axz + nr * erz)
    tc = g[e, S0 + 4] if t < g[e, S0 + 4] else g[e, S0 + 5]
    wa, wr = tc * da - qa, tc * dr - qr  # from the centre to the end circle
    return _towards(wa * axx + wr * erx, wa * axy + wr * ery, wa * axz + wr * erz,
                    side * (ma * axx + mr * erx), side * (ma * axy + mr * ery),
                    side * (ma * axz + mr * erz))


@njit(cache=True, inline="always", error_model="numpy")
def _edge_point(g, e, k, px, py, pz):
    """(t, qx, qy, qz): the point of edge k (vertex k to k + 1) of triangle e nearest to p,
    its parameter snapped to the ends within ``SNAP``."""
    a, b = P0 + 3 * k, P0 + 3 * ((k + 1) % 3)
    ex, ey, ez = g[e, b] - g[e, a], g[e, b + 1] - g[e, a + 1], g[e, b + 2] - g[e, a + 2]
    t = ((px - g[e, a]) * ex + (py - g[e, a + 1]) * ey + (pz - g[e, a + 2]) * ez) / (
        ex * ex + ey * ey + ez * ez)
    if t <= SNAP:
        return 0.0, g[e, a], g[e, a + 1], g[e, a + 2]
    if t >= 1.0 - SNAP:
        return 1.0, g[e, b], g[e, b + 1], g[e, b + 2]
    return t, g[e, a] + t * ex, g[e, a + 1] + t * ey, g[e, a + 2] + t * ez


@njit(cache=True, inline="always", error_model="numpy")
def triangle_closest(g, topo, e, px, py, pz):
    """(dist, nx, ny, nz, feature, index) of triangle e alone: the nearest point's distance,
    the normal towards it, and where it lies: ``FACE`` (index 0), ``EDGE`` (index k, from
    vertex k to k + 1) or ``VERTEX`` (index k). Over the face strictly inside every edge's
    side test; otherwise on the nearest edge beyond which the centre lies."""
    nx, ny, nz = g[e, D0], g[e, D0 + 1], g[e, D0 + 2]
    s = (px - g[e, P0]) * nx + (py - g[e, P0 + 1]) * ny + (pz - g[e, P0 + 2]) * nz
    side = 1.0 if s >= 0.0 else -1.0
    fx, fy, fz = -side * nx, -side * ny, -side * nz
    best = np.inf
    feature, index = FACE, 0
    qx = qy = qz = 0.0
    for k in range(3):
        m = D1 + 3 * k  # (its in-plane normal: D1, D2, D3)
        o = P0 + 3 * topo[e, T_ORIGIN + k]
        sigma = (g[e, m] * (px - g[e, o]) + g[e, m + 1] * (py - g[e, o + 1])
                 + g[e, m + 2] * (pz - g[e, o + 2]))
        if sigma >= 0.0:  # beyond edge k: the nearest point is on one such edge
            t, cx, cy, cz = _edge_point(g, e, k, px, py, pz)
            d2 = (cx - px) ** 2 + (cy - py) ** 2 + (cz - pz) ** 2
            if d2 < best:
                best, qx, qy, qz = d2, cx, cy, cz
                if t == 0.0:
                    feature, index = VERTEX, k
                elif t == 1.0:
                    feature, index = VERTEX, (k + 1) % 3
                else:
                    feature, index = EDGE, k
    if best == np.inf:
        return abs(s), fx, fy, fz, FACE, 0
    dist, nx, ny, nz = _towards(qx - px, qy - py, qz - pz, fx, fy, fz)
    return dist, nx, ny, nz, feature, index


@njit(cache=True, inline="always", error_model="numpy")
def _yields(g, topo, e, other, dist, rank, px, py, pz):
    """Whether triangle e's contact (distance dist, feature rank: FACE < EDGE < VERTEX)
    yields to the same contact seen from triangle ``other``, which shares its edge or vertex:
    ``other`` is nearer, or as near with a lower rank, or the same rank and a lower index."""
    d2, _, _, _, f2, _ = triangle_closest(g, topo, other, px, py, pz)
    eps = MESH_TIE * (abs(dist) + g[e, S0])
    if d2 < dist - eps:
        return True
    return abs(d2 - dist) <= eps and (f2 < rank or (f2 == rank and other < e))


@njit(cache=True, error_model="numpy")
def mesh_contact(g, topo, vstart, vtris, e, px, py, pz, reach):
    """``wall_contact`` of triangle e of a mesh: its nearest point, unless that lies on an edge
    or a vertex that a neighbouring triangle touches as near (then that one's contact is the
    region's: one contact per region, ``mesh`` module doc); dist = inf where it yields. A
    nearest point at ``reach`` [m] or farther is returned as it is (out of reach, it needs no
    owner: this saves the neighbours' tests for most listed triangles)."""
    dist, nx, ny, nz, feature, index = triangle_closest(g, topo, e, px, py, pz)
    if dist >= reach:
        return dist, nx, ny, nz
    if feature == EDGE:
        other = topo[e, T_NEIGHBOUR + index]
        if other >= 0 and _yields(g, topo, e, other, dist, EDGE, px, py, pz):
            return np.inf, nx, ny, nz
    elif feature == VERTEX:
        v = topo[e, T_VERTEX + index]
        for k in range(vstart[v], vstart[v + 1]):
            other = vtris[k]
            if other != e and _yields(g, topo, e, other, dist, VERTEX, px, py, pz):
                return np.inf, nx, ny, nz
    return dist, nx, ny, nz


@njit(cache=True, inline="always", error_model="numpy")
def wall_contact(kind, g, topo, vstart, vtris, e, px, py, pz, reach=np.inf):
    """(dist [m], nx, ny, nz) of element e (kind ``kind``, row ``g[e]``; a mesh's topology
    in topo, vstart, vtris) for the particle centre (px, py, pz) (z = 0 in 2D): module doc.
    dist = inf: no contact (removed, or a triangle that yields to its neighbour). Distances
    of ``reach`` [m] or more may be returned for triangles that would yield (no contact at
    that distance matters)."""
    if kind == PLANE:
        nx, ny, nz = g[e, D0], g[e, D0 + 1], g[e, D0 + 2]
        dist = (px - g[e, P0]) * nx + (py - g[e, P0 + 1]) * ny + (pz - g[e, P0 + 2]) * nz
        return dist, -nx, -ny, -nz
    if kind == RECTANGLE or kind == DISC:
        return _flat_contact(kind, g, e, px, py, pz)
    if kind == REVOLUTION:
        return _revolution_contact(g, e, px, py, pz)
    if kind == TRIANGLE:
        return mesh_contact(g, topo, vstart, vtris, e, px, py, pz, reach)
    return np.inf, 1.0, 0.0, 0.0


@njit(cache=True, inline="always", error_model="numpy")
def listing_distance(kind, g, topo, vstart, vtris, e, px, py, pz):
    """The distance [m] by which element e is listed as a candidate: ``wall_contact``'s, but a
    triangle's own even where it yields (it may take the region's contact before the next
    rebuild)."""
    if kind == TRIANGLE:
        return triangle_closest(g, topo, e, px, py, pz)[0]
    return wall_contact(kind, g, topo, vstart, vtris, e, px, py, pz)[0]


@njit(cache=True, inline="always", error_model="numpy")
def wall_point_velocity(body, velocity, omega, center, qx, qy, qz):
    """Velocity [m/s] of wall body ``body`` at the point q: v + omega x (q - c)."""
    rx, ry, rz = qx - center[body, 0], qy - center[body, 1], qz - center[body, 2]
    wx, wy, wz = omega[body, 0], omega[body, 1], omega[body, 2]
    return (velocity[body, 0] + wy * rz - wz * ry, velocity[body, 1] + wz * rx - wx * rz,
            velocity[body, 2] + wx * ry - wy * rx)


@njit(cache=True, error_model="numpy")
def all_contacts(x, kind, geom, topo, vstart, vtris, listing):
    """(dist (n, ne) [m], normal (n, ne, 3)): ``wall_contact`` (or with ``listing`` the
    ``listing_distance``) of every particle centre (n, dim) with every element, for analysis
    and tests outside the step."""
    n, dim = x.shape
    zc = min(2, dim - 1)
    zf = 1.0 if dim == 3 else 0.0
    ne = kind.shape[0]
    dist = np.empty((n, ne))
    normal = np.empty((n, ne, 3))
    for i in range(n):
        for e in range(ne):
            px, py, pz = x[i, 0], x[i, 1], x[i, zc] * zf
            d, nx, ny, nz = wall_contact(kind[e], geom, topo, vstart, vtris, e, px, py, pz)
            if listing:
                d = listing_distance(kind[e], geom, topo, vstart, vtris, e, px, py, pz)
            dist[i, e] = d
            normal[i, e, 0], normal[i, e, 1], normal[i, e, 2] = nx, ny, nz
    return dist, normal


@njit(cache=True, error_model="numpy")
def element_boxes(kind, geom):
    """(lo (ne, 3), hi (ne, 3), bounded (ne,)): each element's bounding box [m]; unbounded
    for infinite planes and cylinders, empty for removed elements."""
    ne = kind.shape[0]
    lo = np.zeros((ne, 3))
    hi = np.zeros((ne, 3))
    bounded = np.ones(ne, np.bool_)
    for e in range(ne):
        k = kind[e]
        g = geom[e]
        if k == PLANE or (k == REVOLUTION and g[S0 + 4] == -np.inf):
            bounded[e] = False
            continue
        for a in range(3):
            if k == TRIANGLE:
                lo[e, a] = min(g[P0 + a], g[P1 + a], g[P2 + a])
                hi[e, a] = max(g[P0 + a], g[P1 + a], g[P2 + a])
            elif k == RECTANGLE:
                va = g[D0 + (a + 1) % 3] * g[D1 + (a + 2) % 3] - g[D0 + (a + 2) % 3] * g[
                    D1 + (a + 1) % 3]
                half = abs(g[D1 + a]) * g[S0] + abs(va) * g[S0 + 1]
                lo[e, a], hi[e, a] = g[P0 + a] - half, g[P0 + a] + half
            elif k == DISC:
                half = g[S0] * np.sqrt(max(0.0, 1.0 - g[D0 + a] ** 2))
                lo[e, a], hi[e, a] = g[P0 + a] - half, g[P0 + a] + half
            elif k == REVOLUTION:  # the box of its two end circles
                lo[e, a], hi[e, a] = np.inf, -np.inf
                for t in (g[S0 + 4], g[S0 + 5]):
                    c = g[P0 + a] + (g[S0] + t * g[S0 + 2]) * g[D0 + a]
                    half = (g[S0 + 1] + t * g[S0 + 3]) * np.sqrt(max(0.0, 1.0 - g[D0 + a] ** 2))
                    lo[e, a], hi[e, a] = min(lo[e, a], c - half), max(hi[e, a], c + half)
            else:  # removed: a box no particle reaches
                lo[e, a], hi[e, a] = np.inf, -np.inf
    return lo, hi, bounded
