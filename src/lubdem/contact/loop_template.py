"""The contact loop, compiled with the dispatch to the registered models' laws.

Not imported as it stands: ``contact.generate`` writes this file's text after a dispatch
generated from the registry (``pair_law``, the per-model vectorised block loops, the history
and parameter layouts) into one module in the kernel cache, named by the hash of every source it
includes, and the loop is compiled from there. So a loop compiled for one set of models is
never loaded for another, and any change to a law compiles it afresh.

Names it takes from the generated part: ``pair_law``, ``block_common_laws``,
``block_common_wall_laws``, ``param_row``, ``block_history``, ``gather_history``,
``store_history``, ``stored_history``, ``write_history``, ``ZERO_HISTORY``, ``NSCRATCH``.
"""
# ruff: noqa: F821 (the generated dispatch above this text defines those names)

import numpy as np
from numba import njit, prange

from lubdem.forces import (_CX, _CY, _CZ, _DVX, _DVY, _DVZ, _DX, _DY, _DZ, _EEL, _ELD, _ELF,
                           _FX, _FY, _FZ, _LI, _LJ, _MI, _MJ, _OIX, _OIY, _OIZ, _OJX, _OJY,
                           _OJZ, _OK, _REACH2, _RI, _RJ, _WGAP, _WH, _WL, _WM, _WNX, _WNY,
                           _WNZ, _WR, _WVN, _WVTX, _WVTY, _WVTZ, BLOCK, FMA, Scatter,
                           add_to_row, add_wall_load, block_d2, block_kinematics,
                           block_wall_kinematics, carry_mesh_history, entry_types,
                           force_and_lever_cross, loop_geometry)
from lubdem.walls.geometry import wall_contact, wall_point_velocity

#: An entry is dropped from a block when its squared distance exceeds its squared reach (or
#: film band) by this factor: far beyond the rounding of the law's own test.
KEEP_MARGIN = 1.0 + 1e-9


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def store_common_result(S, b, diag, in_reach, r, ok, nx, ny, nz):
    """A law's common-path result r (``model.LawResult``, its history padded) for scratch
    column b into the output rows of S: none beyond the reach (and a cleared history).
    Energies only with diag."""
    fn, ftx, fty, ftz, s = r.fn, r.ftx, r.fty, r.ftz, r.history
    e_el, l_d, l_f = r.elastic_energy, r.dashpot_loss, r.friction_loss
    if not in_reach:
        fn = ftx = fty = ftz = e_el = l_d = l_f = 0.0
        s = ZERO_HISTORY
        ok = True
    fx, fy, fz, cx, cy, cz = force_and_lever_cross(fn, ftx, fty, ftz, nx, ny, nz)
    S[_FX * BLOCK + b] = fx
    S[_FY * BLOCK + b] = fy
    S[_FZ * BLOCK + b] = fz
    S[_CX * BLOCK + b] = cx
    S[_CY * BLOCK + b] = cy
    S[_CZ * BLOCK + b] = cz
    store_history(S, b, s)
    S[_OK * BLOCK + b] = 1.0 if ok else 0.0
    if diag is not None:
        S[_EEL * BLOCK + b] = e_el
        S[_ELD * BLOCK + b] = l_d
        S[_ELF * BLOCK + b] = l_f


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def full_law_result(in_reach, model, dt, p, s, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff,
                    m_eff):
    """``forces.Scatter`` of one pair or wall candidate from the full law ``pair_law``; none
    beyond the reach."""
    if not in_reach:
        return Scatter(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ZERO_HISTORY, 0.0, 0.0, 0.0)
    r = pair_law(model, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s)
    fx, fy, fz, cx, cy, cz = force_and_lever_cross(r.fn, r.ftx, r.fty, r.ftz, nx, ny, nz)
    return Scatter(fx, fy, fz, cx, cy, cz, r.history, r.elastic_energy, r.dashpot_loss,
                   r.friction_loss)


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def block_full_law(S, b, model, dt, p, s):
    """``full_law_result`` for the pair in scratch column b; its lever arms into S (where no
    common path ran over the block, nothing else sets them)."""
    h, nx, ny, nz, vn, vtx, vty, vtz, li, lj, r_eff, m_eff = block_kinematics(S, b)
    S[_LI * BLOCK + b] = li
    S[_LJ * BLOCK + b] = lj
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
    """``forces.Scatter`` as the common path left it in column b (the energies are
    meaningful only with the bookkeeping on)."""
    return Scatter(S[_FX * BLOCK + b], S[_FY * BLOCK + b], S[_FZ * BLOCK + b],
                   S[_CX * BLOCK + b], S[_CY * BLOCK + b], S[_CZ * BLOCK + b],
                   stored_history(S, b), S[_EEL * BLOCK + b], S[_ELD * BLOCK + b],
                   S[_ELF * BLOCK + b])


