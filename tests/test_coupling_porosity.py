"""Porosity deposition and particle-cell weights (lubdem.coupling.porosity, .interpolation;
issue 4, physics.md sec. 6), each in 2D (slab) and 3D. Tolerances state what was measured."""

import numpy as np
import pytest

from lubdem.coupling.interpolation import KERNELS, cell_weights, deposit, interpolate
from lubdem.coupling.porosity import cell_porosity, solid_volume, sphere_volume
from lubdem.fluid import Grid

DIMS = [2, 3]
D = 2e-3  # grain diameter [m]


def make_grid(dim, shape, h=3 * D, depth=D):
    hi = tuple(n * h for n in shape)
    if dim == 2:
        return Grid(lo=(0.0, 0.0), hi=hi, shape=shape, depth=depth)
    return Grid(lo=(0.0, 0.0, 0.0), hi=hi, shape=shape)


def random_particles(rng, grid, n, poke=True):
    """Polydisperse spheres (d in [0.5, 1] D) anywhere in the grid; with poke, centres may lie
    up to one radius outside (spheres through the walls)."""
    r = rng.uniform(0.25 * D, 0.5 * D, n)
    lo, hi = np.array(grid.lo), np.array(grid.hi)
    x = rng.uniform(lo, hi, (n, grid.dim))
    if poke:
        x[:5] = lo - 0.9 * r[:5, None]
        x[5:10] = hi + 0.9 * r[5:10, None]
    return x, r


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("dim", DIMS)
def test_deposition_conserves_particle_volume(dim, kernel, periodic, rng):
    """sum_c V_solid,c = sum_j V_j, with spheres poking through walls or wrapping round a
    periodic box; every weight row sums to 1. Measured relative error <= 2.8e-16 (sums) and
    2.2e-16 (rows); tolerance 1e-14."""
    shape = (5, 4) if dim == 2 else (5, 4, 3)
    grid = make_grid(dim, shape)
    x, r = random_particles(rng, grid, 400)
    w = cell_weights(grid, x, r, periodic=(periodic,) * dim, kernel=kernel)
    assert np.all(w.weights >= 0.0)
    assert np.max(np.abs(w.weights.sum(axis=1) - 1.0)) < 1e-14
    total = sphere_volume(r).sum()
    assert abs(solid_volume(w, r).sum() - total) < 1e-14 * total


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("dim", DIMS)
def test_porosity_changes_smoothly_as_a_particle_crosses_a_face(dim, kernel):
    """One grain moved along x through a face and a cell centre, in steps of delta = d/1000,
    once with y (and z) at a cell centre and once next to a y face (weights on 4 cells at
    once). The stated Lipschitz bound: |de_c| <= 1.5 (V_p/V_c) delta/d per step for "overlap"
    (the cap area over the sphere volume, 3/(4 r)), <= (V_p/V_c) delta/h for "hat". Measured:
    the largest step is 0.9999987 of the bound (overlap, at the face; the bound is tight) and
    1 + 1.4e-12 (hat); tolerance bound (1 + 1e-9). No jump anywhere: the largest step is
    1.5e-3 (V_p/V_c) for overlap, against the jump V_p/V_c of a particle moved whole."""
    h = 3 * D
    shape = (4, 3) if dim == 2 else (4, 3, 3)
    grid = make_grid(dim, shape, h=h)
    frac = sphere_volume(D / 2) / grid.cell_volume
    delta = D / 1000
    bound = 1.5 * frac * delta / D if kernel == "overlap" else frac * delta / h
    xs = np.arange(0.6 * h, 2.4 * h, delta)
    for y in (1.5 * h, h + 0.3 * D):
        x = np.full((xs.size, dim), 1.5 * h)
        x[:, 0] = xs
        x[:, 1] = y
        w = cell_weights(grid, x, [D / 2] * xs.size, kernel=kernel)
        solid = np.zeros((xs.size, grid.ncells))  # row i: the one grain at position i
        np.add.at(solid, (np.arange(xs.size)[:, None], w.cells), w.weights * frac)
        steps = np.abs(np.diff(solid, axis=0)).max(axis=1)
        assert steps.max() <= bound * (1 + 1e-9)
        if y == 1.5 * h:
            assert steps.max() > 0.99 * bound  # the bound is the real rate, not a loose one
        if kernel == "overlap":
            assert steps.max() < 2e-3 * frac


