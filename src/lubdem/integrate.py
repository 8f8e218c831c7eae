"""Time integration: velocity Verlet for translation and rotation, 2D and 3D.

One step of size dt, with F(x, v) possibly velocity dependent (dashpots, drag, lubrication):

    v_half = v_n + dt/2 a_n                      (kick)
    x_{n+1} = x_n + dt v_half                    (drift, periodic wrap)
    v_pred = v_half + dt/2 a_n                   (= v_n + dt a_n, predictor for F(v))
    a_{n+1} = F(x_{n+1}, v_pred) / m
    v_{n+1} = v_half + dt/2 a_{n+1}              (kick)

and the same for angular velocity with torque / I (spheres: no orientation is needed for the
dynamics). ``advance`` does the first three lines in one pass; the closing kick is fused with
the summation of the force buffers (``forces.add_chunks_and_kick``). Without velocity-dependent forces this is the symplectic velocity Verlet scheme; the
predictor makes velocity-dependent forces second-order accurate, instead of the first-order
lag of evaluating them with v_half.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True)
def advance_range(start, stop, x, v, omega, force, torque, mass, inertia, dt, lo, box_len,
                  x_ref, v_pred, omega_pred):
    """``advance`` for the particle rows start..stop-1; returns their largest squared
    displacement since ``x_ref`` [m^2]."""
    dim = x.shape[1]
    half = 0.5 * dt
    best = 0.0
    for i in range(start, stop):
        im = half / mass[i]
        d2 = 0.0
        for a in range(dim):
            dv = im * force[i, a]
            vh = v[i, a] + dv
            v[i, a] = vh
            v_pred[i, a] = vh + dv
            xa = x[i, a] + dt * vh
            if box_len[a] > 0.0:
                xa = lo[a] + (xa - lo[a]) - box_len[a] * math.floor((xa - lo[a]) / box_len[a])
            x[i, a] = xa
            dx = xa - x_ref[i, a]
            if box_len[a] > 0.0:
                dx -= box_len[a] * np.rint(dx / box_len[a])
            d2 += dx * dx
        if d2 > best:
            best = d2
        ii = half / inertia[i]
        for a in range(3):
            dw = ii * torque[i, a]
            wh = omega[i, a] + dw
            omega[i, a] = wh
            omega_pred[i, a] = wh + dw
    return best


@njit(cache=True)
def advance(x, v, omega, force, torque, mass, inertia, dt, lo, box_len, x_ref, v_pred,
            omega_pred):
    """First half of a step in one pass: kick by dt/2, drift by dt (periodic wrap), and the
    predicted v_{n+1} = v_half + dt/2 a_n into v_pred/omega_pred. Returns the largest squared
    displacement since ``x_ref`` [m^2] (minimum image), for the neighbour-list check."""
    return advance_range(0, x.shape[0], x, v, omega, force, torque, mass, inertia, dt, lo,
                         box_len, x_ref, v_pred, omega_pred)


@njit(cache=True, parallel=True)
def advance_parallel(x, v, omega, force, torque, mass, inertia, dt, lo, box_len, x_ref, v_pred,
                     omega_pred, nchunks):
    """``advance`` on threads, the particles split into ``nchunks`` ranges: the same numbers,
    as each particle's update is independent. One call per range, not per particle: a
    per-particle helper taking the arrays made the loop ten times slower."""
    n = x.shape[0]
    bests = np.zeros(nchunks)
    for c in prange(nchunks):
        bests[c] = advance_range(c * n // nchunks, (c + 1) * n // nchunks, x, v, omega, force,
                                 torque, mass, inertia, dt, lo, box_len, x_ref, v_pred,
                                 omega_pred)
    return bests.max()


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
