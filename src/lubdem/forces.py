"""The contact loop's building blocks: geometry, relative velocity, scatter and the sums.

The loop itself (``contact/loop_template.py``) is compiled together with the dispatch to the
registered models' laws, in a module generated for that set of models (``contact.generate``).

Pair and wall contacts are evaluated in ``nchunks`` independent chunks, each accumulating into
its own force/torque buffer; the buffers are then summed in chunk order. Each chunk owns a
contiguous range of particle rows (``chunk_rows``, balanced by listed work when the rows are
set or re-sorted, and kept through plain rebuilds) and takes the pairs whose lower row it owns
(the lists are sorted by it), so the order in which forces are added is fixed by the particle
order and those ranges: results are bitwise reproducible for a given thread count and
independent of when the pair list was rebuilt.

Contact geometry (physics.md sec. 1): n = (x_j - x_i)/d points from i to j; gap
h = d - r_i - r_j; the contact point lies mid-gap, at lever arm l_i = r_i + h/2 from i (for a
wall, on the plane, l = distance to the plane). Force on i: -f_n n + f_t; torque on i:
l_i n x f_t, on j: l_j n x f_t.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange

from lubdem.walls.geometry import TRIANGLE, wall_contact, wall_point_velocity


#: Diagnostics of one evaluation: elastic energy stored in contacts [J], and the energy
#: dissipated over the step by dashpots, lubrication and friction [J].
DIAG_NAMES = ("elastic_energy", "dashpot_dissipation", "lubrication_dissipation",
              "friction_dissipation")
NDIAG = 4

#: The contact kernel lets LLVM fuse a multiply and an add into one FMA instruction (rounded
#: once, so at least as accurate): 13 % off the contact loop on an AVX-512 machine
#: (docs/performance.md). No other fast-math assumption: the lubrication laws use infinities.
#: Laws must not reuse a force's products in their energy outputs, or the forces would round
#: differently with the bookkeeping on and off (tests/test_energy.py checks they do not).
FMA = {"contract"}


@njit(cache=True, inline="always")
def loop_geometry(dim, box_len):
    """(zc, zf, lx, ly, lz, ix, iy, iz) for branch-free 2D/3D pair loops: the column the z
    terms read (1 in 2D) and their weight zf (0 in 2D); the periodic lengths and their
    inverses, 0 on a non-periodic axis so its minimum-image shift is exactly zero."""
    lx, ly, lz = box_len[0], box_len[1], box_len[2]
    return (min(2, dim - 1), 1.0 if dim == 3 else 0.0, lx, ly, lz,
            1.0 / lx if lx > 0.0 else 0.0, 1.0 / ly if ly > 0.0 else 0.0,
            1.0 / lz if lz > 0.0 else 0.0)


#: What the loop scatters for one pair or wall candidate: the force on i (fx, fy, fz) [N],
#: n x f_t (cx, cy, cz) [N] (times a body's lever arm: its torque), the law's new history,
#: and its energies [J] (``model.LawResult``).
Scatter = namedtuple("Scatter", ("fx", "fy", "fz", "cx", "cy", "cz", "history",
                                 "elastic_energy", "dashpot_loss", "friction_loss"))

#: Pairs per block of the contact loop. The scratch of a block (NSCRATCH * BLOCK doubles,
#: 20 KiB) stays in L1.
BLOCK = 64

# Scratch rows of a block. Gathered per pair: separation x_j - x_i, radii, squared reach,
# relative velocity v_i - v_j, spins, masses. Written by the vectorised law: force on i,
# n x f_t, lever arms, ok flag, energies. The history rows (the law's slots, gathered, and
# their new values) follow from row NFIXED on, as many as the registered models need
# (``contact.generate``).
(_DX, _DY, _DZ, _RI, _RJ, _REACH2, _DVX, _DVY, _DVZ, _OIX, _OIY, _OIZ, _OJX, _OJY, _OJZ,
 _MI, _MJ, _FX, _FY, _FZ, _CX, _CY, _CZ, _LI, _LJ, _OK, _EEL, _ELD, _ELF, NFIXED) = range(30)
# A block of wall candidates gathers its kinematics directly (no square root to take) into
# the first rows: gap, normal, approach speed, tangential velocity, lever arm, radius, mass,
# the law's range; history and outputs as for pairs.
(_WH, _WNX, _WNY, _WNZ, _WVN, _WVTX, _WVTY, _WVTZ, _WL, _WR, _WM, _WGAP) = range(12)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def block_d2(S, b):
    """Squared centre distance of the pair in scratch column b."""
    dx = S[_DX * BLOCK + b]
    dy = S[_DY * BLOCK + b]
    dz = S[_DZ * BLOCK + b]
    return dx * dx + dy * dy + dz * dz


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def block_kinematics(S, b):
    """(h, nx, ny, nz, vn, vtx, vty, vtz, li, lj, r_eff, m_eff) of the pair in scratch column
    b: gap, unit normal, approach speed, tangential velocity of i's contact point relative to
    j's, lever arms, reduced radius and mass (module doc)."""
    dx = S[_DX * BLOCK + b]
    dy = S[_DY * BLOCK + b]
    dz = S[_DZ * BLOCK + b]
    ri = S[_RI * BLOCK + b]
    rj = S[_RJ * BLOCK + b]
    d = math.sqrt(block_d2(S, b))
    inv_d = 1.0 / d
    nx = dx * inv_d
    ny = dy * inv_d
    nz = dz * inv_d
    h = d - ri - rj
    li = ri + 0.5 * h
    lj = rj + 0.5 * h
    wx = li * S[_OIX * BLOCK + b] + lj * S[_OJX * BLOCK + b]
    wy = li * S[_OIY * BLOCK + b] + lj * S[_OJY * BLOCK + b]
    wz = li * S[_OIZ * BLOCK + b] + lj * S[_OJZ * BLOCK + b]
    rvx = S[_DVX * BLOCK + b] + (wy * nz - wz * ny)
    rvy = S[_DVY * BLOCK + b] + (wz * nx - wx * nz)
    rvz = S[_DVZ * BLOCK + b] + (wx * ny - wy * nx)
    vn = rvx * nx + rvy * ny + rvz * nz
    mi = S[_MI * BLOCK + b]
    mj = S[_MJ * BLOCK + b]
    return (h, nx, ny, nz, vn, rvx - vn * nx, rvy - vn * ny, rvz - vn * nz, li, lj,
            ri * rj / (ri + rj), mi * mj / (mi + mj))


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def force_and_lever_cross(fn, ftx, fty, ftz, nx, ny, nz):
    """(fx, fy, fz, cx, cy, cz): the force on i, -f_n n + f_t, and n x f_t, whose product
    with a lever arm is that body's torque."""
    return (-fn * nx + ftx, -fn * ny + fty, -fn * nz + ftz, ny * ftz - nz * fty,
            nz * ftx - nx * ftz, nx * fty - ny * ftx)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def block_wall_kinematics(S, b):
    """(h, nx, ny, nz, vn, vtx, vty, vtz, r, m) of the wall candidate in column b."""
    return (S[_WH * BLOCK + b], S[_WNX * BLOCK + b], S[_WNY * BLOCK + b],
            S[_WNZ * BLOCK + b], S[_WVN * BLOCK + b], S[_WVTX * BLOCK + b],
            S[_WVTY * BLOCK + b], S[_WVTZ * BLOCK + b], S[_WR * BLOCK + b],
            S[_WM * BLOCK + b])


