"""Particle-to-cell weights of the grid coupling, shared by deposition and interpolation.

Every particle j gets weights w_jc >= 0 on the 2^dim cells c around it, with sum_c w_jc = 1
(to rounding). The SAME weights deposit particle quantities on cells,
``deposit: Q_c = sum_j w_jc q_j``, and interpolate cell fields to particles,
``interpolate: f_j = sum_c w_jc f_c``, so that sum_c Q_c f_c = sum_j q_j f_j (the two are
adjoint): a force spread on cells and a velocity read back exchange momentum with a zero sum.

Kernels (``KERNELS``), each a product of one 1D weight per axis:

- ``"overlap"`` (default, the paper's "particles in the cell"): the share of the sphere's
  volume on each side of the nearest cell face along each axis, from the spherical cap,
  phi(s) = (1 - s/r)^2 (2 + s/r) / 4 for a face at distance s < r from the centre (Eq. 11 with
  the volume split where a sphere straddles a face). Exact whenever the sphere crosses faces
  of one axis only; near an edge or corner the product of the per-axis shares stands in for
  the exact overlap volume. Nonzero only on cells the sphere overlaps. C^1 in the position,
  |d w / d x_k| <= 3 / (4 r) = 1.5 / d. Needs d <= the cell size on every axis (a sphere
  straddles at most one face per axis).
- ``"hat"``: cloud-in-cell, linear in the distance to the two nearest cell centres along
  each axis (a tent of width 2 h); |d w / d x_k| <= 1 / h_k. Spreads a particle over its
  neighbours whatever its size: smoother in time on coarse grids, not the paper's choice.

Boundaries: on a periodic axis weights wrap around; on any other axis a weight that would fall
outside the grid (a sphere poking through a wall, or a tent beyond the last cell centre) is
folded back into the boundary cell, so no volume is lost. A particle centre more than one
radius outside a non-periodic side of the grid is an error. In 2D (a slab of
``Grid.depth``) only x and y enter; the z extent of the sphere is inside the slab.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lubdem.fluid.grid import AXES, Grid

KERNELS = ("overlap", "hat")


@dataclass(frozen=True)
class CellWeights:
    """Weights of n particles on their cells: ``cells`` (n, m) flat C-order cell indices,
    ``weights`` (n, m) [-], each row summing to 1; ``shape`` the grid's cell shape."""

    cells: np.ndarray
    weights: np.ndarray
    shape: tuple[int, ...]

    @property
    def ncells(self) -> int:
        return int(np.prod(self.shape))


def cap_fraction(t: np.ndarray) -> np.ndarray:
    """Fraction of a sphere's volume beyond a plane at signed distance t r from its centre,
    (1 - t)^2 (2 + t) / 4 for t in [-1, 1] (1 for t <= -1, 0 for t >= 1)."""
    t = np.clip(t, -1.0, 1.0)
    return (1.0 - t) ** 2 * (2.0 + t) / 4.0


def _axis_overlap(s, r, h, n, periodic):
    """Per-axis overlap weights: (idx (N, 2), w (N, 2)); s = position - lo along the axis."""
    i = np.floor(s / h).astype(np.int64)
    i = i % n if periodic else np.clip(i, 0, n - 1)
    local = s - i * h
    to_hi = h - local
    near_hi = to_hi < local
    dist = np.where(near_hi, to_hi, local)
    a = cap_fraction(dist / r)
    j = np.where(near_hi, i + 1, i - 1)
    j = j % n if periodic else np.where((j < 0) | (j >= n), i, j)
    return np.stack([i, j], axis=1), np.stack([1.0 - a, a], axis=1)


def _axis_hat(s, h, n, periodic):
    u = s / h - 0.5
    i0 = np.floor(u).astype(np.int64)
    f = u - i0
    idx = np.stack([i0, i0 + 1], axis=1)
    idx = idx % n if periodic else np.clip(idx, 0, n - 1)
    return idx, np.stack([1.0 - f, f], axis=1)


