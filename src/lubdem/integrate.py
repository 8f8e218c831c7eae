"""Time integration: velocity Verlet for translation and rotation, 2D and 3D.

One step of size dt, with F(x, v) possibly velocity dependent (dashpots, drag, lubrication):

    v_half = v_n + dt/2 a_n                      (kick)
    x_{n+1} = x_n + dt v_half                    (drift, periodic wrap)
    v_pred = v_half + dt/2 a_n                   (= v_n + dt a_n, predictor for F(v))
    a_{n+1} = F(x_{n+1}, v_pred) / m
    v_{n+1} = v_half + dt/2 a_{n+1}              (kick)

and the same for angular velocity with torque / I (spheres: no orientation is needed for the
dynamics). Without velocity-dependent forces this is the symplectic velocity Verlet scheme; the
predictor makes velocity-dependent forces second-order accurate, instead of the first-order
lag of evaluating them with v_half.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def kick(v, omega, force, torque, mass, inertia, h, v_out, omega_out):
    """v_out = v + h F/m, omega_out = omega + h T/I (out arrays may alias the inputs)."""
    n, dim = v.shape
    for i in range(n):
        im = h / mass[i]
        for a in range(dim):
            v_out[i, a] = v[i, a] + im * force[i, a]
        ii = h / inertia[i]
        for a in range(3):
            omega_out[i, a] = omega[i, a] + ii * torque[i, a]


@njit(cache=True)
def drift(x, v, dt, lo, box_len):
    """x += dt v, wrapping periodic axes (box_len > 0) into [lo, lo + box_len)."""
    n, dim = x.shape
    for i in range(n):
        for a in range(dim):
            xa = x[i, a] + dt * v[i, a]
            if box_len[a] > 0.0:
                xa = lo[a] + (xa - lo[a]) - box_len[a] * math.floor((xa - lo[a]) / box_len[a])
            x[i, a] = xa
