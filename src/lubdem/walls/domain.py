"""The periodic domain."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
