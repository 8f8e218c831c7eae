"""Initial particle placement: explicit lists, lattices and random non-overlapping packings."""

from __future__ import annotations

import numpy as np
from numba import njit


def lattice_positions(count: int, lo, hi, pitch: float) -> np.ndarray:
    """``count`` sites of a simple cubic (square in 2D) lattice of ``pitch`` [m] filling the
    region [lo + pitch/2, hi - pitch/2] x-first, then y, then z. Raises if they do not fit."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    if not (np.isfinite(pitch) and pitch > 0 and np.all(np.isfinite(hi - lo))):
        raise ValueError(f"a lattice needs a finite region and a positive pitch, got pitch "
                         f"{pitch:.4g} m in {lo.tolist()} - {hi.tolist()}")
    per_axis = np.floor((hi - lo) / pitch).astype(int)
    if np.any(per_axis < 1) or int(np.prod(per_axis)) < count:
        raise ValueError(
            f"{count} particles at pitch {pitch:.4g} m do not fit in the region {lo.tolist()} - "
            f"{hi.tolist()} (room for {int(np.prod(np.maximum(per_axis, 0)))})")
    idx = np.arange(count)
    coords = []
    for a in range(lo.size):
        coords.append(idx % per_axis[a])
        idx = idx // per_axis[a]
    return lo + pitch * (np.stack(coords, axis=1) + 0.5)


def random_positions(radii: np.ndarray, lo, hi, rng: np.random.Generator,
                     max_tries: int = 2000) -> np.ndarray:
    """Random sequential addition of non-overlapping spheres of ``radii`` [m] inside [lo, hi]:
    each sphere's centre drawn uniformly (``rng.uniform``) until it overlaps none placed
    before, at most ``max_tries`` times."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    radii = np.asarray(radii, float)
    if not np.all(np.isfinite(hi - lo)):
        raise ValueError(f"random placement needs a finite region, got {lo.tolist()} - "
                         f"{hi.tolist()}")
    out, failed, too_small = _sequential_addition(radii, lo, hi, rng, max_tries)
    if too_small:
        raise ValueError(f"region {lo.tolist()} - {hi.tolist()} is smaller than a particle")
    if failed >= 0:
        raise ValueError(
            f"could not place particle {failed + 1} of {radii.size} without overlap in "
            f"{max_tries} tries: enlarge the region or reduce count")
    return out


#: Most cells of the placement grid per sphere (a sparse region gets coarser cells).
CELLS_PER_SPHERE = 8


@njit(cache=True)
def _sequential_addition(radii, lo, hi, rng, max_tries):
    """(centres, index of the sphere that found no room or -1, whether the region is smaller
    than that sphere). A trial centre is checked only against the spheres in its own and the
    adjacent cells of a grid of pitch >= 2 r_max (no other can overlap it), kept as linked
    lists; the draws and the test are those of checking every placed sphere, so the result
    does not depend on the grid."""
    n, dim = radii.size, lo.size
    out = np.zeros((n, dim))
    if n == 0:
        return out, -1, False
    pitch = 2.0 * radii.max()
    extent = hi - lo
    while np.prod(np.floor(extent / pitch) + 3.0) > CELLS_PER_SPHERE * n + 64:
        pitch *= 1.25
    shape = (np.floor(extent / pitch) + 3.0).astype(np.int64)  # a layer of empty cells around
    stride = np.ones(dim, np.int64)
    for d in range(1, dim):
        stride[d] = stride[d - 1] * shape[d - 1]
    offsets = np.zeros(3 ** dim, np.int64)  # flat offsets of the 3^dim neighbour cells
    for m in range(3 ** dim):
        q = m
        for d in range(dim):
            offsets[m] += (q % 3 - 1) * stride[d]
            q //= 3
    head = np.full(int(np.prod(shape)), -1, np.int64)
    following = np.full(n, -1, np.int64)
    a, b, p = np.empty(dim), np.empty(dim), np.empty(dim)
    for k in range(n):
        r = radii[k]
        for d in range(dim):
            a[d], b[d] = lo[d] + r, hi[d] - r
            if b[d] < a[d]:
                return out, k, True
        placed = False
        for _ in range(max_tries):
            home = 0
            for d in range(dim):
                p[d] = rng.uniform(a[d], b[d])
                home += (int(np.floor((p[d] - lo[d]) / pitch)) + 1) * stride[d]
            free = True
            for m in range(offsets.size):
                j = head[home + offsets[m]]
                while j >= 0 and free:
                    d2 = 0.0
                    for d in range(dim):
                        d2 += (out[j, d] - p[d]) ** 2
                    free = d2 >= (radii[j] + r) ** 2
                    j = following[j]
                if not free:
                    break
            if free:
                out[k] = p
                following[k] = head[home]
                head[home] = k
                placed = True
                break
        if not placed:
            return out, k, False
    return out, -1, False
