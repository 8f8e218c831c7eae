"""Fixed rectangular grid of a staggered (MAC) fluid solver, 2D or 3D.

Cells are uniform along each axis: ``spacing[k] = (hi[k] - lo[k]) / shape[k]`` [m]. Pressure,
porosity and drag coefficients live at cell centres, shape ``shape``. Velocity component ``d``
lives at the centres of the faces normal to axis ``d``: its array has ``shape[d] + 1`` entries
along axis ``d`` (both boundary faces included; on a periodic axis the last face is the first
one again and holds the same value) and ``shape[k]`` along the other axes.

A 2D grid is a slab in x-y of thickness ``depth`` [m] in z: the depth enters cell volumes and
face areas only (the flow has no z dependence).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

AXES = "xyz"


@dataclass(frozen=True)
class Grid:
    """Uniform rectangular grid on the box [lo, hi].

    lo, hi: corners [m], one entry per axis; shape: cells per axis (2 or 3 entries, which fixes
    the dimension); depth: slab thickness in z [m], required in 2D and not allowed in 3D.
    """

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    shape: tuple[int, ...]
    depth: float | None = None

    def __post_init__(self):
        shape = tuple(int(s) for s in self.shape)
        lo = tuple(float(v) for v in self.lo)
        hi = tuple(float(v) for v in self.hi)
        dim = len(shape)
        if dim not in (2, 3):
            raise ValueError(f"Grid.shape must have 2 or 3 entries (2D or 3D), got {shape}")
        if len(lo) != dim or len(hi) != dim:
            raise ValueError(
                f"Grid.lo and Grid.hi need {dim} entries like shape={shape}, got lo={lo}, hi={hi}"
            )
        for k in range(dim):
            if shape[k] < 1:
                raise ValueError(f"Grid.shape[{k}] = {shape[k]}: each axis needs >= 1 cell")
            if not hi[k] > lo[k]:
                raise ValueError(f"Grid axis {AXES[k]}: need hi > lo, got lo={lo[k]}, hi={hi[k]}")
        if dim == 2:
            if self.depth is None or not float(self.depth) > 0:
                raise ValueError(
                    f"Grid.depth = {self.depth}: a 2D grid needs the slab thickness in z [m] > 0"
                )
            object.__setattr__(self, "depth", float(self.depth))
        elif self.depth is not None:
            raise ValueError("Grid.depth is for 2D slabs only; a 3D grid takes z from lo/hi")
        object.__setattr__(self, "shape", shape)
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @property
    def dim(self) -> int:
        return len(self.shape)

    @cached_property  # (the solver asks for it hundreds of times a step)
    def spacing(self) -> tuple[float, ...]:
        """Cell size along each axis [m]."""
        return tuple((h - lo) / n for lo, h, n in zip(self.lo, self.hi, self.shape, strict=True))

    @cached_property
    def ncells(self) -> int:
        return int(np.prod(self.shape))

    @cached_property
    def cell_volume(self) -> float:
        """Volume of one cell [m^3] (2D: area times depth)."""
        v = float(np.prod(self.spacing))
        return v * self.depth if self.dim == 2 else v

    def face_area(self, d: int) -> float:
        """Area of a face normal to axis d [m^2] (2D: length times depth)."""
        return self.cell_volume / self.spacing[d]

    def face_shape(self, d: int) -> tuple[int, ...]:
        """Array shape of velocity component d (faces normal to axis d)."""
        return tuple(n + 1 if k == d else n for k, n in enumerate(self.shape))

    def cell_centers(self, k: int) -> np.ndarray:
        """Cell-centre coordinates along axis k, shape (shape[k],) [m]."""
        h = self.spacing[k]
        return self.lo[k] + h * (np.arange(self.shape[k]) + 0.5)

    def face_positions(self, k: int) -> np.ndarray:
        """Face coordinates along axis k, shape (shape[k] + 1,) [m]."""
        return self.lo[k] + self.spacing[k] * np.arange(self.shape[k] + 1)

    def cell_coordinates(self) -> np.ndarray:
        """Cell-centre positions, shape (*shape, dim) [m]."""
        axes = [self.cell_centers(k) for k in range(self.dim)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)

    def face_coordinates(self, d: int) -> np.ndarray:
        """Positions of the faces normal to axis d, shape (*face_shape(d), dim) [m]."""
        axes = [self.face_positions(k) if k == d else self.cell_centers(k) for k in range(self.dim)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
