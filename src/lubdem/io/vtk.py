"""ParaView-readable output: particle and wall-surface ``.vtp`` PolyData frames, fluid-grid
``.vtr`` rectilinear grids, and ``.pvd`` indexes.

The ``.vtp`` files are written with pyevtk's low-level :class:`pyevtk.vtk.VtkFile`
API using raw binary *appended* data (native byte order, UInt64 block headers).
Every file is written to a temporary file in the target directory and moved into
place with :func:`os.replace`, so readers never see a partially written file.
"""

from __future__ import annotations

import os
import uuid
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping

import numpy as np
from pyevtk.vtk import VtkFile, VtkPolyData, np_to_vtk

from lubdem.io.files import replace_atomic, writing

__all__ = ["write_particles_vtp", "write_surface_vtp", "write_grid_vtr", "PvdIndex"]


def _as_vtk_array(a: np.ndarray, name: str, n: int) -> np.ndarray:
    """Return ``a`` as a C-contiguous, native-endian array of shape (n,) or (n, 3).

    Integers keep their integer type (bool becomes uint8); other types become float64.
    2-component vectors are padded with a zero third component.
    """
    a = np.asarray(a)
    if a.dtype == np.bool_:
        a = a.astype(np.uint8)
    elif a.dtype.kind in "iu":
        a = a.astype(a.dtype.newbyteorder("="), copy=False)
    else:
        a = a.astype(np.float64, copy=False)
    if a.ndim == 2 and a.shape[1] == 2:
        a = np.hstack([a, np.zeros((a.shape[0], 1), dtype=a.dtype)])
    if a.shape[:1] != (n,) or not (a.ndim == 1 or (a.ndim == 2 and a.shape[1] == 3)):
        raise ValueError(f"array {name!r} has shape {a.shape}; expected ({n},), ({n}, 2) or ({n}, 3)")
    if a.dtype.name not in np_to_vtk:
        raise TypeError(f"array {name!r} has unsupported dtype {a.dtype}")
    return np.ascontiguousarray(a)


