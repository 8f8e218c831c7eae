"""Pressure Poisson equation of the projection step, assembled and solved with SciPy sparse.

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


def poisson_matrix(shape, faces, conductance) -> sp.csc_matrix:
    """Assemble sum_f c_f (p_i - p_nb) as a sparse (ncells, ncells) matrix.

    conductance[d] has the face shape of axis d; on Outflow faces it multiplies (p_i - p_b) and
    lands on the diagonal only. Without Outflow faces, row and column 0 are replaced by a
    diagonal entry (the pinned cell).
    """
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
    rows, cols, vals = (np.concatenate(a) for a in (rows, cols, vals))
    size = idx.size
    if not has_dirichlet(faces):
        keep = (rows != 0) & (cols != 0)
        on_diag = rows == cols
        diag = np.bincount(rows[on_diag], weights=vals[on_diag], minlength=size)
        pin = float(np.mean(diag))  # any positive value works; this one keeps the scale
        rows = np.append(rows[keep], 0)
        cols = np.append(cols[keep], 0)
        vals = np.append(vals[keep], pin if pin > 0 else 1.0)
    return sp.csc_matrix(sp.coo_matrix((vals, (rows, cols)), shape=(size, size)))


@dataclass
class PressureSolve:
    """Sparse solve of the pressure equation, reusing work while the matrix is unchanged.

    method "direct": SuperLU factorisation (``scipy.sparse.linalg.splu``), kept until the
    conductances change (they change with dt, porosity and drag coefficient). Measured on one
    core: factorisation 7 ms for 100 x 50 cells, 0.13 s for 20^3, 1.8 s for 30^3, 13 s for
    40^3; each solve with it 0.3 ms to 80 ms.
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

    def __post_init__(self):
        if self.method not in PRESSURE_SOLVERS:
            raise ValueError(
                f"pressure_solver = {self.method!r}: choose one of {PRESSURE_SOLVERS}"
            )
        if not 0.0 < self.rtol < 1.0:
            raise ValueError(f"pressure rtol = {self.rtol}: need 0 < rtol < 1")

    def operator(self, shape, faces, conductance) -> tuple[sp.spmatrix, bool]:
        """The matrix for these conductances; second item True when it was rebuilt."""
        key = np.concatenate([c.ravel() for c in conductance])
        if self._key is not None and np.array_equal(self._key, key):
            return self._matrix, False
        self._key = key
        self._matrix = poisson_matrix(shape, faces, conductance)
        if self.method == "cg":
            self._matrix = self._matrix.tocsr()  # faster products than CSC
        self._factor = None
        self._precond = None
        return self._matrix, True

    def solve(self, matrix: sp.spmatrix, rhs: np.ndarray,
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
