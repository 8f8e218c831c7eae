"""Neighbour search: a cell list feeding a half pair list with a skin (Verlet list).

A pair (i, j) is listed when its centre distance is below r_i + r_j + gap_range[t_i, t_j] +
skin, so the widest interaction (a lubrication shell) is covered. The list is rebuilt only when
some particle has moved more than skin/2 since the last build.

Determinism: pairs are emitted ordered by (lower row index, higher row index), whatever the
cell layout, so the interacting pairs are summed in the same order whenever the list is rebuilt
and a rebuild never changes a trajectory. Each pair is stored with the lower *id* first, so
the orientation of its history (tangential spring) does not depend on row order.

Buffers have a fixed capacity; the build kernel returns the true count and Python reallocates
and rebuilds when it overflowed (``PairList.build``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np
from numba import njit

from lubdem.walls.geometry import element_boxes, listing_distance


@njit(cache=True, inline="always")
def squared_distance(x, i, j, box_len):
    """|x_j - x_i|^2 [m^2], nearest image along periodic axes (box_len > 0)."""
    d2 = 0.0
    for a in range(x.shape[1]):
        dx = x[j, a] - x[i, a]
        if box_len[a] > 0.0:
            dx -= box_len[a] * np.rint(dx / box_len[a])
        d2 += dx * dx
    return d2


@njit(cache=True)
def _cell_coords(x, lo, cell_size, ncell, box_len):
    n, dim = x.shape
    cc = np.zeros((n, 3), np.int64)
    for i in range(n):
        for a in range(dim):
            c = int(math.floor((x[i, a] - lo[a]) / cell_size[a]))
            if c < 0:
                c = 0
            if c >= ncell[a]:
                c = ncell[a] - 1
            cc[i, a] = c
    return cc


@njit(cache=True, inline="always")
def _neighbor_cell(c, ncell, period):
    """Cell index c along one axis, wrapped on a periodic axis; -1 if outside the grid."""
    if period > 0.0:
        return c % ncell
    return c if 0 <= c < ncell else -1


@njit(cache=True)
def build_pair_list(x, radius, ptype, ids, gap_range, skin, lo, cell_size, ncell, box_len, pairs):
    """Fill ``pairs`` (cap, 2) int32 and return the number of pairs found (may exceed cap).

    x (n, dim) [m]; radius (n,) [m]; ptype (n,) int; ids (n,) int64; gap_range (nt, nt) [m];
    skin [m]; lo (3,), cell_size (3,) [m], ncell (3,) int64 cell grid; box_len (3,) periodic
    lengths (0 = not periodic) [m].
    """
    n, dim = x.shape
    cap = pairs.shape[0]
    cc = _cell_coords(x, lo, cell_size, ncell, box_len)
    ncells = ncell[0] * ncell[1] * ncell[2]
    flat = np.empty(n, np.int64)
    count = np.zeros(ncells + 1, np.int64)
    for i in range(n):
        f = (cc[i, 0] * ncell[1] + cc[i, 1]) * ncell[2] + cc[i, 2]
        flat[i] = f
        count[f + 1] += 1
    for c in range(ncells):
        count[c + 1] += count[c]
    start = count.copy()
    members = np.empty(n, np.int64)
    for i in range(n):
        members[start[flat[i]]] = i
        start[flat[i]] += 1
    # Neighbour-cell offsets per axis without duplicates when an axis has < 3 cells.
    lo_off = np.zeros(3, np.int64)
    hi_off = np.zeros(3, np.int64)
    for a in range(3):
        if a < dim and ncell[a] >= 3:
            lo_off[a] = -1
            hi_off[a] = 1
        elif a < dim and ncell[a] == 2:
            lo_off[a] = 0 if box_len[a] > 0.0 else -1
            hi_off[a] = 1
    buf = np.empty(n, np.int64)
    npairs = 0
    for i in range(n):
        nb = 0
        for ox in range(lo_off[0], hi_off[0] + 1):
            cx = _neighbor_cell(cc[i, 0] + ox, ncell[0], box_len[0])
            if cx < 0:
                continue
            for oy in range(lo_off[1], hi_off[1] + 1):
                cy = _neighbor_cell(cc[i, 1] + oy, ncell[1], box_len[1])
                if cy < 0:
                    continue
                for oz in range(lo_off[2], hi_off[2] + 1):
                    cz = _neighbor_cell(cc[i, 2] + oz, ncell[2], box_len[2])
                    if cz < 0:
                        continue
                    f = (cx * ncell[1] + cy) * ncell[2] + cz
                    for m in range(count[f], count[f + 1]):
                        j = members[m]
                        if j <= i:
                            continue
                        d2 = squared_distance(x, i, j, box_len)
                        cut = radius[i] + radius[j] + gap_range[ptype[i], ptype[j]] + skin
                        if d2 < cut * cut:
                            buf[nb] = j
                            nb += 1
        # Insertion sort of this particle's partners: output order independent of cells.
        for s in range(1, nb):
            v = buf[s]
            t = s - 1
            while t >= 0 and buf[t] > v:
                buf[t + 1] = buf[t]
                t -= 1
            buf[t + 1] = v
        for s in range(nb):
            if npairs < cap:
                j = buf[s]
                if ids[i] < ids[j]:
                    pairs[npairs, 0] = i
                    pairs[npairs, 1] = j
                else:
                    pairs[npairs, 0] = j
                    pairs[npairs, 1] = i
            npairs += 1
    return npairs


def element_grid(box_lo, box_hi, bounded, pad: float, cutoff: float):
    """(lo, cell_size, ncell) of a grid over the bounded elements' boxes grown by ``pad``
    [m], with cells at least ``cutoff`` wide and at most about two per element."""
    if not bounded.any():
        return np.zeros(3), np.ones(3), np.ones(3, np.int64)
    lo = box_lo[bounded].min(axis=0) - pad
    extent = np.maximum(box_hi[bounded].max(axis=0) + pad - lo, cutoff)
    ncell = np.maximum(1, (extent // cutoff).astype(np.int64))
    while ncell.prod() > max(27, 2 * int(bounded.sum())):
        ncell = np.maximum(1, ncell // 2)
    return lo, extent / ncell, ncell


@njit(cache=True)
def bin_elements(box_lo, box_hi, bounded, pad, lo, cell_size, ncell):
    """(cell_start (ncells + 1,), cell_elements, unbounded): the bounded elements whose box,
    grown by ``pad`` [m], meets each cell of the grid (lo, cell_size, ncell), in element
    order; and the unbounded ones, which every particle tests."""
    ne = box_lo.shape[0]
    ncells = ncell[0] * ncell[1] * ncell[2]
    span = np.zeros((ne, 6), np.int64)
    count = np.zeros(ncells + 1, np.int64)
    nfree = 0
    for e in range(ne):
        if not bounded[e]:
            nfree += 1
            continue
        empty = False
        for a in range(3):
            c0 = int(math.floor((box_lo[e, a] - pad - lo[a]) / cell_size[a]))
            c1 = int(math.floor((box_hi[e, a] + pad - lo[a]) / cell_size[a]))
            if c1 < 0 or c0 >= ncell[a] or box_hi[e, a] < box_lo[e, a]:
                empty = True  # beyond the grid, or removed
            span[e, a], span[e, 3 + a] = max(c0, 0), min(c1, ncell[a] - 1)
        if empty:
            span[e, 3:] = -1
            continue
        for cx in range(span[e, 0], span[e, 3] + 1):
            for cy in range(span[e, 1], span[e, 4] + 1):
                for cz in range(span[e, 2], span[e, 5] + 1):
                    count[(cx * ncell[1] + cy) * ncell[2] + cz + 1] += 1
    for c in range(ncells):
        count[c + 1] += count[c]
    fill = count[:-1].copy()
    members = np.empty(count[ncells], np.int64)
    free = np.empty(nfree, np.int64)
    nfree = 0
    for e in range(ne):
        if not bounded[e]:
            free[nfree] = e
            nfree += 1
            continue
        for cx in range(span[e, 0], span[e, 3] + 1):
            for cy in range(span[e, 1], span[e, 4] + 1):
                for cz in range(span[e, 2], span[e, 5] + 1):
                    f = (cx * ncell[1] + cy) * ncell[2] + cz
                    members[fill[f]] = e
                    fill[f] += 1
    return count, members, free


@njit(cache=True)
def build_wall_list(x, radius, ptype, kind, geom, topo, vstart, vtris, wall_type, gap_range,
                    skin, lo, cell_size, ncell, cell_start, members, free, out):
    """Fill ``out`` (cap, 2) int32 with (particle row, wall element) candidates whose gap is
    below gap_range + skin (``walls.geometry.listing_distance``), ordered by row then element;
    return their number (may exceed cap). Each particle tests the elements binned in its cell
    of the elements' grid (lo, cell_size, ncell: ``bin_elements``), if it lies in that grid,
    and the unbounded ones, merged in element order."""
    n, dim = x.shape
    zc, zf = min(2, dim - 1), 1.0 if dim == 3 else 0.0
    cap = out.shape[0]
    count = 0
    for i in range(n):
        f = 0
        inside = True
        for ax in range(3):
            c = int(math.floor(((x[i, ax] if ax < dim else 0.0) - lo[ax]) / cell_size[ax]))
            inside = inside and 0 <= c < ncell[ax]
            f = f * ncell[ax] + min(max(c, 0), ncell[ax] - 1)
        a, a_end = (cell_start[f], cell_start[f + 1]) if inside else (0, 0)
        b, b_end = 0, free.shape[0]
        px, py, pz = x[i, 0], x[i, 1], x[i, zc] * zf
        while a < a_end or b < b_end:  # merge the two sorted lists
            if b >= b_end or (a < a_end and members[a] < free[b]):
                e = members[a]
                a += 1
            else:
                e = free[b]
                b += 1
            dist = listing_distance(kind[e], geom, topo, vstart, vtris, e, px, py, pz)
            if dist - radius[i] < gap_range[ptype[i], wall_type[e]] + skin:
                if count < cap:
                    out[count, 0] = i
                    out[count, 1] = e
                count += 1
    return count


def cell_order(x: np.ndarray, cutoff: float, lo_domain: np.ndarray,
               box_len: np.ndarray) -> np.ndarray:
    """Row order that sorts particles by neighbour cell (stable), so that particles close in
    space are close in memory and the force loop reads cached data."""
    lo, cell_size, ncell = cell_grid(x, cutoff, lo_domain, box_len)
    cc = _cell_coords(x, lo, cell_size, ncell, box_len)
    flat = (cc[:, 0] * ncell[1] + cc[:, 1]) * ncell[2] + cc[:, 2]
    return np.argsort(flat, kind="stable")


def pair_keys(ids: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """int64 keys identifying pairs by their particles' ids (lower id first)."""
    a = ids[pairs[:, 0]].astype(np.int64)
    b = ids[pairs[:, 1]].astype(np.int64)
    return (a << 32) | b


