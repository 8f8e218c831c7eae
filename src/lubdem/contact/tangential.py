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


#: Relative shortening sn^2 / s2 of a projected spring below which the rescale to its old
#: length is skipped: it would multiply by 1 to double precision.
RESCALE_THRESHOLD = 1e-16


@njit(cache=True, inline="always", error_model="numpy")
def project_spring(nx, ny, nz, sx, sy, sz):
    """(s2, sn, px, py, pz): |xi|^2 of the old spring, its normal component and its projection
    onto the current tangent plane (not yet rescaled)."""
    s2 = sx * sx + sy * sy + sz * sz
    sn = sx * nx + sy * ny + sz * nz
    return s2, sn, sx - sn * nx, sy - sn * ny, sz - sn * nz


@njit(cache=True, inline="always", error_model="numpy")
def rotate_spring(nx, ny, nz, sx, sy, sz):
    """(|xi_old|^2, xi rotated into the current tangent plane): projected, and rescaled to its
    old length (the rotation keeps |xi|) unless the rescale would multiply by 1."""
    s2, sn, px, py, pz = project_spring(nx, ny, nz, sx, sy, sz)
    if sn * sn > RESCALE_THRESHOLD * s2:
        p2 = px * px + py * py + pz * pz
        scale = math.sqrt(s2 / p2) if p2 > 0.0 else 0.0
        px *= scale
        py *= scale
        pz *= scale
    return s2, px, py, pz


@njit(cache=True, inline="always", error_model="numpy")
def cone_scale(ft2, ftmax):
    """The factor that brings a force of squared magnitude ft2 back onto the Coulomb limit."""
    return ftmax / math.sqrt(ft2) if ft2 > 0.0 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def scaled(scale, x, y, z):
    return scale * x, scale * y, scale * z


@njit(cache=True, inline="always", error_model="numpy")
def trial_spring(vtx, vty, vtz, kt, ct, dt, sx, sy, sz):
    """(sx, sy, sz, ftx, fty, ftz, ft2): the rotated spring incremented by the slip, and the
    trial force -k_t xi - c_t v_t with its squared magnitude."""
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
    return sx, sy, sz, ftx, fty, ftz, ftx * ftx + fty * fty + ftz * ftz


