"""The pressure equation's direct solve (lubdem.fluid.pressure): the banded Cholesky factor
and SuperLU solve the assembled system alike, on every kind of boundary."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from lubdem.fluid import NoSlip, Outflow, Periodic
from lubdem.fluid.pressure import BANDED_MAX_WIDTH, PressureSolve, poisson_entries

WALLS = (NoSlip(), NoSlip())
OPEN = (NoSlip(), Outflow())
LOOP = (Periodic(), Periodic())


@pytest.mark.parametrize("shape, faces, banded", [
    ((12, 8), (OPEN, WALLS), True),            # an Outflow face
    ((12, 8), (WALLS, WALLS), True),           # closed: cell 0 pinned
    ((12, 8), (WALLS, LOOP), True),            # periodic along the last axis
    ((12, 8), (LOOP, OPEN), False),            # periodic along the first: a wide band
    ((6, 40), (OPEN, WALLS), False),           # wider than BANDED_MAX_WIDTH
    ((5, 4, 3), (OPEN, WALLS, LOOP), True),    # 3D, a narrow cross-section
])
def test_direct_solve_matches_the_assembled_system(shape, faces, banded, rng):
    conductance = []
    for d in range(len(shape)):
        fs = list(shape)
        fs[d] += 1
        conductance.append(rng.uniform(0.2, 1.0, fs))
    rows, cols, vals = poisson_entries(shape, faces, conductance)
    size = int(np.prod(shape))
    matrix = sp.csc_matrix(sp.coo_matrix((vals, (rows, cols)), shape=(size, size)))
    rhs = rng.standard_normal(size)
    if not any(isinstance(bc, Outflow) for pair in faces for bc in pair):
        rhs[0] = 0.0  # the pinned cell (solver._solve_pressure)
    solve = PressureSolve("direct")
    op, rebuilt = solve.operator(shape, faces, conductance)
    assert rebuilt and (op is None) == banded
    assert (int(np.abs(rows - cols).max()) <= BANDED_MAX_WIDTH) == banded
    x, iterations = solve.solve(op, rhs, np.zeros(size))
    reference = spla.spsolve(matrix, rhs)
    # Both factorisations are backward stable: measured 6e-16 to 9e-15 in both norms.
    assert iterations == 0
    assert np.abs(x - reference).max() <= 1e-12 * np.abs(reference).max()
    assert np.abs(matrix @ x - rhs).max() <= 1e-12 * np.abs(rhs).max()
    again, rebuilt = solve.operator(shape, faces, [c.copy() for c in conductance])
    assert not rebuilt and solve.solve(again, rhs, x)[0].tobytes() == x.tobytes()
