"""Time integration: velocity Verlet for translation and rotation, 2D and 3D.

One step of size dt, with F(x, v) possibly velocity dependent (dashpots, drag, lubrication):

    v_half = v_n + dt/2 a_n                      (kick)
    x_{n+1} = x_n + dt v_half                    (drift, periodic wrap)
    v_pred = v_half + dt/2 a_n                   (= v_n + dt a_n, predictor for F(v))
    a_{n+1} = F(x_{n+1}, v_pred) / m
    v_{n+1} = v_half + dt/2 a_{n+1}              (kick)
            = v_pred + dt/2 (a_{n+1} - a_n)

and the same for angular velocity with torque / I (spheres: no orientation is needed for the
dynamics). ``advance`` does the first three lines in one pass and leaves the predictor in the
velocity arrays themselves (no second pair of arrays: less memory, and a third less traffic
in this pass); the closing kick, in its second form, is fused with the summation of the
force buffers (``forces.add_chunks_and_kick``), which still holds a_n in the force array.
Without velocity-dependent forces this is the symplectic velocity Verlet scheme; the
predictor makes velocity-dependent forces second-order accurate, instead of the first-order
lag of evaluating them with v_half.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def kick_drift(x, v, f, im, dt, lo, length, x_ref):
    """One coordinate of ``advance``: (v_pred, x_new, x_new - x_ref) for position x,
    velocity v, force f, im = dt / (2 m), origin lo and period length (0: not periodic)."""
    dv = im * f
    vh = v + dv
    xa = x + dt * vh
    if length > 0.0:
        xa = lo + (xa - lo) - length * math.floor((xa - lo) / length)
    dx = xa - x_ref
    if length > 0.0:
        dx -= length * np.rint(dx / length)
    return vh + dv, xa, dx


@njit(cache=True)
def advance_range(start, stop, x, v, omega, force, torque, mass, inertia, dt, lo, box_len,
                  x_ref):
    """``advance`` for the particle rows start..stop-1; returns their largest squared
    displacement since ``x_ref`` [m^2]."""
    # The three axes written out (a loop over a run-time dim costs a quarter of the pass):
    # in 2D the third reads column 1 and is weighted 0, and the writes go z first, so that
    # column 1 ends up holding y.
    dim = x.shape[1]
    zc = min(2, dim - 1)
    zf = 1.0 if dim == 3 else 0.0
    lz = lo[zc]
    len_z = box_len[2] * zf
    half = 0.5 * dt
    best = 0.0
    for i in range(np.uintp(start), np.uintp(stop)):  # unsigned: no negative-index wrap
        im = half / mass[i]
        px, xx, dx = kick_drift(x[i, 0], v[i, 0], force[i, 0], im, dt, lo[0], box_len[0],
                                x_ref[i, 0])
        py, xy, dy = kick_drift(x[i, 1], v[i, 1], force[i, 1], im, dt, lo[1], box_len[1],
                                x_ref[i, 1])
        pz, xz, dz = kick_drift(x[i, zc], v[i, zc], force[i, zc], im, dt, lz, len_z,
                                x_ref[i, zc])
        v[i, zc] = pz
        v[i, 1] = py
        v[i, 0] = px
        x[i, zc] = xz
        x[i, 1] = xy
        x[i, 0] = xx
        d2 = dx * dx + dy * dy + zf * (dz * dz)
        if d2 > best:
            best = d2
        ii = half / inertia[i]
        for a in range(3):
            dw = ii * torque[i, a]
            omega[i, a] = (omega[i, a] + dw) + dw
    return best


@njit(cache=True)
def advance(x, v, omega, force, torque, mass, inertia, dt, lo, box_len, x_ref):
    """First half of a step in one pass: kick by dt/2, drift by dt (periodic wrap), and a
    second kick by dt/2 that leaves the predictor v_pred = v_n + dt a_n in v and omega.
    Returns the largest squared displacement since ``x_ref`` [m^2] (minimum image), for the
    neighbour-list check."""
    return advance_range(0, x.shape[0], x, v, omega, force, torque, mass, inertia, dt, lo,
                         box_len, x_ref)


@njit(cache=True, parallel=True)
def advance_parallel(x, v, omega, force, torque, mass, inertia, dt, lo, box_len, x_ref,
                     nchunks):
    """``advance`` on threads, the particles split into ``nchunks`` equal ranges of rows (the
    work is the same for every row): the same numbers, as each particle's update is
    independent. One call per range, not per particle: a per-particle helper taking the
    arrays made the loop ten times slower."""
    n = x.shape[0]
    # np.empty and a plain loop for the maximum: np.zeros and .max() would each become a
    # parallel region of their own (a thread fork and join each, 1-3 us on two threads).
    bests = np.empty(nchunks)
    for c in prange(nchunks):
        bests[c] = advance_range(c * n // nchunks, (c + 1) * n // nchunks, x, v, omega, force,
                                 torque, mass, inertia, dt, lo, box_len, x_ref)
    best = 0.0
    for c in range(nchunks):
        best = max(best, bests[c])
    return best


@njit(cache=True)
def add_acceleration(force, mass, g):
    """force += m g for a uniform acceleration g (dim,) [m/s^2]."""
    n, dim = force.shape
    for i in range(n):
        for a in range(dim):
            force[i, a] += mass[i] * g[a]


@njit(cache=True, parallel=True)
def add_acceleration_parallel(force, mass, g):
    """``add_acceleration`` on the threads set by ``numba.set_num_threads`` (the same
    numbers: each particle is independent)."""
    n, dim = force.shape
    for i in prange(n):
        for a in range(dim):
            force[i, a] += mass[i] * g[a]