@njit(cache=True, inline="always")
def entry_types(entries, k, first_types, second_types):
    """(type of the first body, type of the second) of list entry k: for a pair both from
    the particle types, for a wall candidate the particle's and the wall's."""
    return (np.uintp(first_types[np.uintp(entries[k, 0])]),
            np.uintp(second_types[np.uintp(entries[k, 1])]))


#: Columns of a chunk's load on each wall body: the force the particles exert on it [N], its
#: torque about the body's centre [N m], and the power the body delivers to them [W].
WALL_LOAD = 7


@njit(cache=True, inline="always", error_model="numpy")
def add_wall_load(load, body, velocity, omega, center, qx, qy, qz, fx, fy, fz):
    """Add to ``load`` (nb, WALL_LOAD) the reaction of the force f [N] a particle feels at
    the contact point q on wall body ``body``: -f on the body, (q - c) x (-f) its torque,
    and f . v_wall(q) the power the body delivers."""
    rx, ry, rz = qx - center[body, 0], qy - center[body, 1], qz - center[body, 2]
    wvx, wvy, wvz = wall_point_velocity(body, velocity, omega, center, qx, qy, qz)
    load[body, 0] -= fx
    load[body, 1] -= fy
    load[body, 2] -= fz
    load[body, 3] -= ry * fz - rz * fy
    load[body, 4] -= rz * fx - rx * fz
    load[body, 5] -= rx * fy - ry * fx
    load[body, 6] += fx * wvx + fy * wvy + fz * wvz


