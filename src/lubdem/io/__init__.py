"""Output of lubdem runs: VTK files for ParaView and the HDF5 run file."""

from .h5 import (RunFile, frame_count, read_config_text, read_fluid_frame, read_frame,
                 read_series, read_walls)
from .vtk import PvdIndex, write_grid_vtr, write_particles_vtp, write_surface_vtp

__all__ = [
    "PvdIndex",
    "RunFile",
    "frame_count",
    "read_config_text",
    "read_fluid_frame",
    "read_frame",
    "read_series",
    "read_walls",
    "write_grid_vtr",
    "write_particles_vtp",
    "write_surface_vtp",
]
