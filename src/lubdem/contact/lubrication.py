"""Lubricated submerged contact (Tomac & Gutierrez 2013, Eqs. 8, 19-21; Davis, Serayssol &
Hinch 1986, J. Fluid Mech. 163).

For a surface gap 0 < h < h_0 (h_0 = s_i + s_j, the lubrication shells; s_i for a wall) the
squeeze film pushes back with
    F_lub = 6 pi mu R*^2 v_n / h                 [N]
(mu [Pa s] the fluid viscosity from the run's fluid section, R* [m] the reduced radius,
v_n [m/s] the approach speed, > 0 approaching), opposing approach and separation alike. On
real contact (h <= 0) the Kelvin-Voigt law of ``kelvin_voigt.py`` acts, with the wet friction
coefficient in place of the dry one. The 1/h singularity is regularised in two named ways:

``lubrication_paper``: F_lub for h_c < h < h_0 and none below h_c (nor in overlap), where
    the cut-off h_c = cutoff_ratio * R* (default 1e-3, the same roughness length as below).
``lubrication_rough``: the coefficient frozen at its value at h_min = roughness_ratio * R*
    for 0 < h < h_min (F = 6 pi mu R*^2 v_n / h_min; Zhang et al. 2005, as in Yade), none in
    overlap.

Time integration without a stability limit: since F_lub = c(h) v_n with v_n = -dh/dt, its
impulse over a time interval depends only on the gaps at its ends,
    J = integral F dt = G(h_start) - G(h_end),   G(h) = integral c(h) dh,
with c = 6 pi mu R*^2 / h in the band (so G = 6 pi mu R*^2 ln h there). Each force
evaluation stands for the kick interval [t - dt/2, t + dt/2], over which the gap runs from
h + v_n dt/2 to h - v_n dt/2; the law applies F = J / dt for that interval, exact for the
regularised force whatever dt. A purely dissipative force cannot reverse the relative
motion, so |J| is capped at m* |v_n|; this is what stops the unregularised approach at
h_0 exp(-St) instead of letting one step cross the last gap.

Energy: the film's loss is booked after the step's closing kick, as J v_n(t_n+1), from the
impulse J the loop stores in the pair's history (``forces.film_work``): exact for the scheme
even when the film relaxes the motion within a step, where J times the predictor v_n is not.

Parameter row: the Kelvin-Voigt columns (``kelvin_voigt.K_N`` ... ``FRICTION``, the latter
holding the wet friction) and the columns below. The film forces here combine with the solid
contact of ``kelvin_voigt.kelvin_voigt_pair`` in ``dispatch.pair_law``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lubdem.contact import kelvin_voigt as kv

VISCOSITY = kv.NPARAM  # fluid dynamic viscosity mu [Pa s]
SHELL_GAP = kv.NPARAM + 1  # h_0 = s_i + s_j: gap below which the film acts [m]
FLOOR_RATIO = kv.NPARAM + 2  # h_c / R* (paper) or h_min / R* (rough) [-]
NPARAM = kv.NPARAM + 3

#: Default roughness (and cut-off) length relative to R*, as in Yade.
DEFAULT_ROUGHNESS_RATIO = 1e-3
#: Default lubrication shell thickness s relative to the particle radius: the film force's
#: lubrication form is the leading term of the exact sphere-wall resistance for h << R, within
#: about 14 % at h = 0.1 R: the next terms of Cox & Brenner (1967), (1/5)(h/R) ln(R/h) + 0.97 h/R,
#: add 0.14 there (Brenner 1961; Cox & Brenner 1967).
DEFAULT_SHELL_RATIO = 0.1


def build_row(*, context, restitution: float, wet_friction: float,
              stiffness: float | None = None, collision_time: float | None = None,
              tangential_stiffness_ratio: float = 2.0 / 7.0,
              tangential_damping_ratio: float = 0.0, floor_ratio: float) -> np.ndarray:
    """Parameter row; ``context`` supplies the fluid viscosity and the pair's shell gap."""
    if context is None or context.viscosity is None:
        raise ValueError("lubrication models need a [fluid] section with the viscosity")
    row = np.zeros(NPARAM)
    row[: kv.NPARAM] = kv.build_row(
        restitution=restitution, friction=wet_friction, stiffness=stiffness,
        collision_time=collision_time, tangential_stiffness_ratio=tangential_stiffness_ratio,
        tangential_damping_ratio=tangential_damping_ratio)
    row[VISCOSITY] = context.viscosity
    row[SHELL_GAP] = context.shell_gap
    row[FLOOR_RATIO] = floor_ratio
    return row


