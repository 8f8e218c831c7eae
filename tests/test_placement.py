"""Random placement: the grid-accelerated sequential addition places exactly what checking
every placed sphere would, inside the region and without overlap."""

import numpy as np
import pytest

from lubdem.placement import random_positions
from lubdem.testing import placement_reference


@pytest.mark.parametrize("radius_range, lo, hi, n", [
    ((0.9e-3, 1.1e-3), [0, 0, 0], [0.024, 0.024, 0.04], 1200),  # dense: many tries
    ((0.1e-3, 1.1e-3), [0, 0, 0], [0.02, 0.02, 0.02], 800),     # polydisperse
    ((0.2e-3, 1.0e-3), [-0.01, 0.0], [0.02, 0.03], 200),        # 2D
    ((1e-3, 1e-3), [0, 0, 0], [1.0, 2.0, 3.0], 60),             # sparse: coarse cells
])
def test_the_grid_places_what_checking_every_sphere_places(radius_range, lo, hi, n):
    radii = np.random.default_rng(1).uniform(*radius_range, n)
    rng_a, rng_b = np.random.default_rng(7), np.random.default_rng(7)
    x = random_positions(radii, lo, hi, rng_a)
    assert np.array_equal(x, placement_reference(radii, lo, hi, rng_b))
    assert rng_a.random() == rng_b.random()  # the generator left in the same state
    assert np.all(x - radii[:, None] >= np.asarray(lo)) and np.all(
        x + radii[:, None] <= np.asarray(hi))
    d = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    assert np.all(d >= radii[:, None] + radii[None, :])


def test_no_room_and_a_region_too_small_are_one_line_errors():
    with pytest.raises(ValueError, match="could not place particle .* enlarge the region"):
        random_positions(np.full(3000, 1e-3), [0, 0, 0], [0.01, 0.01, 0.01],
                         np.random.default_rng(0))
    with pytest.raises(ValueError, match="needs a finite region"):
        random_positions(np.full(3, 1e-3), [0, 0, 0], [np.inf, 0.01, 0.01],
                         np.random.default_rng(0))
    with pytest.raises(ValueError, match="smaller than a particle"):
        random_positions(np.full(3, 1e-3), [0, 0, 0], [1e-3, 0.01, 0.01],
                         np.random.default_rng(0))
