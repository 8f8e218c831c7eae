"""Pressure Poisson equation of the projection step, assembled and solved with SciPy.

For each cell i of volume V, continuity after the correction v = v* - a grad p reads

    sum_f c_f (p_i - p_nb(f)) = -V [div(e v*) + (e^{n+1} - e^n)/dt]_i  (+ c_f p_b on Outflow)

with one conductance per face c_f = e_f a_f A_f / dist_f [m^4 s/kg] (dist = h between two
cells, h/2 from a cell to an Outflow face whose pressure p_b is fixed; c = 0 on faces whose
normal velocity is prescribed). This is div(e a grad p) = div(e v*) + de/dt with the
porosity and the implicit drag (through a) inside the operator. The matrix is symmetric
positive semi-definite; without an Outflow face its constant null space is removed by pinning
cell 0 (its row and column) after the right-hand side is made compatible.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from lubdem.fluid.boundary import Outflow, Periodic

PRESSURE_SOLVERS = ("direct", "cg")


def _at(ndim, axis, index):
    sl = [slice(None)] * ndim
    sl[axis] = index
    return tuple(sl)


def has_dirichlet(faces) -> bool:
    return any(isinstance(bc, Outflow) for pair in faces for bc in pair)


def _face_entries(shape, faces, conductance):
    """(rows, cols, values) of sum_f c_f (p_i - p_nb), duplicates to be summed, before any
    pinning."""
    ndim = len(shape)
    idx = np.arange(int(np.prod(shape))).reshape(shape)
    rows, cols, vals = [], [], []

    def couple(i, j, c):
        i, j, c = i.ravel(), j.ravel(), c.ravel()
        rows.extend((i, j, i, j))
        cols.extend((i, j, j, i))
        vals.extend((c, c, -c, -c))

    for d in range(ndim):
        n = shape[d]
        c = conductance[d]
        lo_bc, hi_bc = faces[d]
        if n > 1:
            couple(idx[_at(ndim, d, slice(0, n - 1))], idx[_at(ndim, d, slice(1, n))],
                   c[_at(ndim, d, slice(1, n))])
            if isinstance(lo_bc, Periodic):
                couple(idx[_at(ndim, d, n - 1)], idx[_at(ndim, d, 0)], c[_at(ndim, d, 0)])
        for bc, cells, cf in ((lo_bc, idx[_at(ndim, d, 0)], c[_at(ndim, d, 0)]),
                              (hi_bc, idx[_at(ndim, d, n - 1)], c[_at(ndim, d, n)])):
            if isinstance(bc, Outflow):
                rows.append(cells.ravel())
                cols.append(cells.ravel())
                vals.append(cf.ravel())
    return tuple(np.concatenate(a) for a in (rows, cols, vals))


@dataclass(frozen=True, eq=False)
class PoissonPattern:
    """Where the face conductances enter the matrix of a grid ``shape`` with ``faces``
    (``PoissonPattern.of``): entry k is ``sign[k] * key[source[k]]``, ``key`` being every
    axis's conductances raveled and concatenated; without Outflow faces the entries of row
    and column 0 are dropped (``keep``) and one diagonal entry pins cell 0."""

    rows: np.ndarray
    cols: np.ndarray
    source: np.ndarray
    sign: np.ndarray
    keep: np.ndarray | None  # None: no pinned cell
    size: int

    @classmethod
    def of(cls, shape, faces) -> "PoissonPattern":
        # Conductance k + 1 on face k: each entry then reads +-(k + 1).
        labels, start = [], 1
        for d in range(len(shape)):
            fs = list(shape)
            fs[d] += 1
            labels.append(np.arange(start, start + int(np.prod(fs)), dtype=np.float64)
                          .reshape(fs))
            start += int(np.prod(fs))
        rows, cols, vals = _face_entries(shape, faces, labels)
        keep = None if has_dirichlet(faces) else (rows != 0) & (cols != 0)
        return cls(rows, cols, np.abs(vals).astype(np.intp) - 1, np.sign(vals), keep,
                   int(np.prod(shape)))

    def entries(self, key: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, values) of the matrix for conductances ``key``, duplicates to be
        summed."""
        vals = self.sign * key[self.source]
        if self.keep is None:
            return self.rows, self.cols, vals
        on_diag = self.rows == self.cols
        diag = np.bincount(self.rows[on_diag], weights=vals[on_diag], minlength=self.size)
        pin = float(np.mean(diag))  # any positive value works; this one keeps the scale
        return (np.append(self.rows[self.keep], 0), np.append(self.cols[self.keep], 0),
                np.append(vals[self.keep], pin if pin > 0 else 1.0))


def conductance_key(conductance) -> np.ndarray:
    """Every axis's face conductances, raveled and concatenated (``PoissonPattern``)."""
    return np.concatenate([c.ravel() for c in conductance])