@njit(cache=True, error_model="numpy")
def carry_mesh_history(x, radius, ptype, wall_pairs, k0, k1, kind, geom, topo, vstart, vtris,
                       body, wall_type, gap_range, hist, laws):
    """Hand a contact's history on from triangle to triangle of a mesh, in the candidates
    k0..k1-1 (by particle, then element): where a particle's contact with a wall body has
    passed from one triangle to another since the last evaluation (one now in reach with a
    fresh history, another out of reach with one left), the new triangle takes it, so that a
    sphere sliding across a mesh keeps its tangential spring as on one plane. ``laws``: the
    history slots the laws keep (the film's last slot is the film pass's)."""
    dim = x.shape[1]
    zc, zf = min(2, dim - 1), 1.0 if dim == 3 else 0.0
    start = k0
    while start < k1:
        i = wall_pairs[start, 0]
        b = body[wall_pairs[start, 1]]
        stop = start + 1
        while stop < k1 and wall_pairs[stop, 0] == i and body[wall_pairs[stop, 1]] == b:
            stop += 1
        held_any = False  # (a group with no history has none to hand on: most of them)
        if stop - start > 1 and kind[wall_pairs[start, 1]] == TRIANGLE:
            for k in range(start, stop):
                for s in range(laws):
                    held_any = held_any or hist[k, s] != 0.0
        if held_any:
            donor = start
            for k in range(start, stop):
                e = wall_pairs[k, 1]
                d = wall_contact(kind[e], geom, topo, vstart, vtris, e, x[i, 0], x[i, 1],
                                 x[i, zc] * zf, radius[i] + gap_range[ptype[i], wall_type[e]])[0]
                if d - radius[i] >= gap_range[ptype[i], wall_type[e]]:
                    continue  # out of reach: no contact to give a history to
                fresh = True
                for s in range(laws):
                    fresh = fresh and hist[k, s] == 0.0
                if not fresh:
                    continue
                # The next candidate of the group, out of reach now, that still holds one.
                while donor < stop:
                    ed = wall_pairs[donor, 1]
                    dd = wall_contact(kind[ed], geom, topo, vstart, vtris, ed, x[i, 0],
                                      x[i, 1], x[i, zc] * zf,
                                      radius[i] + gap_range[ptype[i], wall_type[ed]])[0]
                    held = False
                    for s in range(laws):
                        held = held or hist[donor, s] != 0.0
                    if held and dd - radius[i] >= gap_range[ptype[i], wall_type[ed]]:
                        break
                    donor += 1
                if donor == stop:
                    break
                for s in range(laws):
                    hist[k, s] = hist[donor, s]
                    hist[donor, s] = 0.0
                donor += 1
        start = stop


@njit(cache=True, inline="always")
def add_to_row(buf, i, ax, ay, az):
    buf[i, 0] += ax
    buf[i, 1] += ay
    buf[i, 2] += az


@njit(cache=True, inline="always")
def fold_chunks(buf, i, a, first, own):
    """buf[own, i, a] = the sum of buf[first..own, i, a] in chunk order, zeros in the others."""
    f = buf[first, i, a]
    for c in range(first + 1, own + 1):
        buf[c - 1, i, a] = 0.0
        f += buf[c, i, a]
    buf[own, i, a] = f


