"""The generic contact loop: geometry, relative velocity and scatter around a model's pair law.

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

import numpy as np
from numba import njit, prange

from lubdem.contact.dispatch import FILM_SLOT, pair_law, pair_law_common, param_row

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


#: Pairs per block of the contact loop. The scratch of a block (NSCRATCH * BLOCK doubles,
#: 20 KiB) stays in L1.
BLOCK = 64

# Scratch rows of a block. Gathered per pair: separation x_j - x_i, radii, squared reach,
# relative velocity v_i - v_j, spins, masses, history slots 0-3. Written by the vectorised
# law: force on i, n x f_t, lever arms, new history, film impulse, ok flag, energies.
(_DX, _DY, _DZ, _RI, _RJ, _REACH2, _DVX, _DVY, _DVZ, _OIX, _OIY, _OIZ, _OJX, _OJY, _OJZ,
 _MI, _MJ, _H0, _H1, _H2, _H3,
 _FX, _FY, _FZ, _CX, _CY, _CZ, _LI, _LJ, _S0, _S1, _S2, _S3, _JF, _OK,
 _EEL, _ELD, _ELL, _ELF, NSCRATCH) = range(40)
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
def block_history(S, b):
    return (S[_H0 * BLOCK + b], S[_H1 * BLOCK + b], S[_H2 * BLOCK + b], S[_H3 * BLOCK + b])


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def force_and_lever_cross(fn, ftx, fty, ftz, nx, ny, nz):
    """(fx, fy, fz, cx, cy, cz): the force on i, -f_n n + f_t, and n x f_t, whose product
    with a lever arm is that body's torque."""
    return (-fn * nx + ftx, -fn * ny + fty, -fn * nz + ftz, ny * ftz - nz * fty,
            nz * ftx - nx * ftz, nx * fty - ny * ftx)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def store_common_law(S, b, model, p, dt, diag, in_reach, h, nx, ny, nz, vn, vtx, vty, vtz,
                     r_eff, m_eff):
    """The law's common path (``pair_law_common``) for scratch column b, its results into the
    output rows of S: none beyond the reach (and a cleared history). Energies only with
    diag."""
    fn, ftx, fty, ftz, e_el, l_d, l_l, l_f, s, j_film, ok = pair_law_common(
        model, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, block_history(S, b))
    if not in_reach:
        fn = ftx = fty = ftz = e_el = l_d = l_l = l_f = j_film = 0.0
        s = (0.0, 0.0, 0.0, 0.0)
        ok = True
    fx, fy, fz, cx, cy, cz = force_and_lever_cross(fn, ftx, fty, ftz, nx, ny, nz)
    S[_FX * BLOCK + b] = fx
    S[_FY * BLOCK + b] = fy
    S[_FZ * BLOCK + b] = fz
    S[_CX * BLOCK + b] = cx
    S[_CY * BLOCK + b] = cy
    S[_CZ * BLOCK + b] = cz
    S[_S0 * BLOCK + b] = s[0]
    S[_S1 * BLOCK + b] = s[1]
    S[_S2 * BLOCK + b] = s[2]
    S[_S3 * BLOCK + b] = s[3]
    S[_JF * BLOCK + b] = j_film
    S[_OK * BLOCK + b] = 1.0 if ok else 0.0
    if diag is not None:
        S[_EEL * BLOCK + b] = e_el
        S[_ELD * BLOCK + b] = l_d
        S[_ELL * BLOCK + b] = l_l
        S[_ELF * BLOCK + b] = l_f