def poisson_entries(shape, faces, conductance) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols, values) of sum_f c_f (p_i - p_nb) over the cells in C order, duplicates
    to be summed.

    conductance[d] has the face shape of axis d; on Outflow faces it multiplies (p_i - p_b) and
    lands on the diagonal only. Without Outflow faces, row and column 0 are replaced by a
    diagonal entry (the pinned cell).
    """
    return PoissonPattern.of(shape, faces).entries(conductance_key(conductance))


def upper_band(rows, cols, vals, size: int, width: int) -> np.ndarray:
    """The upper triangle of a symmetric matrix's entries in LAPACK's banded storage
    ((width + 1, size); ``scipy.linalg.cholesky_banded``), duplicates summed."""
    up = rows <= cols
    slot = (width + rows[up] - cols[up]) * size + cols[up]
    return np.bincount(slot, weights=vals[up], minlength=(width + 1) * size).reshape(
        width + 1, size)


#: The widest band [cells] factorised by banded Cholesky rather than SuperLU. Measured on one
#: core (random SPD conductances, an Outflow face): 80 x 16 cells 0.34 ms against 1.95 ms
#: (SuperLU, the ordering below), 80 x 24 1.24 against 3.76, 80 x 32 2.21 against 3.94,
#: 80 x 48 6.66 against 6.08; LAPACK's unblocked band code slows down beyond about 32.
BANDED_MAX_WIDTH = 32


@dataclass
class PressureSolve:
    """Sparse solve of the pressure equation, reusing work while the matrix is unchanged.

    method "direct": a factorisation kept until the conductances change (they change with dt,
    porosity and drag coefficient): banded Cholesky (``scipy.linalg.cholesky_banded``) where
    the matrix's band in C order is at most ``BANDED_MAX_WIDTH`` wide (2D grids with up to 32
    cells along the last axis and no periodic axis but the last), otherwise SuperLU
    (``scipy.sparse.linalg.splu``). Measured on one core: SuperLU 7 ms for 100 x 50 cells,
    0.13 s for 20^3, 1.8 s for 30^3, 13 s for 40^3; each solve with it 0.3 ms to 80 ms.
    method "cg": preconditioned conjugate gradients (``scipy.sparse.linalg.cg``, Jacobi
    preconditioner), warm-started from the previous pressure, to relative residual ``rtol``:
    no set-up cost, about 0.07 s (30^3) and 0.2 s (40^3) from a cold start at rtol 1e-10, so
    the better choice for 3D grids whose porosity or drag change every step.
    This is a cache, not state: results do not depend on it.
    """

    method: str = "direct"
    rtol: float = 1e-10
    maxiter: int | None = None
    _key: np.ndarray | None = field(default=None, repr=False)
    _matrix: sp.spmatrix | None = field(default=None, repr=False)
    _factor: object = field(default=None, repr=False)
    _precond: object = field(default=None, repr=False)
    _pattern: PoissonPattern | None = field(default=None, repr=False)

    def __post_init__(self):
        if self.method not in PRESSURE_SOLVERS:
            raise ValueError(
                f"pressure_solver = {self.method!r}: choose one of {PRESSURE_SOLVERS}"
            )
        if not 0.0 < self.rtol < 1.0:
            raise ValueError(f"pressure rtol = {self.rtol}: need 0 < rtol < 1")

    def operator(self, shape, faces, conductance) -> tuple[sp.spmatrix | None, bool]:
        """The matrix for these conductances (None where a banded factor replaces it);
        second item True when it was rebuilt."""
        key = conductance_key(conductance)
        if self._key is not None and np.array_equal(self._key, key):
            return self._matrix, False
        self._key = key
        self._factor = None
        self._precond = None
        if self._pattern is None or self._pattern.size != int(np.prod(shape)):
            self._pattern = PoissonPattern.of(shape, faces)  # (a solver's grid is fixed)
        rows, cols, vals = self._pattern.entries(key)
        size = self._pattern.size
        if self.method == "direct":
            width = int(np.abs(rows - cols).max(initial=0))
            if width <= BANDED_MAX_WIDTH:
                try:
                    band = sl.cholesky_banded(upper_band(rows, cols, vals, size, width),
                                              check_finite=False)
                    self._factor = _BandedFactor(band)
                    self._matrix = None
                    return None, True
                except np.linalg.LinAlgError:  # not positive definite: LU below
                    pass
        matrix = sp.coo_matrix((vals, (rows, cols)), shape=(size, size))
        self._matrix = matrix.tocsr() if self.method == "cg" else sp.csc_matrix(matrix)
        return self._matrix, True

    def solve(self, matrix: sp.spmatrix | None, rhs: np.ndarray,
              guess: np.ndarray) -> tuple[np.ndarray, int]:
        """Solution of matrix x = rhs; returns (x, iterations), iterations 0 for direct."""
        if self.method == "direct":
            if self._factor is None:
                # A symmetric ordering: 2-3x less fill than SuperLU's default COLAMD here.
                self._factor = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A")
            return self._factor.solve(rhs), 0
        if self._precond is None:
            inv_diag = 1.0 / matrix.diagonal()
            self._precond = spla.LinearOperator(matrix.shape, matvec=lambda x: inv_diag * x)
        count = [0]

        def callback(_):
            count[0] += 1

        try:
            x, flag = spla.cg(matrix, rhs, x0=guess, rtol=self.rtol, atol=0.0,
                              maxiter=self.maxiter, M=self._precond, callback=callback)
        except TypeError:  # SciPy < 1.12 names the relative tolerance ``tol``
            x, flag = spla.cg(matrix, rhs, x0=guess, tol=self.rtol, atol=0.0,
                              maxiter=self.maxiter, M=self._precond, callback=callback)
        if flag != 0:
            raise RuntimeError(
                f"pressure CG did not reach rtol = {self.rtol} in {count[0]} iterations "
                f"(flag {flag}); raise pressure maxiter or use pressure_solver='direct'"
            )
        return x, count[0]


@dataclass(frozen=True)
class _BandedFactor:
    """A banded Cholesky factor with SuperLU's ``solve``."""

    band: np.ndarray

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        return sl.cho_solve_banded((self.band, False), rhs, check_finite=False)
