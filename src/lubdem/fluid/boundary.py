"""Boundary conditions of the fluid grid, one per face of the box (physics.md sec. 6).

Face conditions (velocities are interstitial fluid velocities v [m/s], like the solver's):

- ``NoSlip(velocity=None)``: wall; v = 0, or v = the given wall velocity, which must be
  tangential (a moving wall for Couette flow).
- ``FreeSlip()``: wall without shear; normal v = 0, zero normal gradient of the tangential v.
- ``Inflow(velocity)``: v prescribed on the face (a uniform vector pointing into the domain or
  along the face); the volume flux through it is e A v.n with e the adjacent cell's porosity.
- ``Outflow()``: zero normal gradient of v and reference pressure p = 0 on the face (the
  hydrostatic value when the solver's pressure includes it).
- ``Periodic()``: on both faces of an axis.

Normal velocity on NoSlip, FreeSlip and Inflow faces is prescribed, so the pressure there has
a zero-flux (Neumann) condition; Outflow fixes the pressure (Dirichlet). With no Outflow face
the pressure is defined up to a constant, fixed by the solver.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lubdem.fluid.grid import AXES


@dataclass(frozen=True)
class NoSlip:
    """No-slip wall; ``velocity`` [m/s] (dim entries, tangential) moves it, default at rest."""

    velocity: tuple[float, ...] | None = None


@dataclass(frozen=True)
class FreeSlip:
    """Impermeable wall without shear stress."""


@dataclass(frozen=True)
class Inflow:
    """Prescribed uniform fluid velocity ``velocity`` [m/s] (dim entries) on the face."""

    velocity: tuple[float, ...]


@dataclass(frozen=True)
class Outflow:
    """Open face: zero normal gradient of velocity, reference pressure p = 0."""


@dataclass(frozen=True)
class Periodic:
    """Periodic axis: set on both faces of the axis."""


FaceCondition = NoSlip | FreeSlip | Inflow | Outflow | Periodic


@dataclass(frozen=True)
class Boundaries:
    """One condition per face; z faces only (and then both) for a 3D grid."""

    x_lo: FaceCondition
    x_hi: FaceCondition
    y_lo: FaceCondition
    y_hi: FaceCondition
    z_lo: FaceCondition | None = None
    z_hi: FaceCondition | None = None

    def faces(self, dim: int) -> tuple[tuple[FaceCondition, FaceCondition], ...]:
        """Validated ((lo, hi) per axis) for a grid of dimension dim."""
        pairs = [(self.x_lo, self.x_hi), (self.y_lo, self.y_hi)]
        if dim == 3:
            if self.z_lo is None or self.z_hi is None:
                raise ValueError("Boundaries: a 3D grid needs z_lo and z_hi")
            pairs.append((self.z_lo, self.z_hi))
        elif self.z_lo is not None or self.z_hi is not None:
            raise ValueError("Boundaries: z_lo/z_hi are for 3D grids; a 2D slab has no z faces")
        for k, (lo, hi) in enumerate(pairs):
            for side, bc in (("lo", lo), ("hi", hi)):
                _check_face(bc, k, side, dim)
            if isinstance(lo, Periodic) != isinstance(hi, Periodic):
                raise ValueError(
                    f"Boundaries: {AXES[k]}_lo is {type(lo).__name__} and {AXES[k]}_hi is "
                    f"{type(hi).__name__}; Periodic must be set on both faces of an axis"
                )
        flat = [bc for pair in pairs for bc in pair]
        if not any(isinstance(bc, Outflow) for bc in flat):
            for k, (lo, hi) in enumerate(pairs):
                for sign, side, bc in ((1.0, "lo", lo), (-1.0, "hi", hi)):
                    if isinstance(bc, Inflow) and sign * bc.velocity[k] != 0.0:
                        raise ValueError(
                            f"Boundaries: {AXES[k]}_{side} is an Inflow with a normal velocity "
                            "but no face is an Outflow: an incompressible fluid cannot enter a "
                            "closed box; add an Outflow face"
                        )
        return tuple(pairs)


def _check_face(bc, k: int, side: str, dim: int) -> None:
    name = f"Boundaries.{AXES[k]}_{side}"
    if not isinstance(bc, (NoSlip, FreeSlip, Inflow, Outflow, Periodic)):
        raise TypeError(f"{name} = {bc!r}: use NoSlip, FreeSlip, Inflow, Outflow or Periodic")
    vel = bc.velocity if isinstance(bc, (NoSlip, Inflow)) else None
    if vel is None:
        return
    if len(vel) != dim or not np.all(np.isfinite(vel)):
        raise ValueError(f"{name}: velocity {vel} needs {dim} finite entries [m/s]")
    if isinstance(bc, NoSlip) and vel[k] != 0.0:
        raise ValueError(
            f"{name}: a NoSlip wall moves along itself only; its velocity[{k}] = {vel[k]} "
            "must be 0 (use Inflow for flow through the face)"
        )
    inward = vel[k] if side == "lo" else -vel[k]
    if isinstance(bc, Inflow) and inward < 0.0:
        raise ValueError(
            f"{name}: Inflow velocity {vel} points out of the domain; use Outflow there"
        )


def tangential_velocity(bc, dim: int) -> tuple[float, ...] | None:
    """Prescribed face velocity for the tangential (Dirichlet) ghost values, or None when the
    tangential velocity has a zero normal gradient (FreeSlip, Outflow)."""
    if isinstance(bc, NoSlip):
        return (0.0,) * dim if bc.velocity is None else bc.velocity
    if isinstance(bc, Inflow):
        return bc.velocity
    return None


def normal_velocity(bc, k: int) -> float | None:
    """Prescribed normal velocity on a face normal to axis k [m/s], None where it is solved
    for (Outflow, Periodic)."""
    if isinstance(bc, (NoSlip, FreeSlip)):
        return 0.0
    if isinstance(bc, Inflow):
        return float(bc.velocity[k])
    return None