@njit(cache=True, inline="always", error_model="numpy")
def spring_energy(vtx, vty, vtz, ftx, fty, ftz, kt, dt, sx, sy, sz, s2_old):
    """(elastic energy [J], loss over the step [J]): the loss is the work taken from the
    relative motion minus the spring's energy gain, so the energy budget closes."""
    e_el = 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    return e_el, -(ftx * vtx + fty * vty + ftz * vtz) * dt - (e_el - 0.5 * kt * s2_old)


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_spring_sticking(nx, ny, nz, vtx, vty, vtz, fn, kt, ct, mu, dt, sx, sy, sz):
    """``coulomb_spring`` on its common path, in straight-line code that a compiler can
    vectorise: a spring that needs no rescale after its rotation and sticks. Returns
    ``coulomb_spring``'s outputs and ok; they are equal to its outputs where ok is True and
    meaningless elsewhere."""
    s2, sn, px, py, pz = project_spring(nx, ny, nz, sx, sy, sz)
    sx, sy, sz, ftx, fty, ftz, ft2 = trial_spring(vtx, vty, vtz, kt, ct, dt, px, py, pz)
    ftmax = mu * fn if fn > 0.0 else 0.0
    ok = sn * sn <= RESCALE_THRESHOLD * s2 and ft2 <= ftmax * ftmax
    e_el, loss = spring_energy(vtx, vty, vtz, ftx, fty, ftz, kt, dt, sx, sy, sz, s2)
    return ftx, fty, ftz, e_el, loss, 0.0, sx, sy, sz, ok


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_spring_damped_sticking(nx, ny, nz, vtx, vty, vtz, fn, kt, ct, mu, dt, sx, sy, sz):
    """``coulomb_spring_damped_when_sticking`` on its common path (as
    ``coulomb_spring_sticking`` is ``coulomb_spring``'s): a spring that needs no rescale and
    sticks. Its outputs and ok; equal to that law's outputs where ok is True."""
    s2, sn, px, py, pz = project_spring(nx, ny, nz, sx, sy, sz)
    sx, sy, sz, ftx, fty, ftz, ft2 = trial_spring(vtx, vty, vtz, kt, 0.0, dt, px, py, pz)
    ftmax = mu * abs(fn)
    ok = sn * sn <= RESCALE_THRESHOLD * s2 and ft2 <= ftmax * ftmax
    if ct != 0.0:
        ftx -= ct * vtx
        fty -= ct * vty
        ftz -= ct * vtz
    e_el, loss = spring_energy(vtx, vty, vtz, ftx, fty, ftz, kt, dt, sx, sy, sz, s2)
    return ftx, fty, ftz, e_el, loss, 0.0, sx, sy, sz, ok


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_spring(nx, ny, nz, vtx, vty, vtz, fn, kt, ct, mu, dt, sx, sy, sz):
    """Return (ftx, fty, ftz, elastic_energy, damping_loss, friction_loss, sx, sy, sz).

    The two losses [J] are the energy dissipated over this step: the work of the tangential
    force on the slip minus the change of the spring's stored energy; sliding counts as
    friction, sticking as tangential damping.

    n: unit normal; v_t [m/s]: tangential velocity of i's contact point relative to j's;
    fn [N]: normal force (repulsive > 0); kt [N/m], ct [N s/m], mu [-]; dt [s];
    s = xi [m]: the spring of the previous step, returned updated.
    """
    s2, px, py, pz = rotate_spring(nx, ny, nz, sx, sy, sz)
    sx, sy, sz, ftx, fty, ftz, ft2 = trial_spring(vtx, vty, vtz, kt, ct, dt, px, py, pz)
    ftmax = mu * fn if fn > 0.0 else 0.0
    sliding = ft2 > ftmax * ftmax
    if sliding:
        ftx, fty, ftz = scaled(cone_scale(ft2, ftmax), ftx, fty, ftz)
        if kt > 0.0:
            sx = -ftx / kt
            sy = -fty / kt
            sz = -ftz / kt
    e_el, loss = spring_energy(vtx, vty, vtz, ftx, fty, ftz, kt, dt, sx, sy, sz, s2)
    if sliding:
        return ftx, fty, ftz, e_el, 0.0, loss, sx, sy, sz
    return ftx, fty, ftz, e_el, loss, 0.0, sx, sy, sz


@njit(cache=True, inline="always", error_model="numpy")
def coulomb_spring_damped_when_sticking(nx, ny, nz, vtx, vty, vtz, fn, kt, ct, mu, dt, sx, sy,
                                        sz):
    """``coulomb_spring``'s inputs and outputs as LIGGGHTS' ``tangential history`` has them:
    the Coulomb limit mu |F_n| on the spring force alone, and the damper -c_t v_t only while
    the spring sticks. A strong damper then cannot tip a sticking contact into sliding, nor
    make a sliding one chatter from step to step. The limit takes |F_n|, as LIGGGHTS does,
    also where the normal damping makes F_n attractive at the end of a contact (with
    max(F_n, 0) instead, the spin after an oblique collision differed from LIGGGHTS' by 5 %;
    benchmarks/vs_liggghts/hertz_collision.py)."""
    s2, px, py, pz = rotate_spring(nx, ny, nz, sx, sy, sz)
    sx, sy, sz, ftx, fty, ftz, ft2 = trial_spring(vtx, vty, vtz, kt, 0.0, dt, px, py, pz)
    ftmax = mu * abs(fn)
    sliding = ft2 > ftmax * ftmax
    if sliding:
        scale = cone_scale(ft2, ftmax)
        ftx, fty, ftz = scaled(scale, ftx, fty, ftz)
        sx, sy, sz = scaled(scale, sx, sy, sz)
    elif ct != 0.0:
        ftx -= ct * vtx
        fty -= ct * vty
        ftz -= ct * vtz
    e_el, loss = spring_energy(vtx, vty, vtz, ftx, fty, ftz, kt, dt, sx, sy, sz, s2)
    if sliding:
        return ftx, fty, ftz, e_el, 0.0, loss, sx, sy, sz
    return ftx, fty, ftz, e_el, loss, 0.0, sx, sy, sz