def cell_weights(grid: Grid, x: np.ndarray, radius: np.ndarray, *, periodic=None,
                 kernel: str = "overlap") -> CellWeights:
    """Weights of particles at ``x`` (n, dim) [m] with radii ``radius`` (n,) [m] on ``grid``.

    periodic: one bool per axis (default none periodic); kernel: one of ``KERNELS``.
    """
    if kernel not in KERNELS:
        raise ValueError(f"coupling kernel = {kernel!r}: choose one of {KERNELS}")
    dim = grid.dim
    x = np.asarray(x, dtype=np.float64)
    radius = np.broadcast_to(np.asarray(radius, dtype=np.float64), (x.shape[0],))
    if x.ndim != 2 or x.shape[1] != dim:
        raise ValueError(f"particle positions have shape {x.shape}; the {dim}D grid needs "
                         f"(n, {dim})")
    periodic = (False,) * dim if periodic is None else tuple(bool(p) for p in periodic)
    h, lo, hi = grid.spacing, grid.lo, grid.hi
    idx_axes, w_axes = [], []
    for k in range(dim):
        s = x[:, k] - lo[k]
        length = hi[k] - lo[k]
        if periodic[k]:
            s = np.mod(s, length)
        else:
            out = (s < -radius) | (s > length + radius)
            if np.any(out):
                j = int(np.flatnonzero(out)[0])
                raise ValueError(
                    f"particle row {j} at {AXES[k]} = {x[j, k]:.6g} m lies outside the fluid "
                    f"grid [{lo[k]:.6g}, {hi[k]:.6g}] m; make the grid cover the particle "
                    "domain"
                )
        if kernel == "overlap":
            d_max = float(np.max(2.0 * radius, initial=0.0))
            if d_max > h[k] * (1.0 + 1e-12):
                raise ValueError(
                    f"coupling kernel 'overlap': particle diameter {d_max:.4g} m exceeds the "
                    f"cell size {h[k]:.4g} m along {AXES[k]}; use cells at least one diameter "
                    "wide or kernel 'hat'"
                )
            idx, w = _axis_overlap(s, radius, h[k], grid.shape[k], periodic[k])
        else:
            idx, w = _axis_hat(s, h[k], grid.shape[k], periodic[k])
        idx_axes.append(idx)
        w_axes.append(w)
    n = x.shape[0]
    m = 2**dim
    cells = np.zeros((n, m), dtype=np.int64)
    weights = np.ones((n, m))
    strides = np.array([int(np.prod(grid.shape[k + 1:])) for k in range(dim)], dtype=np.int64)
    for combo in range(m):
        for k in range(dim):
            bit = (combo >> (dim - 1 - k)) & 1
            cells[:, combo] += idx_axes[k][:, bit] * strides[k]
            weights[:, combo] *= w_axes[k][:, bit]
    return CellWeights(cells, weights, tuple(grid.shape))


def deposit(weights: CellWeights, values: np.ndarray) -> np.ndarray:
    """Q_c = sum_j w_jc q_j on cells: values (n,) or (n, k) -> (*shape) or (*shape, k)."""
    q = np.asarray(values, dtype=np.float64)
    flat = weights.cells.ravel()
    if q.ndim == 1:
        out = np.bincount(flat, weights=(weights.weights * q[:, None]).ravel(),
                          minlength=weights.ncells)
        return out.reshape(weights.shape)
    cols = [np.bincount(flat, weights=(weights.weights * q[:, None, a]).ravel(),
                        minlength=weights.ncells) for a in range(q.shape[1])]
    return np.stack(cols, axis=-1).reshape(*weights.shape, q.shape[1])


def interpolate(weights: CellWeights, field: np.ndarray) -> np.ndarray:
    """f_j = sum_c w_jc f_c: a cell field (*shape) or (*shape, k) -> (n,) or (n, k)."""
    f = np.asarray(field, dtype=np.float64)
    ncomp = f.shape[len(weights.shape):]
    flat = f.reshape(weights.ncells, *ncomp)[weights.cells]  # (n, m, ...)
    w = weights.weights.reshape(*weights.weights.shape, *([1] * len(ncomp)))
    return np.sum(w * flat, axis=1)
