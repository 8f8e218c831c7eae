"""The contact loop's vectorised common path gives the full law's numbers wherever it holds."""

import numpy as np
import pytest
from numba import njit

from lubdem.contact.dispatch import pair_law, pair_law_common, param_row
from lubdem.forces import FMA
from lubdem.materials import ContactSpec, Fluid, Material, build_tables

R = 1e-3  # sphere radius [m]
SHELL = 1e-4  # lubrication shell per sphere [m]
DT = 1e-6  # [s]


@njit(error_model="numpy", fastmath=FMA)
def both_paths(model, params, inputs, hist):
    """For each row of inputs (h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff) and hist
    (5 slots): ok, and the outputs (fn, ft x3, 4 energies, 4 history slots, film impulse) of
    the common path and of the full law, compiled as the loop compiles them (FMA)."""
    n = inputs.shape[0]
    ok = np.zeros(n, np.bool_)
    common = np.zeros((n, 13))
    full = np.zeros((n, 13))
    p = param_row(params, 0)
    for k in range(n):
        a = inputs[k]
        s = (hist[k, 0], hist[k, 1], hist[k, 2], hist[k, 3], hist[k, 4])
        fn, ftx, fty, ftz, e1, e2, e3, e4, sn, jf, good = pair_law_common(
            model, a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], DT, p,
            s[:4])
        ok[k] = good
        for q, val in enumerate((fn, ftx, fty, ftz, e1, e2, e3, e4, sn[0], sn[1], sn[2],
                                 sn[3], jf)):
            common[k, q] = val
        fn, ftx, fty, ftz, e1, e2, e3, e4, sn, jf = pair_law(
            model, a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], DT, p, s)
        for q, val in enumerate((fn, ftx, fty, ftz, e1, e2, e3, e4, sn[0], sn[1], sn[2],
                                 sn[3], jf)):
            full[k, q] = val
    return ok, common, full


def random_pairs(n, rng):
    """Pair states across the cases the laws tell apart: gaps from deep overlap to beyond
    the shells, approach speeds from creeping to fast, springs from none to sliding, and the
    dashpot state before contact (0), in contact (1) and with a prepayment (1 + f)."""
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    vt = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-6, 0, (n, 1))
    vt -= np.sum(vt * normal, axis=1)[:, None] * normal
    h = np.concatenate([-10.0 ** rng.uniform(-9, -5, n // 2),
                        rng.uniform(-2e-6, 2 * SHELL, n - n // 2)])
    vn = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 0, n)
    m_eff = 0.5 * 4.0 / 3.0 * np.pi * R**3 * 2650.0
    inputs = np.column_stack([h, normal, vn, vt, np.full(n, 0.5 * R), np.full(n, m_eff)])
    spring = rng.normal(size=(n, 3)) * 10.0 ** rng.uniform(-12, -6, (n, 1))
    tilt = rng.random(n) < 0.5  # half the springs off the tangent plane, as after a rotation
    spring[~tilt] -= np.sum(spring[~tilt] * normal[~tilt], axis=1)[:, None] * normal[~tilt]
    state = rng.choice([0.0, 1.0, 1.3], size=n, p=[0.2, 0.6, 0.2])
    hist = np.column_stack([spring, state, np.zeros(n)])
    return inputs, hist


@pytest.mark.parametrize("model", ["kelvin_voigt", "lubrication_paper", "lubrication_rough"])
def test_common_path_equals_the_full_law_bitwise(model):
    params = dict(restitution=0.5, collision_time=1e-4)
    params["friction" if model == "kelvin_voigt" else "wet_friction"] = 0.3
    tables = build_tables([Material("grain", 2650.0, SHELL)], ContactSpec(model, params),
                          fluid=Fluid(1e-3, 1000.0))
    inputs, hist = random_pairs(20000, np.random.default_rng(7))
    ok, common, full = both_paths(tables.model[0, 0], tables.flat_params, inputs, hist)
    assert np.array_equal(common[ok], full[ok])
    # Not vacuous: the common path holds for thousands of these pairs (most of a settled
    # bed's), and is refused for every kind that needs the full law.
    assert ok.sum() > 1000 and not ok.all()
    assert not np.array_equal(common[~ok], full[~ok])  # and its numbers would be wrong there
    overlap = inputs[:, 0] < 0
    assert ok[overlap & (hist[:, 3] == 0.0)].sum() == 0  # first step in contact
    # The film acts in a pass of its own (lubdem.film): apart, every model's law is the
    # solid contact's, no force on the common path.
    apart = inputs[:, 0] > 0
    assert ok[apart].all() and not common[apart][:, :4].any()