def write_particles_vtp(
    path: str | os.PathLike,
    positions: np.ndarray,
    point_data: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """Write particles as a VTK PolyData file with one vertex cell per point.

    Parameters
    ----------
    path : target file name, must end in ``.vtp`` (used verbatim).
    positions : (n, 2) or (n, 3) particle centres [m]; 2D input is padded with z = 0.
    point_data : name -> (n,) scalar or (n, 2|3) vector array (2D vectors padded to 3).
        Integer arrays (e.g. ids) are stored as integers, everything else as Float64.

    Returns the final :class:`pathlib.Path`. Works for n = 0.
    """
    n = np.asarray(positions).shape[0]
    return _write_vtp(path, positions, "Verts", np.arange(n, dtype=np.int64),
                      np.arange(1, n + 1, dtype=np.int64), point_data or {}, {})


def write_surface_vtp(path: str | os.PathLike, points: np.ndarray, triangles: np.ndarray,
                      cell_data: Mapping[str, np.ndarray] | None = None) -> Path:
    """Write a triangulated surface as VTK PolyData: points (np, 3) [m], triangles (nt, 3)
    point indices, cell_data name -> (nt,) or (nt, 3) per triangle. Works for nt = 0."""
    tris = np.ascontiguousarray(triangles, dtype=np.int64).reshape(-1, 3)
    nt = tris.shape[0]
    return _write_vtp(path, points, "Polys", tris.ravel(),
                      3 * np.arange(1, nt + 1, dtype=np.int64), {}, cell_data or {})


def _write_vtp(path, positions, cells: str, conn: np.ndarray, offs: np.ndarray,
               point_data: Mapping[str, np.ndarray], cell_data: Mapping[str, np.ndarray]) -> Path:
    """A PolyData file of points and one kind of cells (``cells``: "Verts" or "Polys", given
    by connectivity and end offsets), written to a temporary file and moved into place."""
    path = Path(path)
    if path.suffix != ".vtp":
        raise ValueError(f"path must end in '.vtp', got {path}")
    pos = np.asarray(positions, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] not in (2, 3):
        raise ValueError(f"positions must have shape (n, 2) or (n, 3), got {pos.shape}")
    n = pos.shape[0]
    ncells = offs.shape[0]
    pos = _as_vtk_array(pos, "positions", n)
    pdata = {k: _as_vtk_array(v, k, n) for k, v in point_data.items()}
    cdata = {k: _as_vtk_array(v, k, ncells) for k, v in cell_data.items()}

    with writing(path):  # (OSErrors name the file)
        base = path.parent / f".{path.stem}.{uuid.uuid4().hex}.tmp"
        w = VtkFile(str(base), VtkPolyData)  # pyevtk appends ".vtp" itself
        tmp = Path(w.filename)
        blocks: list[np.ndarray] = []  # appended in the same order as the headers

        def header(name: str, a: np.ndarray) -> None:
            ncomp = 1 if a.ndim == 1 else a.shape[1]
            w.addHeader(name, a.dtype.name, a.shape[0], ncomp)
            blocks.append(a)

        try:
            w.openGrid()
            # strings: pyevtk's openPiece treats integer 0 as "not given"
            counts = {"nverts": str(ncells)} if cells == "Verts" else {"npolys": str(ncells)}
            w.openPiece(npoints=str(n), **counts)
            w.openData("Point")
            for name, a in pdata.items():
                header(name, a)
            w.closeData("Point")
            w.openData("Cell")
            for name, a in cdata.items():
                header(name, a)
            w.closeData("Cell")
            w.openElement("Points")
            header("points", pos)
            w.closeElement("Points")
            w.openElement(cells)
            header("connectivity", conn)
            header("offsets", offs)
            w.closeElement(cells)
            w.closePiece()
            w.closeGrid()
            for a in blocks:
                w.appendHeader(a.dtype.name, a.shape[0], 1 if a.ndim == 1 else a.shape[1])
                w.xml.stream.write(a.tobytes(order="C"))  # interleaved xyz, as VTK expects
            w.save()
            os.replace(tmp, path)
        except BaseException:
            w.xml.stream.close()
            tmp.unlink(missing_ok=True)
            raise
    return path


class PvdIndex:
    """A ParaView ``.pvd`` collection listing one dataset per output time.

    The whole index is rewritten atomically after every :meth:`add`, so after a
    crash it is valid up to the last added frame. A new index starts empty
    (an existing file at ``path`` is overwritten on the first ``add``).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.entries: list[tuple[float, str]] = []

    def add(self, time: float, file: str | os.PathLike) -> None:
        """Record dataset ``file`` at simulation time ``time`` [s] and rewrite the index."""
        rel = os.path.relpath(Path(file).absolute(), self.path.absolute().parent)
        self.entries.append((float(time), Path(rel).as_posix()))
        self._write()

    def _write(self) -> None:
        root = ET.Element("VTKFile", type="Collection", version="0.1")
        coll = ET.SubElement(root, "Collection")
        for t, f in self.entries:
            ET.SubElement(coll, "DataSet", timestep=repr(t), group="", part="0", file=f)
        ET.indent(root)
        replace_atomic(self.path, lambda tmp: ET.ElementTree(root).write(
            tmp, encoding="utf-8", xml_declaration=True))


def write_grid_vtr(path: str | os.PathLike, nodes: list[np.ndarray],
                   cell_data: Mapping[str, np.ndarray]) -> Path:
    """Write a rectilinear grid (``.vtr``) with cell data, atomically.

    nodes: 1-D node coordinates [m] per axis (two or three axes; a 2D grid gets one cell
    layer in z from 0 to ``nodes[2]`` if given, else of unit thickness).
    cell_data: name -> (*shape,) scalar or (*shape, dim) vector array (dim 2 padded to 3).
    """
    from pyevtk.hl import gridToVTK

    path = Path(path)
    if path.suffix != ".vtr":
        raise ValueError(f"path must end in '.vtr', got {path}")
    axes = [np.ascontiguousarray(n, dtype=np.float64) for n in nodes]
    if len(axes) == 2:
        axes.append(np.array([0.0, 1.0]))
    shape = tuple(len(a) - 1 for a in axes)
    data = {}
    for name, arr in cell_data.items():
        a = np.asarray(arr, dtype=np.float64)
        # A 2D grid's fields are (nx, ny[, 2]) whether or not its layer's nodes are given.
        vector = a.size != int(np.prod(shape))
        a = a.reshape(*shape, a.shape[-1]) if vector else a.reshape(shape)
        if vector:
            comps = [a[..., c] for c in range(a.shape[-1])]
            comps += [np.zeros(shape)] * (3 - len(comps))
            data[name] = tuple(np.asfortranarray(c) for c in comps)
        else:
            data[name] = np.asfortranarray(a)
    base = path.parent / f".{path.stem}.{uuid.uuid4().hex}.tmp"
    with writing(path):
        try:
            written = Path(gridToVTK(str(base), *axes, cellData=data))
            os.replace(written, path)
        except BaseException:
            Path(f"{base}.vtr").unlink(missing_ok=True)
            raise
    return path
