"""Plane walls, boxes made of planes, and the periodic domain.

A wall is an infinite plane through ``point`` with unit ``normal`` pointing into the region
where particles live. It may translate at a prescribed constant ``velocity`` [m/s]; its
position at time t is ``point + velocity * t`` (computed, not accumulated, so it is exact and
restart-safe). In 2D the plane is a line in the x-y plane; arrays keep three components with
z = 0 so one kernel serves both dimensions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Walls:
    point: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (w, 3) at t = 0 [m]
    normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (w, 3) unit
    velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (w, 3) [m/s]
    type: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))  # material index
    names: list[str] = field(default_factory=list)

    @property
    def count(self) -> int:
        return self.point.shape[0]

    def add_plane(self, point, normal, *, velocity=(0, 0, 0), type: int = 0, name: str = "") -> None:
        p, nrm, vel = (np.zeros(3) for _ in range(3))
        p[: len(point)] = point
        nrm[: len(normal)] = normal
        vel[: len(velocity)] = velocity
        norm = np.linalg.norm(nrm)
        if norm == 0:
            raise ValueError(f"wall '{name}': normal must be non-zero")
        self.point = np.vstack([self.point, p])
        self.normal = np.vstack([self.normal, nrm / norm])
        self.velocity = np.vstack([self.velocity, vel])
        self.type = np.append(self.type, np.int32(type)).astype(np.int32)
        self.names.append(name or f"wall{self.count - 1}")

    def add_box(self, lo, hi, *, dim: int, type: int = 0, name: str = "box",
                skip_axes: tuple[bool, ...] = ()) -> None:
        """Inward-facing planes on the 2*dim faces of [lo, hi]; axes in ``skip_axes`` get none
        (used for periodic axes)."""
        for a in range(dim):
            if a < len(skip_axes) and skip_axes[a]:
                continue
            e = np.zeros(3)
            e[a] = 1.0
            self.add_plane(lo[:dim], e, type=type, name=f"{name}_lo{'xyz'[a]}")
            self.add_plane(hi[:dim], -e, type=type, name=f"{name}_hi{'xyz'[a]}")

    def points_at(self, t: float) -> np.ndarray:
        return self.point + self.velocity * t


@dataclass(frozen=True)
class Domain:
    """Axis-aligned simulation domain. Only periodic axes need finite bounds.

    ``lo``/``hi`` [m] bound the periodic images; for non-periodic axes they are informative
    (particles beyond them are not wrapped).
    """

    dim: int
    lo: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hi: tuple[float, float, float] = (0.0, 0.0, 0.0)
    periodic: tuple[bool, bool, bool] = (False, False, False)

    def lengths(self) -> np.ndarray:
        """Period along each axis, 0 where not periodic (3 entries) [m]."""
        return np.array(
            [(self.hi[a] - self.lo[a]) if self.periodic[a] else 0.0 for a in range(3)]
        )

    def lo_array(self) -> np.ndarray:
        return np.array(self.lo, dtype=np.float64)
