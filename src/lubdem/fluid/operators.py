"""Finite-volume operators on the staggered (MAC) grid: pure functions of arrays.

Face arrays follow ``Grid.face_shape(d)``. Stencils that reach across the box boundary read
*ghost* values from arrays padded by one layer on every side (``pad_face``), filled from the
boundary conditions: periodic images, a mirrored value ``2 U - u`` for a prescribed
tangential velocity U on the face (NoSlip, Inflow), and a copy ``u`` for a zero normal gradient
(FreeSlip, Outflow). Every stencil is second-order central; the advective one blends in
first-order upwinding.
"""

from __future__ import annotations

import numpy as np

from lubdem.fluid.boundary import Outflow, Periodic, tangential_velocity


def _at(ndim: int, axis: int, index) -> tuple:
    """Index tuple selecting ``index`` (int or slice) along ``axis``, everything elsewhere."""
    sl = [slice(None)] * ndim
    sl[axis] = index
    return tuple(sl)


def _shifted(padded: np.ndarray, axis: int, shift: int) -> np.ndarray:
    """View of the padded array's interior moved by ``shift`` (-1, 0, +1) along ``axis``."""
    sl = [slice(1, -1)] * padded.ndim
    sl[axis] = slice(1 + shift, padded.shape[axis] - 1 + shift)
    return padded[tuple(sl)]


def pad_face(u: np.ndarray, d: int, faces, *, velocity: bool) -> np.ndarray:
    """Face array of component d with one ghost layer per side on every axis.

    velocity=True applies the velocity conditions above; velocity=False fills a face scalar
    (porosity) by periodic images or copies. Ghosts along d itself are used only on periodic
    axes (the face index wraps: face n == face 0, so ghost -1 is face n-1 and ghost n+1 is face
    1); elsewhere the boundary faces are set by their condition, not by a stencil.
    """
    ndim = u.ndim
    p = np.zeros(tuple(n + 2 for n in u.shape))  # (np.pad: 36 us against 2 us at 81 x 16)
    p[(slice(1, -1),) * ndim] = u
    for k in range(ndim):
        lo_bc, hi_bc = faces[k]
        ghost_lo, ghost_hi = _at(ndim, k, 0), _at(ndim, k, -1)
        first, last = _at(ndim, k, 1), _at(ndim, k, -2)
        if isinstance(lo_bc, Periodic):
            if k == d:
                p[ghost_lo] = p[_at(ndim, k, -3)]
                p[ghost_hi] = p[_at(ndim, k, 2)]
            else:
                p[ghost_lo] = p[last]
                p[ghost_hi] = p[first]
            continue
        for ghost, inner, bc in ((ghost_lo, first, lo_bc), (ghost_hi, last, hi_bc)):
            wall = tangential_velocity(bc, ndim) if (velocity and k != d) else None
            p[ghost] = p[inner] if wall is None else 2.0 * wall[d] - p[inner]
    return p


def cell_to_face(c: np.ndarray, d: int, periodic: bool) -> np.ndarray:
    """Arithmetic mean of a cell field onto the faces normal to axis d; a boundary face of a
    non-periodic axis takes its one adjacent cell's value."""
    n = c.shape[d]
    first, last = c[_at(c.ndim, d, slice(0, 1))], c[_at(c.ndim, d, slice(n - 1, n))]
    ext = np.concatenate([last, c, first] if periodic else [first, c, last], axis=d)
    return 0.5 * (ext[_at(c.ndim, d, slice(0, n + 1))] + ext[_at(c.ndim, d, slice(1, n + 2))])


def face_to_cell(u: np.ndarray, d: int) -> np.ndarray:
    """Mean of the two faces normal to axis d of each cell."""
    n = u.shape[d] - 1
    return 0.5 * (u[_at(u.ndim, d, slice(0, n))] + u[_at(u.ndim, d, slice(1, n + 1))])


def divergence(flux, spacing) -> np.ndarray:
    """sum_d (q_d[i+1] - q_d[i]) / h_d at cell centres, for face fluxes q_d [m/s] -> [1/s]."""
    return sum(np.diff(q, axis=d) / spacing[d] for d, q in enumerate(flux))


def laplacian(padded: np.ndarray, spacing) -> np.ndarray:
    """sum_k (w[+1] - 2 w + w[-1]) / h_k^2 at every face of a padded face array."""
    centre = _shifted(padded, 0, 0)
    out = np.zeros_like(centre)
    for k, h in enumerate(spacing):
        out += (_shifted(padded, k, 1) - 2.0 * centre + _shifted(padded, k, -1)) / (h * h)
    return out


def advected_velocity(padded_components, d: int, k: int) -> np.ndarray:
    """Velocity component k at the faces normal to d: mean of the four nearest k-faces."""
    pk = padded_components[k]
    if k == d:
        return _shifted(pk, 0, 0)
    ndim = pk.ndim
    out = 0.0
    for along_d in (slice(0, pk.shape[d] - 1), slice(1, pk.shape[d])):
        for along_k in (slice(1, pk.shape[k] - 2), slice(2, pk.shape[k] - 1)):
            sl = [slice(1, -1)] * ndim
            sl[d], sl[k] = along_d, along_k
            out = out + pk[tuple(sl)]
    return 0.25 * out


def advection(padded_components, d: int, spacing, upwind: float) -> np.ndarray:
    """(v . grad) v_d at every face normal to d.

    Per axis k: U (v[+1] - v[-1]) / (2 h) - upwind |U| (v[+1] - 2 v + v[-1]) / (2 h); upwind = 0
    is central, 1 is first-order upwind (donor cell), in between a blend (Griebel et al. 1998,
    Numerical Simulation in Fluid Dynamics, Sec. 3.1).
    """
    pd = padded_components[d]
    centre = _shifted(pd, 0, 0)
    out = np.zeros_like(centre)
    for k, h in enumerate(spacing):
        vel = advected_velocity(padded_components, d, k)
        plus, minus = _shifted(pd, k, 1), _shifted(pd, k, -1)
        out += vel * (plus - minus) / (2.0 * h)
        if upwind:
            out -= upwind * np.abs(vel) * (plus - 2.0 * centre + minus) / (2.0 * h)
    return out


def face_gradient(p: np.ndarray, d: int, h: float, faces, p_lo=0.0, p_hi=0.0) -> np.ndarray:
    """Gradient of a cell field along d at the faces normal to d.

    Interior faces: (p[i] - p[i-1]) / h. Periodic: the wrap face, twice (face n == face 0).
    Outflow faces: one-sided to the face value p_lo / p_hi over h/2. Other boundary faces
    (prescribed normal velocity) get 0: the solver never uses it there.
    """
    n = p.shape[d]
    ndim = p.ndim
    shape = list(p.shape)
    shape[d] = n + 1
    g = np.zeros(shape)
    g[_at(ndim, d, slice(1, n))] = np.diff(p, axis=d) / h
    first, last = p[_at(ndim, d, 0)], p[_at(ndim, d, n - 1)]
    lo_bc, hi_bc = faces[d]
    if isinstance(lo_bc, Periodic):
        wrap = (first - last) / h
        g[_at(ndim, d, 0)] = wrap
        g[_at(ndim, d, n)] = wrap
        return g
    if isinstance(lo_bc, Outflow):
        g[_at(ndim, d, 0)] = (first - p_lo) / (0.5 * h)
    if isinstance(hi_bc, Outflow):
        g[_at(ndim, d, n)] = (p_hi - last) / (0.5 * h)
    return g
