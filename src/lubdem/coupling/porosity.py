"""Porosity per fluid cell from the particles' volumes (Tomac & Gutierrez 2013, Eq. 11;
physics.md sec. 6).

    e_c = 1 - (sum_j w_jc V_j) / V_c,    V_j = 4/3 pi r_j^3,  V_c = ``Grid.cell_volume``

with the weights w_jc of ``interpolation.cell_weights`` (rows sum to 1, so the deposited solid
volume equals the particles' volume to rounding). In 2D the cell volume is the slab's
(dx dy depth) and spheres keep their 3D volume. e is clamped from below at ``min_porosity``
(default 0.3: the fluid solve and the drag laws need e well above 0; a dense random packing
of spheres has e ~ 0.36) and the number of clamped cells is returned, so a run can report
it. Smoothness: with the "overlap" kernel each e_c is C^1 in the particle positions and a
particle displaced by dx changes any e_c by at most 1.5 (V_j / V_c) |dx|_1 / d_j (the cap
area over the sphere volume, 3 / (4 r)); with "hat", by at most (V_j / V_c) sum_k |dx_k| / h_k.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lubdem.coupling.interpolation import CellWeights, deposit
from lubdem.fluid.grid import Grid

#: Default lower bound of the cell porosity [-].
MIN_POROSITY = 0.3


@dataclass(frozen=True)
class PorosityField:
    """porosity: clamped e per cell [-]; raw: 1 - solid fraction before clamping (may be
    below the clamp, even negative); clamped_cells: how many cells the clamp changed."""

    porosity: np.ndarray
    raw: np.ndarray
    clamped_cells: int

    @property
    def min_raw(self) -> float:
        return float(self.raw.min())


def sphere_volume(radius: np.ndarray) -> np.ndarray:
    """4/3 pi r^3 [m^3]."""
    return 4.0 / 3.0 * np.pi * np.asarray(radius, dtype=np.float64) ** 3


def solid_volume(weights: CellWeights, radius: np.ndarray) -> np.ndarray:
    """Particle volume deposited in each cell [m^3]."""
    return deposit(weights, sphere_volume(radius))


def cell_porosity(grid: Grid, weights: CellWeights, radius: np.ndarray, *,
                  min_porosity: float = MIN_POROSITY) -> PorosityField:
    """Clamped cell porosity from the particles of ``weights`` with radii ``radius`` [m]."""
    if not 0.0 < min_porosity < 1.0:
        raise ValueError(f"min_porosity = {min_porosity}: must lie in (0, 1) (default "
                         f"{MIN_POROSITY})")
    raw = 1.0 - solid_volume(weights, radius) / grid.cell_volume
    clamped = raw < min_porosity
    return PorosityField(np.where(clamped, min_porosity, raw), raw, int(clamped.sum()))