@njit(cache=True, inline="always")
def take_own(buf, i, a, own, reset):
    """buf[own, i, a], leaving ``reset`` there."""
    f = buf[own, i, a]
    buf[own, i, a] = reset
    return f


@njit(cache=True)
def sum_and_kick_range(start, stop, first, own, fbuf, tbuf, force, torque, v, omega, mass,
                       inertia, h, g):
    """``add_chunks_and_kick`` for the particle rows start..stop-1, summing the buffers of
    chunks first..own (the others hold zeros on these rows)."""
    # The axes written out, as in integrate.advance_range: in 2D the third reads column 1
    # (the buffers' column 2 holds zeros there) and is written first, then overwritten.
    zc = min(2, force.shape[1] - 1)
    first = np.uintp(first)
    own = np.uintp(own)
    start, stop = np.uintp(start), np.uintp(stop)  # unsigned: no negative-index wrap
    if own > first:  # rows other chunks reach: their sums into the owner's buffer first
        for i in range(start, stop):
            for a in range(3):
                fold_chunks(fbuf, i, a, first, own)
                fold_chunks(tbuf, i, a, first, own)
    # One buffer per row: a third less time than a loop over the chunks here.
    for i in range(start, stop):
        m = mass[i]
        fx = take_own(fbuf, i, 0, own, m * g[0])
        fy = take_own(fbuf, i, 1, own, m * g[1])
        fz = take_own(fbuf, i, 2, own, m * g[2])
        tx = take_own(tbuf, i, 0, own, 0.0)
        ty = take_own(tbuf, i, 1, own, 0.0)
        tz = take_own(tbuf, i, 2, own, 0.0)
        if h != 0.0:  # v holds the predictor v_half + h a_n, force and torque still a_n's
            im = h / m
            vz = v[i, zc] + im * (fz - force[i, zc])
            vy = v[i, 1] + im * (fy - force[i, 1])
            v[i, 0] += im * (fx - force[i, 0])
            v[i, zc] = vz
            v[i, 1] = vy
            ii = h / inertia[i]
            omega[i, 0] += ii * (tx - torque[i, 0])
            omega[i, 1] += ii * (ty - torque[i, 1])
            omega[i, 2] += ii * (tz - torque[i, 2])
        force[i, zc] = fz
        force[i, 1] = fy
        force[i, 0] = fx
        torque[i, 0] = tx
        torque[i, 1] = ty
        torque[i, 2] = tz


@njit(cache=True)
def sum_rows(lo, hi, row_edges, reach, fbuf, tbuf, force, torque, v, omega, mass, inertia, h,
             g):
    """``add_chunks_and_kick`` for the particle rows lo..hi-1, whichever chunks own them.
    Chunk c's rows (row_edges[c]..row_edges[c + 1] - 1) are summed over the buffers of
    chunks b..c, b the first whose pairs can reach the row: an earlier chunk b touches rows
    below reach[b] only, and buffers that are zero on a row are not read (adding +0 changes
    no sum). Any split of the rows gives the same numbers."""
    for c in range(fbuf.shape[0]):
        start = max(lo, row_edges[c])
        stop = min(hi, row_edges[c + 1])
        if stop <= start:
            continue
        top = 0
        for b in range(c):  # rows start..end-1 are touched by chunk b, and by none before it
            top = max(top, reach[b])
            end = min(stop, top)
            if end > start:
                sum_and_kick_range(start, end, b, c, fbuf, tbuf, force, torque, v, omega,
                                   mass, inertia, h, g)
                start = end
        sum_and_kick_range(start, stop, c, c, fbuf, tbuf, force, torque, v, omega, mass,
                           inertia, h, g)