@njit(cache=True, inline="always", error_model="numpy", fastmath=FMA)
def entry_result(S, b, entries, k, first_types, second_types, model, params, ntypes, dt,
                 wall):
    """``forces.Scatter`` of list entry k in scratch column b: as the common path left it,
    or from the full law of its pair type (``wall``, a constant: a wall candidate)."""
    if S[_OK * BLOCK + b] != 0.0:
        return stored_result(S, b)
    ti, tj = entry_types(entries, k, first_types, second_types)
    p = param_row(params, ti * ntypes + tj)
    if wall:
        return block_full_wall_law(S, b, model[ti, tj], dt, p, block_history(S, b))
    return block_full_law(S, b, model[ti, tj], dt, p, block_history(S, b))


@njit(cache=True, inline="always")
def add_energies(sums, res):
    return (sums[0] + res.elastic_energy, sums[1] + res.dashpot_loss,
            sums[2] + res.friction_loss)


@njit(cache=True, parallel=True, error_model="numpy", fastmath=FMA)
def contact_forces(x, v, omega, radius, mass, ptype, pairs, chunk_start, wall_pairs,
                   wall_chunk_start, wall_kind, wall_geom, wall_topo, wall_vstart, wall_vtris,
                   has_mesh, wall_body, wall_type,
                   body_velocity, body_omega, body_center, model, params, gap_range, box_len,
                   dt, hist, wall_hist, fbuf, tbuf, wall_load, diag, film_list,
                   wall_film_list, film_count, film_low, film_high):
    """Accumulate contact forces into fbuf/tbuf (nchunks, n, 3) and diagnostics (nchunks,
    NDIAG; the lubrication term 0: the film pass books it).

    The buffers must hold zeros, or forces to add to, on entry: ``add_chunks_and_kick``
    leaves them zeroed after summing them (each row's owner chunk holding its next m g).

    With ``diag=None`` Numba prunes the energy bookkeeping at compile time, and the laws'
    energy outputs are never computed (about 10 % of a step in a dense bed).

    Pairs go in blocks of BLOCK, in three passes over each: gather the particle data of the
    next BLOCK pairs within reach (or near a film's band; the others get their history
    cleared and nothing else) into a scratch table; evaluate every pair's law on its common
    path in one vectorised loop (``block_common_laws``); then, in list order, evaluate the
    full law for the pairs off that path and scatter forces, torques and history. The
    common path computes the same expressions as the full law, so the results do not
    depend on which path a pair took. Which listed pairs beyond reach a block skipped does
    not matter either: a block's members, hence where a particle's run of pairs is split
    between two flushes, depend only on the positions.
    Wall candidates go the same way after the chunk's pairs.

    x, v (n, dim); omega (n, 3); radius, mass (n,); ptype (n,); pairs (cap, 2) with
    chunk_start (nchunks + 1,) the pair ranges of each chunk; wall_pairs (capw, 2) the
    (particle, wall element) candidates with wall_chunk_start; the elements (kinds, rows
    (ne, NG), meshes' topology, bodies, material types; ``has_mesh``: whether any is a mesh
    triangle) and their bodies' velocities, angular velocities and centres (nb, 3) at the
    current time (``walls.WallsAt``); wall_load (nchunks, nb, ``WALL_LOAD``) gets the force
    and torque on each body and the power it delivers (``forces.add_wall_load``), from zero;
    model (nt, nt) the solid model's id, gap_range (nt, nt) and params (nt * nt, PARAM_SLOTS)
    per pair type (row ti * nt + tj); box_len (3,) periodic lengths; dt [s]; hist (cap,
    HIST_SIZE) pair history; wall_hist (capw, HIST_SIZE) particle-wall history (the law's
    slots, written back; the film's last slot set to 0 for the film pass).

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
        wall_load[c, :, :] = 0.0
        sums = (0.0, 0.0, 0.0)  # elastic energy, dashpot and friction losses of this chunk
        films = 0  # entries of this chunk near a film's band (film_list)
        # One flat table with rows BLOCK apart: the vectoriser then sees that its rows never
        # overlap, where separate arrays would need run-time alias checks. The law runs over
        # whole blocks; the columns past a short block hold an earlier pair, or ones, so they
        # stay finite (the Python reference, NUMBA_DISABLE_JIT, raises on 1 / 0).
        S = np.ones(NSCRATCH * BLOCK)
        kept = np.empty(BLOCK, np.uintp)  # the list entry in each column of the block
        k = np.uintp(chunk_start[c])
        kend = np.uintp(chunk_start[c + 1])
        while k < kend:
            # A block holds the next BLOCK entries within reach (or near a film's band):
            # one beyond it is dropped after its distance test, its history cleared,
            # so the gathers, the law and the scatter cost what the touching pairs cost.
            # (A flowing bed lists 20-65 times more pairs than touch.)
            m = 0
            uniform = True  # all of the first pair's type: the law's common path applies
            t0i = t0j = np.uintp(0)
            while k < kend and m < BLOCK:
                i = np.uintp(pairs[k, 0])
                j = np.uintp(pairs[k, 1])
                dx = x[j, 0] - x[i, 0]
                dy = x[j, 1] - x[i, 1]
                dz = (x[j, zc] - x[i, zc]) * zf
                if periodic:
                    dx -= lx * np.rint(dx * ix)
                    dy -= ly * np.rint(dy * iy)
                    dz -= lz * np.rint(dz * iz)
                ri = radius[i]
                rj = radius[j]
                ti = np.uintp(ptype[i])
                tj = np.uintp(ptype[j])
                reach = ri + rj + gap_range[ti, tj]
                keep2 = reach * reach
                if film_list.shape[0]:
                    band = ri + rj + film_high
                    keep2 = max(keep2, band * band)
                # The law's own reach test decides; the margin only keeps its rounding (it
                # may contract this sum differently) from dropping an entry it would take.
                if dx * dx + dy * dy + dz * dz >= keep2 * KEEP_MARGIN:
                    write_history(hist, k, ZERO_HISTORY)
                    k += np.uintp(1)
                    continue
                b = m
                kept[b] = k
                if b == 0:
                    t0i, t0j = ti, tj
                uniform = uniform and ti == t0i and tj == t0j
                S[_DX * BLOCK + b] = dx
                S[_DY * BLOCK + b] = dy
                S[_DZ * BLOCK + b] = dz
                S[_RI * BLOCK + b] = ri
                S[_RJ * BLOCK + b] = rj
                S[_REACH2 * BLOCK + b] = reach * reach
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
                m += 1
                k += np.uintp(1)
            if m == 0:
                break
            if uniform:
                block_common_laws(S, model[t0i, t0j], param_row(params, t0i * ntypes + t0j),
                                  dt, diag)
            else:  # pairs of several types: the full law for each
                S[_OK * BLOCK:(_OK + 1) * BLOCK] = 0.0
            # The force and torque on i are summed over its run of consecutive pairs and
            # added to its row once: fewer stores (about three pairs per row in a settled
            # bed), 4 % off the loop at N = 1e5.
            ci = np.uintp(pairs[kept[0], 0])
            fix = fiy = fiz = tix = tiy = tiz = 0.0
            for b in range(m):
                kb = kept[b]
                i = np.uintp(pairs[kb, 0])
                j = np.uintp(pairs[kb, 1])
                if i != ci:
                    add_to_row(fb, ci, fix, fiy, fiz)
                    add_to_row(tb, ci, tix, tiy, tiz)
                    fix = fiy = fiz = tix = tiy = tiz = 0.0
                    ci = i
                res = entry_result(S, b, pairs, kb, ptype, ptype, model, params, ntypes, dt,
                                   False)
                fx, fy, fz, cx, cy, cz = res.fx, res.fy, res.fz, res.cx, res.cy, res.cz
                if diag is not None:
                    sums = add_energies(sums, res)
                write_history(hist, kb, res.history)
                li = S[_LI * BLOCK + b]
                lj = S[_LJ * BLOCK + b]
                if film_list.shape[0]:
                    h = 2.0 * (li - S[_RI * BLOCK + b])
                    if film_low < h < film_high:
                        film_list[chunk_start[c] + films] = kb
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
        # Wall candidates of this chunk's particles, in blocks likewise; a contact that has
        # passed from one mesh triangle to the next takes its history along first.
        if has_mesh:
            carry_mesh_history(x, radius, ptype, wall_pairs, wall_chunk_start[c],
                               wall_chunk_start[c + 1], wall_kind, wall_geom, wall_topo,
                               wall_vstart, wall_vtris, wall_body, wall_type, gap_range,
                               wall_hist, wall_hist.shape[1] - 1)
        kw = np.uintp(wall_chunk_start[c])
        kwend = np.uintp(wall_chunk_start[c + 1])
        while kw < kwend:
            m = 0  # as for pairs: a block holds the candidates within reach or a film's band
            uniform = True
            t0i = t0w = np.uintp(0)
            while kw < kwend and m < BLOCK:
                i = np.uintp(wall_pairs[kw, 0])
                w = np.uintp(wall_pairs[kw, 1])
                ti = np.uintp(ptype[i])
                tw = np.uintp(wall_type[w])
                gap = gap_range[ti, tw]
                xi, yi, zi = x[i, 0], x[i, 1], x[i, zc] * zf
                dist, nx, ny, nz = wall_contact(wall_kind[w], wall_geom, wall_topo, wall_vstart,
                                                wall_vtris, w, xi, yi, zi, radius[i] + gap)
                h = dist - radius[i]
                # (the same tests as the law's reach and the film listing below: exact)
                if not (h < gap or (wall_film_list.shape[0] > 0 and film_low < h < film_high)):
                    write_history(wall_hist, kw, ZERO_HISTORY)
                    kw += np.uintp(1)
                    continue
                b = m
                kept[b] = kw
                if b == 0:
                    t0i, t0w = ti, tw
                uniform = uniform and ti == t0i and tw == t0w
                l = dist if dist != np.inf else 0.0  # (no contact: keep the sums finite)
                wvx, wvy, wvz = wall_point_velocity(wall_body[w], body_velocity, body_omega,
                                                    body_center, xi + l * nx, yi + l * ny,
                                                    zi + l * nz)
                rvx = v[i, 0] - wvx + l * (omega[i, 1] * nz - omega[i, 2] * ny)
                rvy = v[i, 1] - wvy + l * (omega[i, 2] * nx - omega[i, 0] * nz)
                rvz = v[i, zc] * zf - wvz + l * (omega[i, 0] * ny - omega[i, 1] * nx)
                vn = rvx * nx + rvy * ny + rvz * nz
                S[_WH * BLOCK + b] = h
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
                S[_WGAP * BLOCK + b] = gap
                gather_history(S, b, wall_hist, kw)
                m += 1
                kw += np.uintp(1)
            if m == 0:
                break
            if uniform:
                block_common_wall_laws(S, model[t0i, t0w], param_row(params, t0i * ntypes + t0w),
                                       dt, diag)
            else:
                S[_OK * BLOCK:(_OK + 1) * BLOCK] = 0.0
            for b in range(m):
                kb = kept[b]
                i = np.uintp(wall_pairs[kb, 0])
                res = entry_result(S, b, wall_pairs, kb, ptype, wall_type, model, params,
                                   ntypes, dt, True)
                fx, fy, fz, cx, cy, cz = res.fx, res.fy, res.fz, res.cx, res.cy, res.cz
                if diag is not None:
                    sums = add_energies(sums, res)
                write_history(wall_hist, kb, res.history)
                if wall_film_list.shape[0]:
                    h = S[_WH * BLOCK + b]
                    if film_low < h < film_high:
                        wall_film_list[wall_chunk_start[c] + films] = kb
                        films += 1
                fb[i, 0] += fx
                fb[i, 1] += fy
                fb[i, 2] += fz
                l = S[_WL * BLOCK + b]
                tb[i, 0] += l * cx
                tb[i, 1] += l * cy
                tb[i, 2] += l * cz
                add_wall_load(wall_load[c], wall_body[wall_pairs[kb, 1]], body_velocity,
                              body_omega, body_center, x[i, 0] + l * S[_WNX * BLOCK + b],
                              x[i, 1] + l * S[_WNY * BLOCK + b],
                              x[i, zc] * zf + l * S[_WNZ * BLOCK + b], fx, fy, fz)
        if wall_film_list.shape[0]:
            film_count[c, 1] = films
        if diag is not None:  # (the films' loss is the film pass's: lubdem.film)
            diag[c, 0] = sums[0]
            diag[c, 1] = sums[1]
            diag[c, 2] = 0.0
            diag[c, 3] = sums[2]


