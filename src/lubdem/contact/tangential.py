"""Tangential contact law: incremental linear spring with a Coulomb limit (Cundall & Strack 1979).

The spring displacement xi [m] is pair history. Each step it is first rotated into the current
tangent plane (projected and rescaled to its old length, so a rigidly rotating contact keeps
its magnitude and stays tangential), then incremented by the tangential slip velocity times dt.
Trial force F_t = -k_t xi - c_t v_t; if |F_t| > mu F_n the force is scaled back onto the Coulomb
cone and the spring is reset to xi = -F_t / k_t (sliding).
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def coulomb_spring(nx, ny, nz, vtx, vty, vtz, fn, kt, ct, mu, dt, hist, k):
    """Return (ftx, fty, ftz, elastic_energy, damping_power, friction_power); update hist[k, 0:3].

    The two powers [W] are the energy dissipated over this step divided by dt: the work of
    the tangential force on the slip minus the change of the spring's stored energy.

    n: unit normal; v_t [m/s]: tangential velocity of i's contact point relative to j's;
    fn [N]: normal force (repulsive > 0); kt [N/m], ct [N s/m], mu [-]; dt [s].
    """
    sx = hist[k, 0]
    sy = hist[k, 1]
    sz = hist[k, 2]
    s2 = sx * sx + sy * sy + sz * sz
    e_old = 0.5 * kt * s2  # the rotation below keeps |xi|
    if s2 > 0.0:
        sn = sx * nx + sy * ny + sz * nz
        px = sx - sn * nx
        py = sy - sn * ny
        pz = sz - sn * nz
        p2 = px * px + py * py + pz * pz
        if p2 > 0.0:
            scale = math.sqrt(s2 / p2)
            sx = px * scale
            sy = py * scale
            sz = pz * scale
        else:
            sx = 0.0
            sy = 0.0
            sz = 0.0
    sx += vtx * dt
    sy += vty * dt
    sz += vtz * dt
    ftx = -kt * sx - ct * vtx
    fty = -kt * sy - ct * vty
    ftz = -kt * sz - ct * vtz
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    ftmax = mu * fn if fn > 0.0 else 0.0
    sliding = ft2 > ftmax * ftmax
    if sliding:
        if ft2 > 0.0:
            scale = ftmax / math.sqrt(ft2)
        else:
            scale = 0.0
        ftx *= scale
        fty *= scale
        ftz *= scale
        if kt > 0.0:
            sx = -ftx / kt
            sy = -fty / kt
            sz = -ftz / kt
    hist[k, 0] = sx
    hist[k, 1] = sy
    hist[k, 2] = sz
    e_el = 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    # Dissipation rate = power taken from the relative motion minus the spring's energy gain,
    # so the energy budget closes: sliding counts as friction, sticking as tangential damping.
    p_diss = -(ftx * vtx + fty * vty + ftz * vtz) - (e_el - e_old) / dt
    if sliding:
        return ftx, fty, ftz, e_el, 0.0, p_diss
    return ftx, fty, ftz, e_el, p_diss, 0.0
