"""The generic contact loop: geometry, relative velocity and scatter around a model's pair law.

Pair and wall contacts are evaluated in ``nchunks`` independent chunks, each accumulating into
its own force/torque buffer; the buffers are then summed in chunk order. Pair chunks are split
by the lower row index of the pair (the list is sorted by it), so the order in which forces are
added is fixed by the particle order and the chunk count alone: results are bitwise
reproducible for a given thread count and independent of when the pair list was rebuilt.

Contact geometry (physics.md sec. 1): n = (x_j - x_i)/d points from i to j; gap
h = d - r_i - r_j; the contact point lies mid-gap, at lever arm l_i = r_i + h/2 from i (for a
wall, on the plane, l = distance to the plane). Force on i: -f_n n + f_t; torque on i:
l_i n x f_t, on j: l_j n x f_t.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from lubdem.contact.dispatch import pair_law

#: Diagnostics accumulated per evaluation: elastic energy [J], dashpot, lubrication and
#: friction dissipation rates [W].
DIAG_NAMES = ("elastic_energy", "dashpot_power", "lubrication_power", "friction_power")
NDIAG = 4


@njit(cache=True, parallel=True)
def contact_forces(x, v, omega, radius, mass, ptype, pairs, chunk_start, wall_point, wall_normal,
                   wall_velocity, wall_type, model, params, gap_range, box_len, dt, hist,
                   wall_hist, fbuf, tbuf, diag):
    """Accumulate contact forces into fbuf/tbuf (nchunks, n, 3) and diagnostics (nchunks, 4).

    x, v (n, dim); omega (n, 3); radius, mass (n,); ptype (n,); pairs (cap, 2) with
    chunk_start (nchunks + 1,) the pair ranges of each chunk; walls as (w, 3) arrays at the
    current time; model/params/gap_range per pair type; box_len (3,) periodic lengths;
    dt [s]; hist (cap, H) pair history; wall_hist (n * w, H) particle-wall history.
    """
    n, dim = x.shape
    nchunks = fbuf.shape[0]
    nwall = wall_point.shape[0]
    for c in prange(nchunks):
        for q in range(n):
            for a in range(3):
                fbuf[c, q, a] = 0.0
                tbuf[c, q, a] = 0.0
        for a in range(diag.shape[1]):
            diag[c, a] = 0.0
        for k in range(chunk_start[c], chunk_start[c + 1]):
            i = pairs[k, 0]
            j = pairs[k, 1]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = x[j, 2] - x[i, 2] if dim == 3 else 0.0
            if box_len[0] > 0.0:
                dx -= box_len[0] * np.rint(dx / box_len[0])
            if box_len[1] > 0.0:
                dy -= box_len[1] * np.rint(dy / box_len[1])
            if box_len[2] > 0.0:
                dz -= box_len[2] * np.rint(dz / box_len[2])
            ri = radius[i]
            rj = radius[j]
            ti = ptype[i]
            tj = ptype[j]
            reach = ri + rj + gap_range[ti, tj]
            d2 = dx * dx + dy * dy + dz * dz
            if d2 >= reach * reach:
                for s in range(hist.shape[1]):
                    hist[k, s] = 0.0
                continue
            d = math.sqrt(d2)
            nx = dx / d
            ny = dy / d
            nz = dz / d
            h = d - ri - rj
            li = ri + 0.5 * h
            lj = rj + 0.5 * h
            # Relative velocity of i's contact point with respect to j's.
            wx = li * omega[i, 0] + lj * omega[j, 0]
            wy = li * omega[i, 1] + lj * omega[j, 1]
            wz = li * omega[i, 2] + lj * omega[j, 2]
            rvx = v[i, 0] - v[j, 0] + (wy * nz - wz * ny)
            rvy = v[i, 1] - v[j, 1] + (wz * nx - wx * nz)
            rvz = (v[i, 2] - v[j, 2] if dim == 3 else 0.0) + (wx * ny - wy * nx)
            vn = rvx * nx + rvy * ny + rvz * nz
            vtx = rvx - vn * nx
            vty = rvy - vn * ny
            vtz = rvz - vn * nz
            r_eff = ri * rj / (ri + rj)
            m_eff = mass[i] * mass[j] / (mass[i] + mass[j])
            fn, ftx, fty, ftz, e_el, p_d, p_l, p_f = pair_law(
                model[ti, tj], h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt,
                params[ti, tj], hist, k)
            fx = -fn * nx + ftx
            fy = -fn * ny + fty
            fz = -fn * nz + ftz
            fbuf[c, i, 0] += fx
            fbuf[c, i, 1] += fy
            fbuf[c, i, 2] += fz
            fbuf[c, j, 0] -= fx
            fbuf[c, j, 1] -= fy
            fbuf[c, j, 2] -= fz
            cx = ny * ftz - nz * fty
            cy = nz * ftx - nx * ftz
            cz = nx * fty - ny * ftx
            tbuf[c, i, 0] += li * cx
            tbuf[c, i, 1] += li * cy
            tbuf[c, i, 2] += li * cz
            tbuf[c, j, 0] += lj * cx
            tbuf[c, j, 1] += lj * cy
            tbuf[c, j, 2] += lj * cz
            diag[c, 0] += e_el
            diag[c, 1] += p_d
            diag[c, 2] += p_l
            diag[c, 3] += p_f
        # Walls: this chunk takes a contiguous range of particles.
        i0 = (n * c) // nchunks
        i1 = (n * (c + 1)) // nchunks
        for i in range(i0, i1):
            ti = ptype[i]
            for w in range(nwall):
                tw = wall_type[w]
                px = x[i, 0] - wall_point[w, 0]
                py = x[i, 1] - wall_point[w, 1]
                pz = (x[i, 2] if dim == 3 else 0.0) - wall_point[w, 2]
                dist = px * wall_normal[w, 0] + py * wall_normal[w, 1] + pz * wall_normal[w, 2]
                h = dist - radius[i]
                kw = i * nwall + w
                if h >= gap_range[ti, tw]:
                    for s in range(wall_hist.shape[1]):
                        wall_hist[kw, s] = 0.0
                    continue
                nx = -wall_normal[w, 0]
                ny = -wall_normal[w, 1]
                nz = -wall_normal[w, 2]
                l = dist
                rvx = v[i, 0] - wall_velocity[w, 0] + l * (omega[i, 1] * nz - omega[i, 2] * ny)
                rvy = v[i, 1] - wall_velocity[w, 1] + l * (omega[i, 2] * nx - omega[i, 0] * nz)
                rvz = ((v[i, 2] if dim == 3 else 0.0) - wall_velocity[w, 2]
                       + l * (omega[i, 0] * ny - omega[i, 1] * nx))
                vn = rvx * nx + rvy * ny + rvz * nz
                vtx = rvx - vn * nx
                vty = rvy - vn * ny
                vtz = rvz - vn * nz
                fn, ftx, fty, ftz, e_el, p_d, p_l, p_f = pair_law(
                    model[ti, tw], h, nx, ny, nz, vn, vtx, vty, vtz, radius[i], mass[i], dt,
                    params[ti, tw], wall_hist, kw)
                fbuf[c, i, 0] += -fn * nx + ftx
                fbuf[c, i, 1] += -fn * ny + fty
                fbuf[c, i, 2] += -fn * nz + ftz
                tbuf[c, i, 0] += l * (ny * ftz - nz * fty)
                tbuf[c, i, 1] += l * (nz * ftx - nx * ftz)
                tbuf[c, i, 2] += l * (nx * fty - ny * ftx)
                diag[c, 0] += e_el
                diag[c, 1] += p_d
                diag[c, 2] += p_l
                diag[c, 3] += p_f


@njit(cache=True)
def reduce_chunks(fbuf, tbuf, force, torque):
    """force (n, dim), torque (n, 3) = sums over chunks, in chunk order."""
    nchunks, n, _ = fbuf.shape
    dim = force.shape[1]
    for i in range(n):
        for a in range(dim):
            s = fbuf[0, i, a]
            for c in range(1, nchunks):
                s += fbuf[c, i, a]
            force[i, a] = s
        for a in range(3):
            s = tbuf[0, i, a]
            for c in range(1, nchunks):
                s += tbuf[c, i, a]
            torque[i, a] = s


def chunk_bounds(pairs: np.ndarray, npairs: int, n: int, nchunks: int) -> np.ndarray:
    """Pair ranges per chunk: chunk c takes the pairs whose lower row index is in its share."""
    low = np.minimum(pairs[:npairs, 0], pairs[:npairs, 1])
    edges = (n * np.arange(nchunks + 1)) // nchunks
    return np.searchsorted(low, edges).astype(np.int64)
