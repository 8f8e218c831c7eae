"""Clumps (physics.md sec. 8): connected groups of at least two grains whose surface gaps have
stayed below a fixed g_ref for at least T_ref.

``ClumpTracker`` is sampled at intervals: at each sample it finds the pairs with gap < g_ref
(k-d tree, periodic along z in 3D when ``period_z`` > 0), keeps for each the time it was first
seen below g_ref at consecutive samples, and forgets a pair as soon as a sample finds it
apart. Pairs close for at least T_ref are bonds; clumps are the connected components of the
bond graph with two or more grains. Pairs are keyed by grain ids, so re-sorting and removal
do not matter.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

#: Names and [lo, hi] member counts of the clump-size histogram bins.
SIZE_BINS = {"2": (2, 2), "3": (3, 3), "4": (4, 4), "5": (5, 5), "6_10": (6, 10),
             "11_plus": (11, 1 << 62)}


def close_pairs(x: np.ndarray, radius: np.ndarray, gap: float, period_z: float = 0.0):
    """(k, 2) row pairs i < j whose surface gap |x_i - x_j| - r_i - r_j is below ``gap`` [m]
    (overlapping pairs included); z periodic with ``period_z`` [m] when > 0 (3D)."""
    n, dim = x.shape
    if n < 2:
        return np.zeros((0, 2), np.int64)
    reach = 2.0 * float(radius.max()) + gap
    pts = np.array(x, float)
    if period_z > 0.0 and dim == 3:
        lo = pts.min(axis=0)
        pts -= [lo[0], lo[1], 0.0]
        pts[:, 2] %= period_z
        span = pts.max(axis=0) + 2.0 * reach
        tree = cKDTree(pts, boxsize=[span[0], span[1], period_z])
    else:
        tree = cKDTree(pts)
    cand = tree.query_pairs(reach, output_type="ndarray")
    if cand.size == 0:
        return np.zeros((0, 2), np.int64)
    d = pts[cand[:, 1]] - pts[cand[:, 0]]
    if period_z > 0.0 and dim == 3:
        d[:, 2] -= period_z * np.rint(d[:, 2] / period_z)
    h = np.sqrt(np.sum(d * d, axis=1)) - radius[cand[:, 0]] - radius[cand[:, 1]]
    return cand[h < gap].astype(np.int64)


def components(n: int, bonds: np.ndarray) -> list[np.ndarray]:
    """Row groups (>= 2 members) of the graph on n nodes with edges ``bonds`` (k, 2)."""
    if n == 0 or bonds.size == 0:
        return []
    g = coo_matrix((np.ones(len(bonds)), (bonds[:, 0], bonds[:, 1])), shape=(n, n))
    _, labels = connected_components(g, directed=False)
    sizes = np.bincount(labels)
    return [np.flatnonzero(labels == c) for c in np.flatnonzero(sizes >= 2)]


def size_histogram(sizes) -> dict[str, int]:
    """Counts of clump sizes in ``SIZE_BINS``."""
    sizes = np.asarray(sizes, int)
    return {name: int(np.sum((sizes >= lo) & (sizes <= hi))) for name, (lo, hi) in
            SIZE_BINS.items()}


class ClumpTracker:
    """Bond bookkeeping between samples (module docstring). gap: g_ref [m]; min_time: T_ref
    [s]; period_z: periodic width along z [m] (3D), 0 for none."""

    def __init__(self, gap: float, min_time: float, *, dim: int, period_z: float = 0.0):
        self.gap = float(gap)
        self.min_time = float(min_time)
        self.dim = dim
        self.period_z = float(period_z)
        self._since: dict[tuple[int, int], float] = {}

    def update(self, ids: np.ndarray, x: np.ndarray, radius: np.ndarray,
               t: float) -> np.ndarray:
        """Record a sample at time t [s]; returns the bonds as (k, 2) row pairs."""
        rows = close_pairs(x, radius, self.gap, self.period_z)
        a, b = ids[rows[:, 0]], ids[rows[:, 1]]
        keys = zip(np.minimum(a, b).tolist(), np.maximum(a, b).tolist())
        since = {key: self._since.get(key, t) for key in keys}
        self._since = since
        bonded = np.array([t - t0 >= self.min_time * (1.0 - 1e-9) for t0 in since.values()],
                          bool)
        return rows[bonded] if rows.size else rows

    def classify(self, bonds: np.ndarray, ids: np.ndarray, on_bed: np.ndarray) -> dict:
        """Clump counts of one sample: suspended (no member on the bed) and on the bed, their
        member counts, grains on the bed, the largest clump and the size histograms."""
        groups = components(ids.size, bonds)
        bed = [bool(on_bed[g].any()) for g in groups]
        sus = [g.size for g, b in zip(groups, bed) if not b]
        rest = [g.size for g, b in zip(groups, bed) if b]
        out = {"clumps_suspended": len(sus), "clumps_on_bed": len(rest),
               "clumped_grains_suspended": int(sum(sus)), "clumped_grains_on_bed": int(sum(rest)),
               "grains_on_bed": int(np.sum(on_bed)),
               "largest_clump": int(max(sus + rest, default=0))}
        out.update({f"suspended_size_{k}": v for k, v in size_histogram(sus).items()})
        out.update({f"bed_size_{k}": v for k, v in size_histogram(rest).items()})
        return out

    def state(self) -> dict:
        """JSON-able bond times, for checkpoints."""
        return {"pairs": [[a, b, t] for (a, b), t in self._since.items()]}

    def load_state(self, state: dict) -> None:
        self._since = {(int(a), int(b)): float(t) for a, b, t in state["pairs"]}
