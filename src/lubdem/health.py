"""Blow-up detection: stop a run that has gone wrong, and say where and why.

Checked every ``CHECK_STEPS`` steps and at every output: positions and velocities finite; no
overlap beyond ``run.max_overlap`` times the smaller radius of a listed pair (or of a particle
on a wall); no particle outside the domain on an axis that the domain's walls confine.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lubdem.neighbors import squared_distance
from lubdem.walls.geometry import wall_contact

#: Steps between health checks.
CHECK_STEPS = 100


class BlowUp(RuntimeError):
    """The run stopped: ``str(exc)`` names the particle, the step, the quantity and a likely
    cause."""


@njit(cache=True, error_model="numpy")
def largest_overlap(x, radius, pairs, npairs, wall_pairs, nwall, wall_kind, wall_geom,
                    wall_topo, wall_vstart, wall_vtris, box_len):
    """(overlap / smaller radius [-], i, j) of the deepest listed contact; j = -1 - e for wall
    element e. Periodic axes (box_len > 0) use the nearest image."""
    dim = x.shape[1]
    best, bi, bj = 0.0, -1, 0
    for k in range(npairs):
        i, j = pairs[k, 0], pairs[k, 1]
        d = math.sqrt(squared_distance(x, i, j, box_len))
        ratio = (radius[i] + radius[j] - d) / min(radius[i], radius[j])
        if ratio > best:
            best, bi, bj = ratio, i, j
    zc, zf = min(2, dim - 1), 1.0 if dim == 3 else 0.0
    for k in range(nwall):
        i, w = wall_pairs[k, 0], wall_pairs[k, 1]
        dist = wall_contact(wall_kind[w], wall_geom, wall_topo, wall_vstart, wall_vtris, w,
                            x[i, 0], x[i, 1], x[i, zc] * zf)[0]
        ratio = (radius[i] - dist) / radius[i]
        if ratio > best:
            best, bi, bj = ratio, i, -1 - w
    return best, bi, bj


def _where(sim) -> str:
    return f"at step {sim.state.step} (t = {sim.state.time:.6g} s)"


def check_finite(sim) -> None:
    """Raise ``BlowUp`` naming the first particle with a non-finite position or velocity."""
    s, st = sim.state, sim.system
    p = s.particles
    for name, arr in (("position", p.x), ("velocity", p.v), ("angular velocity", p.omega)):
        bad = ~np.isfinite(arr).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise BlowUp(f"particle {p.id[i]}: {name} is {arr[i].tolist()} {_where(sim)}; "
                         f"likely cause: the time step (dt = {st.dt:.3g} s) is too long for "
                         "the contact stiffness or the fluid forces: raise "
                         "run.steps_per_collision or lower run.dt")


def check(sim, max_overlap: float, confined: np.ndarray | None = None) -> None:
    """Raise ``BlowUp`` if the state is broken. ``confined`` (dim,) bools: axes on which the
    domain's walls keep particles inside [lo, hi]."""
    check_finite(sim)
    s, st = sim.state, sim.system
    p = s.particles
    pl, w = s.pairs, st.walls
    at = w.at(s.time)
    ratio, i, j = largest_overlap(p.x, p.radius, pl.pairs, pl.npairs, pl.wall_pairs, pl.nwall,
                                  at.kind, at.geom, at.topo, at.vstart, at.vtris,
                                  sim._box_len)
    if ratio > max_overlap:
        other = f"particle {p.id[j]}" if j >= 0 else f"wall {w.names[w.body[-1 - j]]!r}"
        raise BlowUp(f"particle {p.id[i]}: overlap with {other} is {ratio:.3g} x its radius "
                     f"{_where(sim)} (run.max_overlap = {max_overlap:g}); likely cause: the "
                     "contact is too soft for the impact speed (raise the stiffness or "
                     "shorten collision_time) or the time step too long")
    if confined is not None and confined.any() and p.n:
        lo, hi = st.domain.lo_array()[: p.dim], np.asarray(st.domain.hi[: p.dim], float)
        out = ((p.x < lo) | (p.x > hi)) & confined
        if out.any():
            i, a = map(int, np.argwhere(out)[0])
            side = "low" if p.x[i, a] < lo[a] else "high"
            raise BlowUp(f"particle {p.id[i]}: position {p.x[i].tolist()} is outside the "
                         f"domain's walls ({'xyz'[a]} {side}) {_where(sim)}; likely cause: it "
                         "passed through a wall in one step: the time step is too long for "
                         "its speed or the wall contact too soft")
