"""Fluid-particle coupling: the fluid at rest without a grid (``StillFluid``) and two-way
coupling with the volume-averaged fluid on a grid (``GridFluid``): porosity deposition,
drag closures, interpolation and the exchange schedule."""

from lubdem.coupling.drag import DRAG_CLOSURES, di_felice, drag_closure, ergun_wen_yu, register_drag
from lubdem.coupling.grid_fluid import SCHEMES, CouplingInfo, GridFluid
from lubdem.coupling.interpolation import KERNELS, CellWeights, cell_weights, deposit, interpolate
from lubdem.coupling.porosity import MIN_POROSITY, PorosityField, cell_porosity
from lubdem.coupling.still_fluid import (StillFluid, rowe_exponent, schiller_naumann_cd,
                                        terminal_velocity)

__all__ = [
    "DRAG_CLOSURES",
    "KERNELS",
    "MIN_POROSITY",
    "SCHEMES",
    "CellWeights",
    "CouplingInfo",
    "GridFluid",
    "PorosityField",
    "StillFluid",
    "cell_porosity",
    "cell_weights",
    "deposit",
    "di_felice",
    "drag_closure",
    "ergun_wen_yu",
    "interpolate",
    "register_drag",
    "rowe_exponent",
    "schiller_naumann_cd",
    "terminal_velocity",
]