def list_cutoff(radius: np.ndarray, gap_range: np.ndarray, skin: float) -> float:
    """Largest centre distance [m] at which a pair is listed: the cell size lower bound."""
    return 2.0 * (float(radius.max()) if radius.size else 0.0) + float(gap_range.max()) + skin


def cell_grid(x: np.ndarray, cutoff: float, lo_domain: np.ndarray, box_len: np.ndarray):
    """Cell grid (lo, cell_size, ncell) with cells at least ``cutoff`` wide.

    Periodic axes span their period; other axes span the particles' extent. The total number
    of cells is capped near the particle count so that sparse systems stay cheap.
    """
    n, dim = x.shape
    lo = np.zeros(3)
    extent = np.ones(3)
    ncell = np.ones(3, np.int64)
    for a in range(dim):
        if box_len[a] > 0:
            lo[a], extent[a] = lo_domain[a], box_len[a]
        elif n:
            lo[a], extent[a] = x[:, a].min(), max(x[:, a].max() - x[:, a].min(), cutoff)
        # capped before the conversion: a far-flung particle must not overflow the count
        ncell[a] = max(1, int(min(extent[a] // cutoff, max(27, 2 * n))))
    while ncell.prod() > max(27, 2 * n):
        ncell = np.maximum(1, ncell // 2)
    return lo, extent / ncell, ncell


def wall_keys(ids: np.ndarray, wall_pairs: np.ndarray, n_walls: int) -> np.ndarray:
    """int64 keys identifying (particle id, wall) candidates."""
    return ids[wall_pairs[:, 0]].astype(np.int64) * max(n_walls, 1) + wall_pairs[:, 1]


def _capacity(expected: int) -> int:
    """Rows to allocate for a list expected to hold about ``expected`` entries (the last
    build's count): a margin for growth, not a multiple of N. Rows past the count cost
    resident memory once glibc serves the arrays from reused heap, which it zero-fills;
    a list that outgrows this is built a second time (``_fill_sized``)."""
    return int(1.25 * expected) + 16


def _fill_sized(kernel, args, cap: int):
    """Run a list-building kernel, growing its output until the count fits (outside jit)."""
    while True:
        out = np.empty((cap, 2), np.int32)
        count = kernel(*args, out)
        if count <= cap:
            return out, count
        cap = int(count * 1.25) + 16


def _carry_history(old_keys, old_rows, old_hist, new_keys, hist) -> None:
    """Copy the rows ``old_rows`` of ``old_hist`` (keyed by ``old_keys``) whose key reappears
    in ``new_keys`` into ``hist``. Gathered by index, without a copy of the old history: a
    rebuild's peak memory is the two lists' history plus a few integers per pair."""
    if not old_keys.size:
        return
    order = np.argsort(old_keys)
    sorted_keys = old_keys[order]
    pos = np.minimum(np.searchsorted(sorted_keys, new_keys), old_keys.size - 1)
    hit = sorted_keys[pos] == new_keys
    hist[: new_keys.size][hit] = old_hist[old_rows[order[pos[hit]]]]


def _active(keys_fn, rows, hist):
    """(keys, list rows) of the entries with a non-zero history."""
    live = np.flatnonzero(np.any(hist != 0.0, axis=1))
    return keys_fn(rows[live]), live


@dataclass
class PairList:
    """The Verlet lists (particle pairs and particle-wall candidates), their rebuild reference
    and per-pair history."""

    pairs: np.ndarray  # (cap, 2) int32 row indices, lower id first
    npairs: int
    hist: np.ndarray  # (npairs, HIST_SIZE) float64 history (``generate.Layout``; the film's last)
    x_ref: np.ndarray  # (n, dim) positions at the last build [m]
    skin: float  # [m]
    builds: int = 0
    wall_pairs: np.ndarray = None  # (capw, 2) int32 (particle row, wall index)
    nwall: int = 0
    wall_hist: np.ndarray = None  # (nwall, HIST_SIZE) float64 history
    wall_ref_time: float = 0.0  # time of the last build [s] (where the walls were then)
    _bins: tuple | None = field(default=None, repr=False, compare=False)

    @classmethod
    def empty(cls, dim: int, skin: float, hist_size: int = 1) -> "PairList":
        return cls(np.zeros((0, 2), np.int32), 0, np.zeros((0, hist_size)), np.zeros((0, dim)),
                   skin, 0, np.zeros((0, 2), np.int32), 0, np.zeros((0, hist_size)), 0.0)

    def fit_history(self, hist_size: int) -> None:
        """Widen or narrow the history rows to ``hist_size`` slots (the registered models'
        layout), keeping the laws' slots first and the film's slot last."""
        def fit(h):
            if h.shape[1] == hist_size:
                return h
            out = np.zeros((h.shape[0], hist_size))
            keep = min(h.shape[1], hist_size) - 1
            if np.any(h[:, keep:-1]):
                raise ValueError(f"pair history holds {h.shape[1]} slots in use; the "
                                 f"registered contact models take {hist_size}")
            out[:, :keep] = h[:, :keep]
            out[:, -1] = h[:, -1]
            return out
        self.hist, self.wall_hist = fit(self.hist), fit(self.wall_hist)

    def needs_rebuild(self, max_disp_sq: float, wall_shift: float,
                      margin: float = 1.0) -> bool:
        """True once a particle may have closed half the skin against another particle, or
        the whole skin against a (moving) wall. ``max_disp_sq`` [m^2]: the largest squared
        particle displacement since the last build (from ``integrate.advance``);
        ``wall_shift`` [m] a bound on how far a wall's surface has moved since
        (``Walls.shift``). ``margin`` < 1 rebuilds earlier (free-flight steps, which may each
        cover a fraction of the skin)."""
        dp = math.sqrt(max_disp_sq)
        dw = wall_shift
        return 2.0 * dp > margin * self.skin or dp + dw > margin * self.skin

    def _wall_bins(self, at, pad: float, cutoff: float):
        """The wall elements in their grid (``element_grid``, ``bin_elements``): kept from
        one build to the next while the walls are the same (unmoved: ``Walls.at`` gives the
        same object) and the pad and cell size have not grown, so a build of a large static
        mesh costs what its touching triangles cost. (Any cell size lists the same
        candidates: an element sits in every cell its grown box meets.)"""
        kept = self._bins
        if kept is not None and kept[0] is at and kept[1] >= pad:
            return kept[3]
        box_lo, box_hi, bounded = element_boxes(at.kind, at.geom)
        lo, cell_size, ncell = element_grid(box_lo, box_hi, bounded, pad, cutoff)
        bins = (lo, cell_size, ncell, *bin_elements(box_lo, box_hi, bounded, pad, lo, cell_size,
                                                    ncell))
        self._bins = (at, pad, cutoff, bins)
        return bins

    def build(self, x, radius, ptype, ids, gap_range, lo_domain, box_len, walls_at,
              wall_type, time: float, *, old_ids: np.ndarray | None = None) -> None:
        """Rebuild both lists and carry over the history of pairs still listed, matched by ids.

        ``old_ids`` are the ids the current rows of ``pairs`` referred to (defaults to ``ids``;
        pass them when particles were removed or reordered since the last build). The wall
        elements are ``walls_at`` (``Walls.at``), those at the current time [s], ``time``,
        binned into a grid of their own (``_wall_bins``).
        """
        old_ids = ids if old_ids is None else old_ids
        at = walls_at
        n_walls = at.kind.shape[0]
        old_keys, old_rows = _active(lambda r: pair_keys(old_ids, r), self.pairs[: self.npairs],
                                     self.hist[: self.npairs])
        old_wkeys, old_wrows = _active(lambda r: wall_keys(old_ids, r, n_walls),
                                       self.wall_pairs[: self.nwall],
                                       self.wall_hist[: self.nwall])

        n = x.shape[0]
        cutoff = list_cutoff(radius, gap_range, self.skin)
        lo, cell_size, ncell = cell_grid(x, cutoff, lo_domain, box_len)
        pairs, npairs = _fill_sized(
            build_pair_list, (x, radius, ptype, ids, gap_range, self.skin, lo, cell_size, ncell,
                              box_len), _capacity(self.npairs if self.builds else 4 * n))
        hist = np.zeros((npairs, self.hist.shape[1]))
        _carry_history(old_keys, old_rows, self.hist, pair_keys(ids, pairs[:npairs]), hist)
        pad = (float(radius.max()) if n else 0.0) + float(gap_range.max()) + self.skin
        bins = self._wall_bins(at, pad, cutoff)
        wpairs, nwall = _fill_sized(
            build_wall_list, (x, radius, ptype, at.kind, at.geom, at.topo, at.vstart, at.vtris,
                              np.asarray(wall_type, np.int32), gap_range, self.skin, *bins),
            _capacity(self.nwall if self.builds else n))
        whist = np.zeros((nwall, self.hist.shape[1]))
        _carry_history(old_wkeys, old_wrows, self.wall_hist, wall_keys(ids, wpairs[:nwall],
                                                                        n_walls), whist)
        self.pairs, self.npairs, self.hist = pairs, npairs, hist
        self.wall_pairs, self.nwall, self.wall_hist = wpairs, nwall, whist
        self.x_ref = x.copy()
        self.wall_ref_time = float(time)
        self.builds += 1
