"""The reference curves of analysis.restitution against the values quoted in physics.md."""

import math

import numpy as np
import pytest

from lubdem.analysis import restitution as theory


def test_symmetric_closed_form_matches_the_quoted_example():
    L = math.log(100.0)  # e_d = 0.97, h_0 / h_min = 100
    assert theory.critical_stokes(0.97, L) == pytest.approx(9.35, abs=0.005)
    assert theory.closed_form_restitution(50.0, 0.97, L) == pytest.approx(0.789, abs=5e-4)
    assert theory.closed_form_restitution(5.0, 0.97, L) == 0.0


@pytest.mark.parametrize("st_l,expect", [(10, 0.030), (20, 0.174), (50, 0.497), (100, 0.705),
                                         (200, 0.839), (1000, 0.966)])
def test_legendre_correlation_values(st_l, expect):
    assert theory.legendre_restitution(st_l, 1.0) == pytest.approx(expect, abs=5e-4)


def test_film_log_width_per_model():
    assert theory.film_log_width("lubrication_paper", 1.0, 0.01) == pytest.approx(math.log(100))
    assert theory.film_log_width("lubrication_rough", 1.0, 0.01) == pytest.approx(
        math.log(100) + 1)
    assert theory.film_log_width("kelvin_voigt", 1.0, 0.01) == 0.0


def test_critical_stokes_from_points_brackets_the_transition():
    st = np.array([2.0, 4.0, 8.0, 16.0, 32.0])
    e = np.array([0.0, 0.0, 0.0, 0.2, 0.5])
    assert theory.critical_stokes_from_points(st, e) == pytest.approx(math.sqrt(8 * 16))
    assert math.isnan(theory.critical_stokes_from_points(st, np.ones(5)))
