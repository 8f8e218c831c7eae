"""Fluid-particle coupling: fluid forces on particles (grid-free now; grid coupling planned)."""

from lubdem.coupling.still_fluid import StillFluid, schiller_naumann_cd, terminal_velocity

__all__ = ["StillFluid", "schiller_naumann_cd", "terminal_velocity"]