def build_paper_row(*, context, cutoff_ratio: float = DEFAULT_ROUGHNESS_RATIO, **params):
    return build_row(context=context, floor_ratio=cutoff_ratio, **params)


def build_rough_row(*, context, roughness_ratio: float = DEFAULT_ROUGHNESS_RATIO, **params):
    return build_row(context=context, floor_ratio=roughness_ratio, **params)


def interaction_range(row: np.ndarray) -> float:
    return float(row[SHELL_GAP])


@njit(cache=True, inline="always", error_model="numpy")
def paper_film_integral(h_start, h_end, h0, hc):
    """(G(h_start) - G(h_end)) / (6 pi mu R*^2) for F = c/h on hc < h < h0, else 0."""
    a = min(max(h_start, hc), h0)
    b = min(max(h_end, hc), h0)
    if a == b:
        return 0.0
    if b <= 0.0:  # unregularised (hc = 0) and the interval reaches contact
        return math.inf
    if a <= 0.0:
        return -math.inf
    return math.log(a / b)


@njit(cache=True, inline="always", error_model="numpy")
def _rough_g(h, h0, hm):
    if h >= h0:
        return math.log(h0 / hm)
    if h >= hm:
        return math.log(h / hm)
    if h > 0.0:
        return h / hm - 1.0
    return -1.0


@njit(cache=True, inline="always", error_model="numpy")
def rough_film_integral(h_start, h_end, h0, hm):
    """(G(h_start) - G(h_end)) / (6 pi mu R*^2) for F = c/h on hm < h < h0, c/hm below."""
    return _rough_g(h_start, h0, hm) - _rough_g(h_end, h0, hm)


@njit(cache=True, inline="always", error_model="numpy")
def film_is_idle(h, vn, dt, p):
    """True where both film laws give exactly no force: the gap stays in overlap
    (h + |v_n| dt/2 <= 0) or beyond the shells (h - |v_n| dt/2 >= h_0) over the kick interval,
    so both ends of the film integral clamp to the same value."""
    half = 0.5 * abs(vn) * dt
    return h + half <= 0.0 or h - half >= p[SHELL_GAP]


@njit(cache=True, inline="always", error_model="numpy")
def film_impulse_force(film, vn, r_eff, m_eff, dt, p):
    """F_lub [N] from the film integral over the kick interval. Its energy loss is booked
    after the kick, from the impulse F dt the loop stores (``forces.film_work``)."""
    impulse = 6.0 * math.pi * p[VISCOSITY] * r_eff * r_eff * film
    cap = m_eff * abs(vn)
    if impulse > cap:
        impulse = cap
    elif impulse < -cap:
        impulse = -cap
    return impulse / dt


@njit(cache=True, inline="always", error_model="numpy")
def paper_film_force(h, vn, r_eff, m_eff, dt, p):
    """Film force with an explicit cut-off h_c = cutoff_ratio R* [N]."""
    half = 0.5 * vn * dt
    film = paper_film_integral(h + half, h - half, p[SHELL_GAP], p[FLOOR_RATIO] * r_eff)
    return film_impulse_force(film, vn, r_eff, m_eff, dt, p)


@njit(cache=True, inline="always", error_model="numpy")
def rough_film_force(h, vn, r_eff, m_eff, dt, p):
    """Film force frozen below h_min = roughness_ratio R* [N]."""
    half = 0.5 * vn * dt
    film = rough_film_integral(h + half, h - half, p[SHELL_GAP], p[FLOOR_RATIO] * r_eff)
    return film_impulse_force(film, vn, r_eff, m_eff, dt, p)
