"""The squeeze-film pass: every lubricated pair's film impulse, implicit in its own effect on
the drift and evaluated after all other forces of the step (``contact/lubrication.py``,
Eq. 1 and the sharing of inertia among a grain's films).

It runs after the other forces are summed and their closing kick applied
(``Simulation.compute_forces``): v then holds v(t_n+1) and ``force`` F(t_n+1), both without the
film, so the approach speed a pair would have over the next drift without its film is
    u = n . [(v_i + dt/2 F_i/m_i) - (v_j + dt/2 F_j/m_j)]
(contact, gravity, drag and the fluid in view). Three serial passes over the films, so the
result does not depend on the thread count:
1. the films whose gap reaches the band over the drift, among the entries the contact loop
   flagged near the band (or all of them, should a gap move farther than the flags' margin
   in one step), with each particle's number of films;
2. each film's impulse J from u with the shared inertia m~ (``lubrication.film_impulse``),
   kept between 0 and 2 m~ w (w = n . (v_i - v_j) now) so that its booked loss is >= 0;
3. J / dt added to the forces (-n on i, +n on j) and, with ``kick`` > 0, its closing half kick
   to v: J kick / (dt m), kick = dt/2 in a step, 0 in the first evaluation.

Contact geometry as in ``forces``: n from i to j, h = |x_j - x_i| - r_i - r_j; for a wall
element, n and the distance from ``walls.geometry.wall_contact``, h that distance minus the
radius, and the wall's velocity taken at the contact point. The film impulse goes into the
pair's last history slot; the pass returns the films' loss for the energy budget.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lubdem.contact.lubrication import FILM_ROUGH, FLOOR_RATIO, NO_FILM, SHELL_GAP, film_impulse
from lubdem.forces import add_wall_load, loop_geometry
from lubdem.walls.geometry import wall_contact, wall_point_velocity


@njit(cache=True, inline="always", error_model="numpy")
def film_row(film_params, pt):
    """Row ``pt`` of the (n_pair_types, FILM_ROW) film table as a tuple."""
    return (film_params[pt, 0], film_params[pt, 1], film_params[pt, 2], film_params[pt, 3],
            film_params[pt, 4])


@njit(cache=True, inline="always", error_model="numpy")
def film_may_act(rough, h, u, dt, p, r_eff):
    """Whether the gap's drift from h to h - u dt meets the band where the film's G varies:
    below the shell gap h_0 and above the overlap (rough) or the cut-off (paper)."""
    y0 = h - u * dt
    low = 0.0 if rough else p[FLOOR_RATIO] * r_eff
    return u != 0.0 and min(h, y0) < p[SHELL_GAP] and max(h, y0) > low


@njit(cache=True, error_model="numpy")
def drift_bound(v, force, mass_min, wall_speed, dt):
    """(pairs, walls): bounds [m] on how far a gap can move over the next drift without the
    films, dt times twice the largest |v| + dt/2 |F| / m_min (1-norms: no square roots;
    mass_min [kg] the lightest particle's mass), and for a wall the largest particle's plus
    ``wall_speed``, the largest speed of a wall's surface [m/s] (times sqrt 3: a 1-norm)."""
    zc = min(2, v.shape[1] - 1)
    zf = 1.0 if v.shape[1] == 3 else 0.0
    vmax = 0.0
    fmax = 0.0
    for i in range(v.shape[0]):
        vmax = max(vmax, abs(v[i, 0]) + abs(v[i, 1]) + zf * abs(v[i, zc]))
        fmax = max(fmax, abs(force[i, 0]) + abs(force[i, 1]) + zf * abs(force[i, zc]))
    umax = vmax + 0.5 * dt * fmax / mass_min if v.shape[0] else 0.0
    return dt * 2.0 * umax, dt * (umax + math.sqrt(3.0) * wall_speed)


@njit(cache=True, inline="always")
def add_force_and_kick(force, v, i, fx, fy, fz, b, zc, zf):
    """force[i] += f and v[i] += b f (b = kick / m_i), the z terms only in 3D."""
    force[i, 0] += fx
    force[i, 1] += fy
    v[i, 0] += b * fx
    v[i, 1] += b * fy
    if zf != 0.0:
        force[i, zc] += fz
        v[i, zc] += b * fz


@njit(cache=True, inline="always")
def record_entry(ent, geo, count, k, nx, ny, nz, h, u, w, r_eff):
    """Entry ``count`` of the films that act: its index k and (normal, gap, speeds, R*);
    returns the new count."""
    ent[count] = k
    geo[count, 0], geo[count, 1], geo[count, 2] = nx, ny, nz
    geo[count, 3], geo[count, 4], geo[count, 5], geo[count, 6] = h, u, w, r_eff
    return count + 1


@njit(cache=True, error_model="numpy")
def film_pass(x, v, force, mass, radius, ptype, pairs, npairs, hist, wall_pairs, nwall,
              wall_hist, wall_kind, wall_geom, wall_topo, wall_vstart, wall_vtris, wall_body,
              wall_type, body_velocity,
              body_omega, body_center, wall_speed, wall_load, film, film_params, gap_range,
              box_len, dt, kick, listed, wall_listed, listed_count, chunk_start,
              wall_chunk_start, listed_band, mass_min, resistance_table):
    """Film impulses of the step (module doc) into the last history slot of ``hist``/
    ``wall_hist`` [N s], their forces J/dt into ``force`` [N] (their reactions on the walls
    into ``wall_load`` (nb, WALL_LOAD): ``forces.add_wall_load``) and, with ``kick`` [s] > 0,
    their closing half kick into v [m/s]; the walls as ``forces.contact_forces`` takes them,
    ``wall_speed`` [m/s] the largest speed of a wall's surface; ``film`` (nt, nt) the film of
    each pair type (``lubrication.NO_FILM``, ...) and ``film_params`` (nt * nt, FILM_ROW) its
    rows; ``gap_range`` the type pairs' reach [m]; ``mass_min`` [kg] the lightest particle's
    mass (or less); ``resistance_table`` the exact resistance's
    (``ContactTables.resistance_table``). The contact loop has set every entry's film slot to 0
    in this evaluation.

    ``listed``/``wall_listed``: the entries the contact loop found with a gap in
    (-b, max h_0 + b), b = ``listed_band`` [m], chunk c's from ``chunk_start[c]`` and
    ``wall_chunk_start[c]`` on, ``listed_count[c]`` of each (``forces.contact_forces``); only
    those are visited, unless a gap can change by more than b over this drift, when every
    entry is.

    Returns (the number of films that act, the bound on a gap's change over the drift [m],
    the energy the films take from the relative motion [J], the part of it still ahead [J]).
    That loss is sum J v_n at the velocities after this pass, v(t_n+1): the film's force acts
    over the kick interval [t_n+1 - dt/2, t_n+1 + dt/2], and its two half kicks change the
    kinetic energy by exactly J . v(t_n+1), whatever the film's stiffness (velocity Verlet,
    ``lubdem.integrate``). The part ahead is the next step's opening half kick's share, which
    a budget taken at t_n+1 leaves out. With ``kick`` = 0 both are meaningless."""
    zc, zf, lx, ly, lz, ix, iy, iz = loop_geometry(x.shape[1], box_len)
    ntypes = film.shape[0]
    film_slot = hist.shape[1] - 1
    half = 0.5 * dt
    reach, wall_reach = drift_bound(v, force, mass_min, wall_speed, dt)
    every = max(reach, wall_reach) > listed_band  # the lists may have missed some
    nlists = 1 if every else listed_count.shape[0]
    size = npairs + nwall
    if not every:
        size = 0
        for c in range(nlists):
            size += listed_count[c, 0] + listed_count[c, 1]
    if size == 0:
        return 0, max(reach, wall_reach), 0.0, 0.0
    # 1: the entries whose film acts: pair k (< npairs) or wall candidate k - npairs, with
    # their normal, gap h, speeds u (over the drift) and w (now), and R*.
    ent = np.empty(size, np.int64)
    geo = np.empty((size, 7))
    count = 0
    for c in range(nlists):
        for e in range(npairs if every else listed_count[c, 0]):
            k = e if every else listed[chunk_start[c] + e]
            i = pairs[k, 0]
            j = pairs[k, 1]
            ti = ptype[i]
            tj = ptype[j]
            fk = film[ti, tj]
            if fk == NO_FILM:
                continue
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = (x[j, zc] - x[i, zc]) * zf
            dx -= lx * np.rint(dx * ix)
            dy -= ly * np.rint(dy * iy)
            dz -= lz * np.rint(dz * iz)
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            h = d - radius[i] - radius[j]
            if h >= gap_range[ti, tj] + reach or h <= -reach:
                continue
            nx, ny, nz = dx / d, dy / d, dz / d
            ai, aj = half / mass[i], half / mass[j]
            wx = v[i, 0] - v[j, 0]
            wy = v[i, 1] - v[j, 1]
            wz = (v[i, zc] - v[j, zc]) * zf
            w = wx * nx + wy * ny + wz * nz
            ux = wx + ai * force[i, 0] - aj * force[j, 0]
            uy = wy + ai * force[i, 1] - aj * force[j, 1]
            uz = wz + (ai * force[i, zc] - aj * force[j, zc]) * zf
            u = ux * nx + uy * ny + uz * nz
            r_eff = radius[i] * radius[j] / (radius[i] + radius[j])
            if film_may_act(fk == FILM_ROUGH, h, u, dt, film_row(film_params, ti * ntypes + tj),
                            r_eff):
                count = record_entry(ent, geo, count, k, nx, ny, nz, h, u, w, r_eff)
    for c in range(nlists):
        for e in range(nwall if every else listed_count[c, 1]):
            kw = e if every else wall_listed[wall_chunk_start[c] + e]
            i = wall_pairs[kw, 0]
            wl = wall_pairs[kw, 1]
            ti = ptype[i]
            tw = wall_type[wl]
            fk = film[ti, tw]
            if fk == NO_FILM:
                continue
            xi, yi, zi = x[i, 0], x[i, 1], x[i, zc] * zf
            dist, nx, ny, nz = wall_contact(wall_kind[wl], wall_geom, wall_topo, wall_vstart,
                                            wall_vtris, wl, xi, yi, zi,
                                            radius[i] + gap_range[ti, tw] + wall_reach)
            h = dist - radius[i]
            if h >= gap_range[ti, tw] + wall_reach or h <= -wall_reach:
                continue
            wvx, wvy, wvz = wall_point_velocity(wall_body[wl], body_velocity, body_omega,
                                                body_center, xi + dist * nx, yi + dist * ny,
                                                zi + dist * nz)
            wx = v[i, 0] - wvx
            wy = v[i, 1] - wvy
            wz = v[i, zc] * zf - wvz
            w = wx * nx + wy * ny + wz * nz
            u = w + half / mass[i] * (force[i, 0] * nx + force[i, 1] * ny
                                      + force[i, zc] * zf * nz)
            r_eff = radius[i]
            if film_may_act(fk == FILM_ROUGH, h, u, dt, film_row(film_params, ti * ntypes + tw),
                            r_eff):
                count = record_entry(ent, geo, count, npairs + kw, nx, ny, nz, h, u, w, r_eff)
    if count == 0:
        return 0, max(reach, wall_reach), 0.0, 0.0
    # Each particle's number of films, for the shared inertia m~.
    films = np.zeros(x.shape[0], np.int32)
    for e in range(count):
        k = ent[e]
        if k < npairs:
            films[pairs[k, 0]] += 1
            films[pairs[k, 1]] += 1
        else:
            films[wall_pairs[k - npairs, 0]] += 1
    # 2: the impulses, all from the same velocities.
    jf = np.empty(count)
    for e in range(count):
        k = ent[e]
        if k < npairs:
            i, j = pairs[k, 0], pairs[k, 1]
            ti, tj = ptype[i], ptype[j]
            inv_share = films[i] / mass[i] + films[j] / mass[j]
        else:
            i, wl = wall_pairs[k - npairs, 0], wall_pairs[k - npairs, 1]
            ti, tj = ptype[i], wall_type[wl]
            inv_share = films[i] / mass[i]
        m_film = 1.0 / inv_share
        jk = film_impulse(film[ti, tj] == FILM_ROUGH, geo[e, 3], geo[e, 4], m_film,
                          geo[e, 6], dt, film_row(film_params, ti * ntypes + tj),
                          resistance_table)
        # Between 0 and 2 m~ w: the booked loss J v_n(t_n+1) >= 0 (lubrication.py).
        bound = 2.0 * m_film * geo[e, 5]
        jf[e] = min(jk, max(bound, 0.0)) if jk > 0.0 else max(jk, min(bound, 0.0))
    # 3: their forces and kicks (-n on i, +n on j), then the loss at the new velocities.
    for e in range(count):
        k = ent[e]
        jk = jf[e]
        fx, fy, fz = jk / dt * geo[e, 0], jk / dt * geo[e, 1], jk / dt * geo[e, 2]
        if k < npairs:
            i, j = pairs[k, 0], pairs[k, 1]
            hist[k, film_slot] = jk
            add_force_and_kick(force, v, j, fx, fy, fz, kick / mass[j], zc, zf)
        else:
            i = wall_pairs[k - npairs, 0]
            wall_hist[k - npairs, film_slot] = jk
            # (the contact point from the gap: h = dist - r, along n)
            lw = geo[e, 3] + radius[i]
            add_wall_load(wall_load, wall_body[wall_pairs[k - npairs, 1]], body_velocity,
                          body_omega, body_center, x[i, 0] + lw * geo[e, 0],
                          x[i, 1] + lw * geo[e, 1], x[i, zc] * zf + lw * geo[e, 2], -fx, -fy,
                          -fz)
        add_force_and_kick(force, v, i, -fx, -fy, -fz, kick / mass[i], zc, zf)
    loss = 0.0
    ahead = 0.0
    for e in range(count):
        k = ent[e]
        i = pairs[k, 0] if k < npairs else wall_pairs[k - npairs, 0]
        ai = 1.0 / mass[i]
        dvx, dvy, dvz = v[i, 0], v[i, 1], v[i, zc] * zf
        dax, day, daz = ai * force[i, 0], ai * force[i, 1], ai * force[i, zc] * zf
        if k < npairs:
            j = pairs[k, 1]
            aj = 1.0 / mass[j]
            dvx, dvy, dvz = dvx - v[j, 0], dvy - v[j, 1], dvz - v[j, zc] * zf
            dax, day = dax - aj * force[j, 0], day - aj * force[j, 1]
            daz -= aj * force[j, zc] * zf
        else:
            wl = wall_pairs[k - npairs, 1]
            lw = geo[e, 3] + radius[i]
            wvx, wvy, wvz = wall_point_velocity(wall_body[wl], body_velocity, body_omega,
                                                body_center, x[i, 0] + lw * geo[e, 0],
                                                x[i, 1] + lw * geo[e, 1],
                                                x[i, zc] * zf + lw * geo[e, 2])
            dvx -= wvx
            dvy -= wvy
            dvz -= wvz
        nx, ny, nz = geo[e, 0], geo[e, 1], geo[e, 2]
        w_now = dvx * nx + dvy * ny + dvz * nz
        loss += jf[e] * w_now
        # The part of it over the next opening half kick, at the mean of v(t_n+1) and
        # v(t_n+1) + kick F / m.
        ahead += jf[e] * (w_now + 0.5 * kick * (dax * nx + day * ny + daz * nz))
    return count, max(reach, wall_reach), loss, kick / dt * ahead