@pytest.mark.parametrize("dim", DIMS)
def test_slab_and_cell_volume(dim):
    """A sphere well inside one cell: 1 - e = V_p / V_c with V_c = dx dy depth in 2D (the
    sphere keeps its 3D volume) and dx dy dz in 3D; measured 7e-18 absolute (V_p/V_c = 0.039 and
    0.019), tolerance 1e-15."""
    shape = (3, 3) if dim == 2 else (3, 3, 3)
    grid = make_grid(dim, shape, h=3 * D, depth=1.5 * D)
    x = np.full((1, dim), 4.5 * D)
    w = cell_weights(grid, x, [D / 2])
    e = cell_porosity(grid, w, [D / 2]).porosity
    vc = (3 * D) ** 2 * (1.5 * D if dim == 2 else 3 * D)
    centre = (1,) * dim
    assert abs(1.0 - e[centre] - sphere_volume(D / 2) / vc) < 1e-15
    assert np.count_nonzero(e < 1.0) == 1


@pytest.mark.parametrize("dim", DIMS)
def test_lower_clamp_is_applied_and_reported(dim, rng):
    """Too many grains in one cell: porosity clamped at min_porosity (default 0.3, here also
    0.45) and the count of clamped cells reported; the raw value is kept."""
    shape = (3, 2) if dim == 2 else (3, 2, 2)
    grid = make_grid(dim, shape, h=1.2 * D, depth=D)
    x = np.full((6, dim), 0.6 * D) + rng.uniform(-0.05, 0.05, (6, dim)) * D
    w = cell_weights(grid, x, [D / 2] * 6)
    for clamp in (0.3, 0.45):
        field = cell_porosity(grid, w, [D / 2] * 6, min_porosity=clamp)
        assert field.min_raw < clamp
        assert field.clamped_cells == int(np.count_nonzero(field.raw < clamp)) >= 1
        assert field.porosity.min() == clamp
        assert np.all(field.porosity[field.raw >= clamp] == field.raw[field.raw >= clamp])
    with pytest.raises(ValueError, match="min_porosity"):
        cell_porosity(grid, w, [D / 2] * 6, min_porosity=0.0)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("dim", DIMS)
def test_deposit_and_interpolate_use_the_same_weights(dim, kernel, rng):
    """Adjointness, sum_c deposit(q)_c f_c = sum_j q_j interpolate(f)_j, for vectors q and f
    (what makes the momentum exchange sum to zero); measured 2.3e-17 relative, tolerance 1e-13.
    A constant field interpolates to 2.2e-16 relative (tolerance 1e-15); "hat" also a linear
    one away from the walls (measured 2.2e-16 relative, tolerance 1e-12)."""
    shape = (6, 5) if dim == 2 else (6, 5, 4)
    grid = make_grid(dim, shape)
    x, r = random_particles(rng, grid, 200)
    w = cell_weights(grid, x, r, kernel=kernel)
    q = rng.normal(size=(200, dim))
    f = rng.normal(size=(*shape, dim))
    lhs = np.sum(deposit(w, q) * f)
    rhs = np.sum(q * interpolate(w, f))
    assert abs(lhs - rhs) < 1e-13 * np.sum(np.abs(q) * np.abs(interpolate(w, np.abs(f))))
    assert np.allclose(interpolate(w, np.full(shape, 0.7)), 0.7, rtol=1e-15, atol=0)
    if kernel == "hat":
        lin = grid.cell_coordinates() @ np.arange(1.0, dim + 1)
        inner = np.all((x > np.array(grid.lo) + 1.5 * D) & (x < np.array(grid.hi) - 1.5 * D),
                       axis=1)
        got = interpolate(w, lin)[inner]
        want = (x @ np.arange(1.0, dim + 1))[inner]
        assert np.max(np.abs(got - want)) < 1e-12 * np.max(np.abs(want))


def test_weight_errors_name_the_problem():
    grid = make_grid(3, (3, 3, 3), h=1.5 * D)
    with pytest.raises(ValueError, match="exceeds the cell size"):
        cell_weights(grid, [[2 * D, 2 * D, 2 * D]], [D])
    with pytest.raises(ValueError, match="outside the fluid grid"):
        cell_weights(grid, [[-2 * D, 2 * D, 2 * D]], [D / 2])
    with pytest.raises(ValueError, match="kernel"):
        cell_weights(grid, [[2 * D, 2 * D, 2 * D]], [D / 2], kernel="gauss")
