"""Tangential contact law: incremental linear spring with a Coulomb limit (Cundall & Strack 1979).

The spring displacement xi [m] is pair history (passed in and returned as scalars). Each step it is first rotated into the current
tangent plane (projected and rescaled to its old length, so a rigidly rotating contact keeps
its magnitude and stays tangential), then incremented by the tangential slip velocity times dt.
Trial force F_t = -k_t xi - c_t v_t; if |F_t| > mu F_n the force is scaled back onto the Coulomb
cone and the spring is reset to xi = -F_t / k_t (sliding).
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_spring(nx, ny, nz, vtx, vty, vtz, fn, kt, ct, mu, dt, sx, sy, sz):
    """Return (ftx, fty, ftz, elastic_energy, damping_loss, friction_loss, sx, sy, sz).

    The two losses [J] are the energy dissipated over this step: the work of the tangential
    force on the slip minus the change of the spring's stored energy.

    n: unit normal; v_t [m/s]: tangential velocity of i's contact point relative to j's;
    fn [N]: normal force (repulsive > 0); kt [N/m], ct [N s/m], mu [-]; dt [s];
    s = xi [m]: the spring of the previous step, returned updated.
    """
    s2 = sx * sx + sy * sy + sz * sz
    e_old = 0.5 * kt * s2  # the rotation below keeps |xi|
    if s2 > 0.0:
        sn = sx * nx + sy * ny + sz * nz
        px = sx - sn * nx
        py = sy - sn * ny
        pz = sz - sn * nz
        if sn * sn <= 1e-16 * s2:
            # Projection shortens xi by a relative sn^2 / (2 s2) < 1e-16, below double
            # precision: the rescale below would multiply by 1. Skip its sqrt and division.
            sx = px
            sy = py
            sz = pz
        else:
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
    ftx = -kt * sx
    fty = -kt * sy
    ftz = -kt * sz
    if ct != 0.0:
        ftx -= ct * vtx
        fty -= ct * vty
        ftz -= ct * vtz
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
    e_el = 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    # Loss = work taken from the relative motion minus the spring's energy gain, so the energy
    # budget closes: sliding counts as friction, sticking as tangential damping.
    loss = -(ftx * vtx + fty * vty + ftz * vtz) * dt - (e_el - e_old)
    if sliding:
        return ftx, fty, ftz, e_el, 0.0, loss, sx, sy, sz
    return ftx, fty, ftz, e_el, loss, 0.0, sx, sy, sz
