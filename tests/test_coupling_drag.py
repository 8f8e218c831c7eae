"""Drag closures (lubdem.coupling.drag; physics.md sec. 5): every registered closure through
the generic checks, then each against its formula, its single-particle limit and Ergun's law.
Tolerances state what was measured."""

import math

import numpy as np
import pytest

from lubdem.coupling.drag import (
    DRAG_CLOSURES,
    di_felice,
    drag_closure,
    ergun_wen_yu,
    particle_coefficient,
)
from lubdem.coupling.still_fluid import schiller_naumann_cd

D = 2e-3
RHO = 1000.0
VP = math.pi * D**3 / 6


@pytest.mark.parametrize("name", sorted(DRAG_CLOSURES))
def test_every_closure_is_finite_and_nonnegative(name):
    """beta >= 0 and finite over e in [0.3, 1], slip in [0, 10] m/s, including zero slip
    (the Stokes limit) and e = 1 (beta = 0: no particles)."""
    e, slip = np.meshgrid(np.linspace(0.3, 1.0, 36), np.r_[0.0, np.geomspace(1e-6, 10, 30)])
    for mu in (1e-3, 1e-2, 2.5e-2):
        beta = drag_closure(name)(e, slip, D, RHO, mu)
        assert np.all(np.isfinite(beta)) and np.all(beta >= 0.0)
        assert np.all(beta[e == 1.0] == 0.0)
        assert np.all(beta[e < 1.0] > 0.0)


@pytest.mark.parametrize("re", [0.05, 1.0, 7.3, 28.7, 567.0, 999.0, 1001.0, 5000.0])
def test_ergun_wen_yu_single_particle_limit(re):
    """One particle in a large cell (e -> 1): V_p beta / (1 - e) U = Cd (pi d^2/4) (1/2)
    rho_f |U| U with the Schiller-Naumann Cd (the 3/4 of physics.md's Eq. 16 erratum; 4/3
    would give 16/9 of it). At 1 - e = 1e-9 the measured relative difference is <= 2.7e-9,
    what the e^-1.7 factor and Re_p = rho e |U| d / mu leave (at most 2.7 (1 - e));
    tolerance 3e-9."""
    mu = 1e-3
    u = re * mu / (RHO * D)
    e = 1.0 - 1e-9
    force = particle_coefficient(ergun_wen_yu(e, u, D, RHO, mu), e, VP) * u
    want = schiller_naumann_cd(re) * math.pi * D**2 / 4 * 0.5 * RHO * u * u
    assert abs(force / want - 1.0) < 3e-9


def test_ergun_wen_yu_dilute_formula():
    """e >= 0.8: the particle force is Cd(Re_p) (pi d^2/8) rho_f |U| U e^-1.7 with
    Re_p = rho_f e |U| d / mu (Eqs. 16-18); measured equal to 4.4e-16 relative
    (tolerance 1e-14)."""
    mu = 1e-2
    for e in (0.8, 0.9, 0.99):
        for u in (1e-4, 0.05, 0.5, 20.0):
            re = RHO * e * u * D / mu
            want = schiller_naumann_cd(re) * math.pi * D**2 / 8 * RHO * u * u * e**-1.7
            got = particle_coefficient(ergun_wen_yu(e, u, D, RHO, mu), e, VP) * u
            assert abs(got / want - 1.0) < 1e-14


@pytest.mark.parametrize("mu, u_s, dp_dl", [(1e-3, 1.161e-2, 3555.0), (1e-2, 0.194e-2, 4123.0)])
def test_ergun_reproduces_ergun_law(mu, u_s, dp_dl):
    """Frozen bed at e = 0.4, interstitial slip U = U_s / e: -e dp/dx = beta U gives
    dP/L = beta U_s / e^2, Ergun's 150 mu (1-e)^2 U_s/(e^3 d^2) + 1.75 rho (1-e) U_s^2/(e^3 d):
    measured equal to 2.2e-16 relative (tolerance 1e-14); physics.md's rounded values
    (3555, 4123 Pa/m) to 8.4e-5 and 1.5e-5 relative (tolerance 2e-4). Eq. 15 read with
    interstitial U would give 13,033 Pa/m in the first case: also checked."""
    e = 0.4
    got = ergun_wen_yu(e, u_s / e, D, RHO, mu) * u_s / e**2
    ergun = (150 * mu * (1 - e) ** 2 * u_s / (e**3 * D**2)
             + 1.75 * RHO * (1 - e) * u_s**2 / (e**3 * D))
    assert abs(got / ergun - 1.0) < 1e-14
    assert abs(got / dp_dl - 1.0) < 2e-4
    if mu == 1e-3:
        printed = (150 * mu * (1 - e) ** 2 / (e**3 * D**2)
                   + 1.75 * RHO * (1 - e) * (u_s / e) / (e**3 * D)) * u_s / e
        assert abs(printed - 13033.0) < 1.0


@pytest.mark.parametrize("re", [0.05, 1.0, 28.7, 567.0, 5000.0])
def test_di_felice_single_particle_limit_and_formula(re):
    """Di Felice at e -> 1: (1/8) Cd rho_f pi d^2 |U| U with Dallavalle's
    Cd = (0.63 + 4.8/sqrt(Re))^2 (measured 2.7e-9 relative at 1 - e = 1e-9, at most
    2.7 (1 - e); tolerance 3e-9); at e = 0.6 the per-particle force is the formula's,
    e^(2 - chi) with chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2/2), Re = rho d e |U| / mu
    (measured 2.2e-16, tolerance 1e-13)."""
    mu = 1e-3
    u = re * mu / (RHO * D)
    cd = (0.63 + 4.8 / math.sqrt(re)) ** 2
    e = 1.0 - 1e-9
    got = particle_coefficient(di_felice(e, u, D, RHO, mu), e, VP) * u
    assert abs(got / (cd * RHO * math.pi * D**2 / 8 * u * u) - 1.0) < 3e-9
    e = 0.6
    re_e = RHO * D * e * u / mu
    chi = 3.7 - 0.65 * math.exp(-((1.5 - math.log10(re_e)) ** 2) / 2)
    cd = (0.63 + 4.8 / math.sqrt(re_e)) ** 2
    want = cd * RHO * math.pi * D**2 / 8 * e ** (2 - chi) * u * u
    got = particle_coefficient(di_felice(e, u, D, RHO, mu), e, VP) * u
    assert abs(got / want - 1.0) < 1e-13


def test_unknown_closure_names_the_choices():
    with pytest.raises(ValueError, match="di_felice"):
        drag_closure("gidaspow")
    with pytest.raises(ValueError, match="porosity must be < 1"):
        particle_coefficient(1.0, 1.0, VP)