@njit(cache=True)
def add_chunks_and_kick(fbuf, tbuf, row_edges, reach, force, torque, v, omega, mass, inertia,
                        h, g):
    """force (n, dim) = the chunk buffers summed in chunk order, likewise torque (n, 3), and
    the buffers reset for the next evaluation: to zero, except that each row's owner chunk
    (chunk c owns rows row_edges[c]..row_edges[c + 1] - 1, ``chunk_rows``) gets m g for the
    acceleration g (3,) [m/s^2] (zeros: none), the body force that evaluation would add
    first (``Simulation`` skips its gravity provider then). reach (nchunks,): chunk c's
    buffer is zero on rows >= reach[c] (``chunk_reach``; n: anywhere). If h != 0, the
    closing half kick in the same pass, from the predictor that ``integrate.advance`` left
    in v and omega: v += h (F - F_old)/m, omega += h (T - T_old)/I, with F_old and T_old
    the force and torque arrays on entry."""
    sum_rows(0, force.shape[0], row_edges, reach, fbuf, tbuf, force, torque, v, omega, mass,
             inertia, h, g)


@njit(cache=True, parallel=True)
def add_chunks_and_kick_parallel(fbuf, tbuf, row_edges, reach, force, torque, v, omega, mass,
                                 inertia, h, g):
    """``add_chunks_and_kick`` on threads, one equal range of rows each (not the chunks'
    rows, which hold equal contact work rather than equal rows): the same numbers (each
    particle independent, chunk order kept)."""
    n, nparts = force.shape[0], fbuf.shape[0]
    for k in prange(nparts):
        sum_rows(k * n // nparts, (k + 1) * n // nparts, row_edges, reach, fbuf, tbuf, force,
                 torque, v, omega, mass, inertia, h, g)


#: A chunk's work per list entry and per particle row. The chunks' rows bound only the
#: contact loop's work, 17-19 ns per pair or wall candidate (N = 1e4 and 1e5,
#: docs/performance.md): the per-row passes (``advance_parallel``, the buffer sum) split
#: the rows equally among the threads instead. A row's small weight splits the rows evenly
#: where nothing is listed. Integers, so the running sums are exact.
ENTRY_WORK, ROW_WORK = 16, 1


def chunk_rows(pairs: np.ndarray, npairs: int, wall_pairs: np.ndarray, nwall: int, n: int,
               nchunks: int) -> np.ndarray:
    """Row edges (nchunks + 1,) of the chunks: contiguous particle ranges with about equal
    work, ``ENTRY_WORK`` for each pair (at its lower row) and wall candidate (at its
    particle), ``ROW_WORK`` per row (equal row counts where nothing is listed)."""
    low = np.minimum(pairs[:npairs, 0], pairs[:npairs, 1])
    entries = np.bincount(low, minlength=n) + np.bincount(wall_pairs[:nwall, 0], minlength=n)
    cum = np.cumsum(ENTRY_WORK * entries + ROW_WORK)
    total = int(cum[-1]) if n else 0
    inner = np.searchsorted(cum, total * np.arange(1, nchunks) // nchunks, side="right")
    return np.concatenate(([0], inner, [n])).astype(np.int64)


def chunk_bounds(pairs: np.ndarray, npairs: int, row_edges: np.ndarray,
                 by_first: bool = False) -> np.ndarray:
    """List ranges per chunk: chunk c takes the entries whose lower row index (or first row,
    for wall candidates) lies in its rows, row_edges[c]..row_edges[c + 1] - 1."""
    low = pairs[:npairs, 0] if by_first else np.minimum(pairs[:npairs, 0], pairs[:npairs, 1])
    return np.searchsorted(low, row_edges).astype(np.int64)


def chunk_reach(pairs: np.ndarray, chunk_start: np.ndarray, row_edges: np.ndarray) -> np.ndarray:
    """(nchunks,) one past the highest particle row each chunk's pairs touch, at least its
    own range's end: the chunk's buffer is zero on the rows from there on."""
    nchunks = chunk_start.shape[0] - 1
    reach = row_edges[1:].copy()
    for c in range(nchunks):
        a, b = chunk_start[c], chunk_start[c + 1]
        if b > a:
            reach[c] = max(reach[c], int(pairs[a:b].max()) + 1)
    return reach.astype(np.int64)