@njit(cache=True, error_model="numpy", fastmath=FMA)
def block_common_laws(S, model, p, dt, diag):
    """Every pair of a block, all of one pair type (model id and parameter tuple p), on its
    law's common path (``store_common_law``), as one loop without branches that the compiler
    vectorises (per-pair parameter rows would need gathers, which defeat it)."""
    for b in range(BLOCK):
        h, nx, ny, nz, vn, vtx, vty, vtz, li, lj, r_eff, m_eff = block_kinematics(S, b)
        S[_LI * BLOCK + b] = li
        S[_LJ * BLOCK + b] = lj
        store_common_law(S, b, model, p, dt, diag,
                         block_d2(S, b) < S[_REACH2 * BLOCK + b],
                         h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def block_wall_kinematics(S, b):
    """(h, nx, ny, nz, vn, vtx, vty, vtz, r, m) of the wall candidate in column b."""
    return (S[_WH * BLOCK + b], S[_WNX * BLOCK + b], S[_WNY * BLOCK + b],
            S[_WNZ * BLOCK + b], S[_WVN * BLOCK + b], S[_WVTX * BLOCK + b],
            S[_WVTY * BLOCK + b], S[_WVTZ * BLOCK + b], S[_WR * BLOCK + b],
            S[_WM * BLOCK + b])


@njit(cache=True, error_model="numpy", fastmath=FMA)
def block_common_wall_laws(S, model, p, dt, diag):
    """``block_common_laws`` for a block of particle-wall candidates (a wall is the second
    body: r_eff and m_eff are the particle's radius and mass)."""
    for b in range(BLOCK):
        h, nx, ny, nz, vn, vtx, vty, vtz, r, m = block_wall_kinematics(S, b)
        store_common_law(S, b, model, p, dt, diag, h < S[_WGAP * BLOCK + b],
                         h, nx, ny, nz, vn, vtx, vty, vtz, r, m)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def full_law_result(in_reach, model, dt, p, s, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff,
                    m_eff):
    """(fx, fy, fz, cx, cy, cz, s_new, j_film, e_el, l_d, l_l, l_f) of one pair or wall
    candidate from the full law ``pair_law``: ``stored_result``'s layout; none beyond the
    reach."""
    if not in_reach:
        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0), 0.0, 0.0, 0.0, 0.0, 0.0)
    fn, ftx, fty, ftz, e_el, l_d, l_l, l_f, s_new, j_film = pair_law(
        model, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s)
    return force_and_lever_cross(fn, ftx, fty, ftz, nx, ny, nz) + (
        s_new, j_film, e_el, l_d, l_l, l_f)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def block_full_law(S, b, model, dt, p, s):
    """``full_law_result`` for the pair in scratch column b."""
    h, nx, ny, nz, vn, vtx, vty, vtz, li, lj, r_eff, m_eff = block_kinematics(S, b)
    return full_law_result(block_d2(S, b) < S[_REACH2 * BLOCK + b], model, dt, p, s,
                           h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def block_full_wall_law(S, b, model, dt, p, s):
    """``full_law_result`` for the wall candidate in column b."""
    h, nx, ny, nz, vn, vtx, vty, vtz, r, m = block_wall_kinematics(S, b)
    return full_law_result(h < S[_WGAP * BLOCK + b], model, dt, p, s,
                           h, nx, ny, nz, vn, vtx, vty, vtz, r, m)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def stored_result(S, b):
    """``block_full_law``'s outputs as the common path left them in column b (the energies
    are meaningful only with the bookkeeping on)."""
    return (S[_FX * BLOCK + b], S[_FY * BLOCK + b], S[_FZ * BLOCK + b], S[_CX * BLOCK + b],
            S[_CY * BLOCK + b], S[_CZ * BLOCK + b],
            (S[_S0 * BLOCK + b], S[_S1 * BLOCK + b], S[_S2 * BLOCK + b], S[_S3 * BLOCK + b]),
            S[_JF * BLOCK + b], S[_EEL * BLOCK + b], S[_ELD * BLOCK + b], S[_ELL * BLOCK + b],
            S[_ELF * BLOCK + b])


@njit(cache=True, inline="always", error_model="numpy")
def gather_history(S, b, hist, k):
    """History slots 0-3 of list entry k into scratch column b."""
    S[_H0 * BLOCK + b] = hist[k, 0]
    S[_H1 * BLOCK + b] = hist[k, 1]
    S[_H2 * BLOCK + b] = hist[k, 2]
    S[_H3 * BLOCK + b] = hist[k, 3]


@njit(cache=True, inline="always", error_model="numpy")
def write_history(hist, k, s, j_film):
    hist[k, 0] = s[0]
    hist[k, 1] = s[1]
    hist[k, 2] = s[2]
    hist[k, 3] = s[3]
    hist[k, FILM_SLOT] = j_film


@njit(cache=True, inline="always")
def entry_types(entries, k, first_types, second_types):
    """(type of the first body, type of the second) of list entry k: for a pair both from
    the particle types, for a wall candidate the particle's and the wall's."""
    return (np.uintp(first_types[np.uintp(entries[k, 0])]),
            np.uintp(second_types[np.uintp(entries[k, 1])]))


@njit(cache=True, inline="always")
def add_to_row(buf, i, ax, ay, az):
    buf[i, 0] += ax
    buf[i, 1] += ay
    buf[i, 2] += az


@njit(cache=True, parallel=True, error_model="numpy", fastmath=FMA)
def contact_forces(x, v, omega, radius, mass, ptype, pairs, chunk_start, wall_pairs,
                   wall_chunk_start, wall_point, wall_normal, wall_velocity, wall_type, model,
                   params, gap_range, box_len, dt, hist, wall_hist, fbuf, tbuf, diag,
                   film_list, wall_film_list, film_count, film_low, film_high):
    """Accumulate contact forces into fbuf/tbuf (nchunks, n, 3) and diagnostics (nchunks, 4).

    The buffers must hold zeros, or forces to add to, on entry: ``add_chunks_and_kick``
    leaves them zeroed after summing them (each row's owner chunk holding its next m g).

    With ``diag=None`` Numba prunes the energy bookkeeping at compile time, and the laws'
    energy outputs are never computed (about 10 % of a step in a dense bed).

    Pairs go in blocks of BLOCK, in three passes over each: gather the pairs' particle data
    into a scratch table; evaluate every pair's law on its common path in one vectorised loop
    (``block_common_laws``); then, in list order, evaluate the full law for the pairs off that
    path and scatter forces, torques and history. The common path computes the same
    expressions as the full law, so the results do not depend on which path a pair took.
    Wall candidates go the same way after the chunk's pairs.

    x, v (n, dim); omega (n, 3); radius, mass (n,); ptype (n,); pairs (cap, 2) with
    chunk_start (nchunks + 1,) the pair ranges of each chunk; wall_pairs (capw, 2) the
    (particle, wall) candidates with wall_chunk_start; walls as (w, 3) arrays at the current
    time; model, gap_range (nt, nt) and params (nt * nt, PARAM_SLOTS) per pair type (row
    ti * nt + tj); box_len (3,) periodic lengths; dt [s];
    hist (cap, H) pair history; wall_hist (capw, H) particle-wall history.

    film_list (cap,) and wall_film_list (capw,), or empty where no model has a film: the
    entries whose gap h lies in (film_low, film_high) [m], listed by each chunk c from its
    first entry (chunk_start[c], wall_chunk_start[c]) on, their numbers in film_count
    (nchunks, 2); the film pass (``lubdem.film``) visits only those.
    """
    n, dim = x.shape
    nchunks = fbuf.shape[0]
    ntypes = np.uintp(model.shape[0])
    # Branch-free 2D/3D and periodicity inside the loops: in 2D the z terms read column 1 and
    # are weighted by zf = 0; a non-periodic axis has inv_len = 0, which makes its minimum-image
    # shift exactly zero.
    zc, zf, lx, ly, lz, ix, iy, iz = loop_geometry(dim, box_len)
    periodic = lx > 0.0 or ly > 0.0 or lz > 0.0
    for c in prange(nchunks):
        fb = fbuf[c]
        tb = tbuf[c]
        sums = (0.0, 0.0, 0.0, 0.0)  # the DIAG_NAMES terms of this chunk
        films = 0  # entries of this chunk near a film's band (film_list)
        # One flat table with rows BLOCK apart: the vectoriser then sees that its rows never
        # overlap, where separate arrays would need run-time alias checks. The law runs over
        # whole blocks; the columns past a short block hold an earlier pair, or ones, so they
        # stay finite (the Python reference, NUMBA_DISABLE_JIT, raises on 1 / 0).
        S = np.ones(NSCRATCH * BLOCK)
        for k0 in range(chunk_start[c], chunk_start[c + 1], BLOCK):
            m = min(BLOCK, chunk_start[c + 1] - k0)
            uniform = True  # all of the first pair's type: the law's common path applies
            t0i, t0j = entry_types(pairs, np.uintp(k0), ptype, ptype)
            for b in range(m):
                # Unsigned rows: a signed index costs a negative-index wrap (shift, mask, add)
                # on every array access.
                k = np.uintp(k0 + b)
                i = np.uintp(pairs[k, 0])
                j = np.uintp(pairs[k, 1])
                dx = x[j, 0] - x[i, 0]
                dy = x[j, 1] - x[i, 1]
                dz = (x[j, zc] - x[i, zc]) * zf
                if periodic:
                    dx -= lx * np.rint(dx * ix)
                    dy -= ly * np.rint(dy * iy)
                    dz -= lz * np.rint(dz * iz)
                S[_DX * BLOCK + b] = dx
                S[_DY * BLOCK + b] = dy
                S[_DZ * BLOCK + b] = dz
                ri = radius[i]
                rj = radius[j]
                ti = np.uintp(ptype[i])
                tj = np.uintp(ptype[j])
                reach = ri + rj + gap_range[ti, tj]
                S[_RI * BLOCK + b] = ri
                S[_RJ * BLOCK + b] = rj
                S[_REACH2 * BLOCK + b] = reach * reach
                uniform = uniform and ti == t0i and tj == t0j
                S[_DVX * BLOCK + b] = v[i, 0] - v[j, 0]
                S[_DVY * BLOCK + b] = v[i, 1] - v[j, 1]
                S[_DVZ * BLOCK + b] = (v[i, zc] - v[j, zc]) * zf
                S[_OIX * BLOCK + b] = omega[i, 0]
                S[_OIY * BLOCK + b] = omega[i, 1]
                S[_OIZ * BLOCK + b] = omega[i, 2]
                S[_OJX * BLOCK + b] = omega[j, 0]
                S[_OJY * BLOCK + b] = omega[j, 1]
                S[_OJZ * BLOCK + b] = omega[j, 2]
                S[_MI * BLOCK + b] = mass[i]
                S[_MJ * BLOCK + b] = mass[j]
                gather_history(S, b, hist, k)
            if uniform:
                block_common_laws(S, model[t0i, t0j], param_row(params, t0i * ntypes + t0j),
                                  dt, diag)
            else:  # pairs of several types: the full law for each
                S[_OK * BLOCK:(_OK + 1) * BLOCK] = 0.0
            # The force and torque on i are summed over its run of consecutive pairs and
            # added to its row once: fewer stores (about three pairs per row in a settled
            # bed), 4 % off the loop at N = 1e5.
            ci = np.uintp(pairs[np.uintp(k0), 0])
            fix = fiy = fiz = tix = tiy = tiz = 0.0
            for b in range(m):
                k = np.uintp(k0 + b)
                i = np.uintp(pairs[k, 0])
                j = np.uintp(pairs[k, 1])
                if i != ci:
                    add_to_row(fb, ci, fix, fiy, fiz)
                    add_to_row(tb, ci, tix, tiy, tiz)
                    fix = fiy = fiz = tix = tiy = tiz = 0.0
                    ci = i
                if S[_OK * BLOCK + b] != 0.0:
                    res = stored_result(S, b)
                else:
                    ti, tj = entry_types(pairs, k, ptype, ptype)
                    res = block_full_law(S, b, model[ti, tj], dt,
                                         param_row(params, ti * ntypes + tj),
                                         block_history(S, b) + (hist[k, FILM_SLOT],))
                fx, fy, fz, cx, cy, cz, s, j_film, e_el, p_d, p_l, p_f = res
                if diag is not None:
                    sums = (sums[0] + e_el, sums[1] + p_d, sums[2] + p_l, sums[3] + p_f)
                write_history(hist, k, s, j_film)
                li = S[_LI * BLOCK + b]
                lj = S[_LJ * BLOCK + b]
                if film_list.shape[0]:
                    h = 2.0 * (li - S[_RI * BLOCK + b])
                    if film_low < h < film_high:
                        film_list[chunk_start[c] + films] = k
                        films += 1
                fix += fx
                fiy += fy
                fiz += fz
                fb[j, 0] -= fx
                fb[j, 1] -= fy
                fb[j, 2] -= fz
                tix += li * cx
                tiy += li * cy
                tiz += li * cz
                tb[j, 0] += lj * cx
                tb[j, 1] += lj * cy
                tb[j, 2] += lj * cz
            add_to_row(fb, ci, fix, fiy, fiz)
            add_to_row(tb, ci, tix, tiy, tiz)
        if film_list.shape[0]:
            film_count[c, 0] = films
            films = 0
        # Wall candidates of this chunk's particles, in blocks likewise.
        for k0 in range(wall_chunk_start[c], wall_chunk_start[c + 1], BLOCK):
            m = min(BLOCK, wall_chunk_start[c + 1] - k0)
            uniform = True
            t0i, t0w = entry_types(wall_pairs, np.uintp(k0), ptype, wall_type)
            for b in range(m):
                kw = np.uintp(k0 + b)
                i = np.uintp(wall_pairs[kw, 0])
                w = np.uintp(wall_pairs[kw, 1])
                ti = np.uintp(ptype[i])
                tw = np.uintp(wall_type[w])
                px = x[i, 0] - wall_point[w, 0]
                py = x[i, 1] - wall_point[w, 1]
                pz = x[i, zc] * zf - wall_point[w, 2]
                dist = px * wall_normal[w, 0] + py * wall_normal[w, 1] + pz * wall_normal[w, 2]
                nx = -wall_normal[w, 0]
                ny = -wall_normal[w, 1]
                nz = -wall_normal[w, 2]
                l = dist
                rvx = v[i, 0] - wall_velocity[w, 0] + l * (omega[i, 1] * nz - omega[i, 2] * ny)
                rvy = v[i, 1] - wall_velocity[w, 1] + l * (omega[i, 2] * nx - omega[i, 0] * nz)
                rvz = (v[i, zc] * zf - wall_velocity[w, 2]
                       + l * (omega[i, 0] * ny - omega[i, 1] * nx))
                vn = rvx * nx + rvy * ny + rvz * nz
                S[_WH * BLOCK + b] = dist - radius[i]
                S[_WNX * BLOCK + b] = nx
                S[_WNY * BLOCK + b] = ny
                S[_WNZ * BLOCK + b] = nz
                S[_WVN * BLOCK + b] = vn
                S[_WVTX * BLOCK + b] = rvx - vn * nx
                S[_WVTY * BLOCK + b] = rvy - vn * ny
                S[_WVTZ * BLOCK + b] = rvz - vn * nz
                S[_WL * BLOCK + b] = l
                S[_WR * BLOCK + b] = radius[i]
                S[_WM * BLOCK + b] = mass[i]
                S[_WGAP * BLOCK + b] = gap_range[ti, tw]
                uniform = uniform and ti == t0i and tw == t0w
                gather_history(S, b, wall_hist, kw)
            if uniform:
                block_common_wall_laws(S, model[t0i, t0w], param_row(params, t0i * ntypes + t0w),
                                       dt, diag)
            else:
                S[_OK * BLOCK:(_OK + 1) * BLOCK] = 0.0
            for b in range(m):
                kw = np.uintp(k0 + b)
                i = np.uintp(wall_pairs[kw, 0])
                if S[_OK * BLOCK + b] != 0.0:
                    res = stored_result(S, b)
                else:
                    ti, tw = entry_types(wall_pairs, kw, ptype, wall_type)
                    res = block_full_wall_law(S, b, model[ti, tw], dt,
                                              param_row(params, ti * ntypes + tw),
                                              block_history(S, b) + (wall_hist[kw, FILM_SLOT],))
                fx, fy, fz, cx, cy, cz, s, j_film, e_el, p_d, p_l, p_f = res
                if diag is not None:
                    sums = (sums[0] + e_el, sums[1] + p_d, sums[2] + p_l, sums[3] + p_f)
                write_history(wall_hist, kw, s, j_film)
                if wall_film_list.shape[0]:
                    h = S[_WH * BLOCK + b]
                    if film_low < h < film_high:
                        wall_film_list[wall_chunk_start[c] + films] = kw
                        films += 1
                fb[i, 0] += fx
                fb[i, 1] += fy
                fb[i, 2] += fz
                l = S[_WL * BLOCK + b]
                tb[i, 0] += l * cx
                tb[i, 1] += l * cy
                tb[i, 2] += l * cz
        if wall_film_list.shape[0]:
            film_count[c, 1] = films
        if diag is not None:
            for q in range(NDIAG):
                diag[c, q] = sums[q]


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
