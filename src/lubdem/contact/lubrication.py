"""Lubricated submerged contact (Tomac & Gutierrez 2013, Eqs. 8, 19-21; Davis, Serayssol &
Hinch 1986, J. Fluid Mech. 163).

For a surface gap 0 < h < h_0 (h_0 = s_i + s_j, the lubrication shells; s_i for a wall) the
squeeze film pushes back with
    F_lub = 6 pi mu R*^2 v_n / h                 [N]
(mu [Pa s] the fluid viscosity from the run's fluid section, R* [m] the reduced radius,
v_n [m/s] the approach speed, > 0 approaching), opposing approach and separation alike. On
real contact (h <= 0) the solid model acts (Kelvin-Voigt by default), with the wet friction
coefficient in place of the dry one. The 1/h singularity is regularised in two named ways:

``lubrication_paper``: F_lub for h_c < h < h_0 and none below h_c (nor in overlap), where
    the cut-off h_c = cutoff_ratio * R* (default 1e-3, the same roughness length as below).
``lubrication_rough``: the coefficient frozen at its value at h_min = roughness_ratio * R*
    for 0 < h < h_min (F = 6 pi mu R*^2 v_n / h_min; Zhang et al. 2005, as in Yade), none in
    overlap.

Time integration (``lubdem.film``): since F_lub = c(h) v_n with v_n = -dh/dt, the film's
impulse over a time interval depends only on the gaps at its ends,
    J = integral F dt = C [G(h_start) - G(h_end)],   C = 6 pi mu R*^2,
with G(h) = integral c(h) dh / C (ln h in the band, linear below h_min for the rough variant,
constant outside). The film is evaluated after every other force of the step, from the gap h
at t_n+1 and the approach speed u that the pair would have over the next drift without it
(the closing kick and the next opening kick of all other forces applied). The end gap is
implicit: the film's own impulse slows the drift, so h_end = h - dt (u - J / m~) and
    J = C [G(h) - G(h - dt (u - J / m~))]                                  (1)
is solved for J (``film_impulse``): one root, between 0 and m~ u, because the right side
falls as J grows. In the limit c dt / m~ >> 1 this is the backward-Euler damper
J = c dt u_end, which relaxes the approach without overshoot however stiff the film; where
the film is weak it is the exact impulse over the drift. The impulses of one approach add up to
C [G(h_entry) - G(h_last)] (the sum telescopes), which gives the closed-form restitution.

A grain with several films: m~ is the pair's reduced mass with each body's mass divided by the
number of films it takes part in this step (a wall's is infinite). By Cauchy-Schwarz the
impulses, applied together, then take no more kinetic energy from the grains than each pair's
(1) would alone: the update is dissipative for any number of films and any dt. J is further
kept between 0 and 2 m~ w, w the approach speed at t_n+1 before the film, so that the booked
loss J . v(t_n+1) of every step is >= 0 (``film.film_pass``).

Either film acts on any solid model (``[contact] solid = "..."``, Kelvin-Voigt by default),
whose friction coefficient is then the wet one (``wet_friction``). The film has a parameter
row of its own (the columns below); the solid model keeps its row and its law.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lubdem.contact.model import Film, Parameter

# Columns of the film's parameter row (``ContactTables.film_params``).
VISCOSITY = 0  # fluid dynamic viscosity mu [Pa s]
SHELL_GAP = 1  # h_0 = s_i + s_j: gap below which the film acts [m]
FLOOR_RATIO = 2  # h_c / R* (paper) or h_min / R* (rough) [-]
FILM_ROW = 3

#: The film of a pair type (``ContactTables.film``): none, or which G the film pass takes.
NO_FILM, FILM_PAPER, FILM_ROUGH = 0, 1, 2

#: Default roughness (and cut-off) length relative to R*, as in Yade.
DEFAULT_ROUGHNESS_RATIO = 1e-3
#: Default lubrication shell thickness s relative to the particle radius: the film force's
#: lubrication form is the leading term of the exact sphere-wall resistance for h << R, within
#: about 14 % at h = 0.1 R: the next terms of Cox & Brenner (1967), (1/5)(h/R) ln(R/h) + 0.97 h/R,
#: add 0.14 there (Brenner 1961; Cox & Brenner 1967).
DEFAULT_SHELL_RATIO = 0.1


def film_row(context, floor_ratio: float) -> np.ndarray:
    """The film's parameter row; ``context`` (``model.PairContext``) supplies the fluid
    viscosity and the pair's shell gap."""
    if context is None or context.viscosity is None:
        raise ValueError("lubrication models need a [fluid] section with the viscosity")
    row = np.zeros(FILM_ROW)
    row[VISCOSITY] = context.viscosity
    row[SHELL_GAP] = context.shell_gap
    row[FLOOR_RATIO] = floor_ratio
    return row


def log_width_paper(shell_gap: float, floor_gap: float) -> float:
    """L = ln(h_0 / h_c): no film below the cut-off."""
    return math.log(shell_gap / floor_gap)


def log_width_rough(shell_gap: float, floor_gap: float) -> float:
    """L = ln(h_0 / h_min) + 1: the frozen coefficient adds one unit below h_min."""
    return math.log(shell_gap / floor_gap) + 1.0


FILMS = (
    Film("lubrication_paper", FILM_PAPER,
         Parameter("cutoff_ratio", "-", "cut-off h_c / R*: no film below h_c",
                   DEFAULT_ROUGHNESS_RATIO, ge=0.0, lt=1.0),
         log_width_paper, "squeeze film with an explicit cut-off h_c (the paper's model)"),
    Film("lubrication_rough", FILM_ROUGH,
         Parameter("roughness_ratio", "-", "roughness h_min / R*: the coefficient frozen below",
                   DEFAULT_ROUGHNESS_RATIO, gt=0.0, lt=1.0),
         log_width_rough, "squeeze film frozen below the roughness length h_min (as in Yade)"),
)


@njit(cache=True, inline="always", error_model="numpy")
def paper_g(y, h0, hc):
    """(G, dG/dy) of ``lubrication_paper`` at gap y: ln y on hc < y < h0, constant
    outside (G = -inf below a zero cut-off)."""
    if y >= h0:
        return math.log(h0), 0.0
    if y > hc:
        return math.log(y), 1.0 / y
    if hc > 0.0:
        return math.log(hc), 0.0
    return -math.inf, math.inf


@njit(cache=True, inline="always", error_model="numpy")
def rough_g(y, h0, hm):
    """(G, dG/dy) of ``lubrication_rough`` at gap y: ln(y/hm) on hm < y < h0, y/hm - 1 on
    0 < y < hm (the coefficient frozen at its value at hm), constant outside."""
    if y >= h0:
        return math.log(h0 / hm), 0.0
    if y >= hm:
        return math.log(y / hm), 1.0 / y
    if y > 0.0:
        return y / hm - 1.0, 1.0 / hm
    return -1.0, 0.0


@njit(cache=True, inline="always", error_model="numpy")
def film_g(rough, y, h0, floor):
    """G and its slope for either model: ``rough`` selects ``rough_g``."""
    if rough:
        return rough_g(y, h0, floor)
    return paper_g(y, h0, floor)


#: Iterations of the safeguarded Newton solve of Eq. (1); it converges in a few (concave G).
FILM_SOLVE_ITERATIONS = 60
#: Change of the end gap, relative to it (or to the floor h_min / h_c), at which the solve
#: stops: a few roundings of y, below which Newton's steps are noise.
FILM_SOLVE_TOLERANCE = 8 * 2.0**-52


@njit(cache=True, error_model="numpy")
def film_impulse(rough, h, u, m_film, r_eff, dt, p):
    """Film impulse J [N s] (> 0 repulsive) over the next drift, the root of Eq. (1) (module
    doc): h [m] the gap now, u [m/s] the approach speed without the film, m_film [kg] the
    pair's share of inertia m~, r_eff [m] R*, dt [s]; p the parameter row.

    Solved for the end gap y in phi(y) = kappa (y - y0) + G(y) - G(h) = 0, kappa =
    m~ / (C dt), y0 = h - u dt the end gap without the film. phi rises, so the root lies
    between y0 (phi <= 0 there for u > 0, >= 0 for u < 0) and the explicit estimate
    y_e = y0 + (G(h) - G(y0)) / kappa (the film's impulse over the unslowed drift; phi has
    the other sign there), clipped to h. Newton's method from y_e, kept inside that
    bracket (a step reaching its ends, or a non-finite phi, bisects instead: at the paper
    model's cut-off G is not concave, and Newton could cycle between the ends)."""
    h0 = p[SHELL_GAP]
    floor = p[FLOOR_RATIO] * r_eff
    if u == 0.0:
        return 0.0
    y0 = h - u * dt
    if min(h, y0) >= h0:  # the drift stays beyond the shell
        return 0.0
    c = 6.0 * math.pi * p[VISCOSITY] * r_eff * r_eff
    kappa = m_film / (c * dt)
    g_h = film_g(rough, h, h0, floor)[0]
    y = y0 + (g_h - film_g(rough, y0, h0, floor)[0]) / kappa
    if not math.isfinite(y):  # (G(y0) = -inf: a zero cut-off and a drift to contact)
        y = h
    lo, hi = (y0, min(y, h)) if u > 0.0 else (max(y, h), y0)
    y = min(max(y, lo), hi)
    for _ in range(FILM_SOLVE_ITERATIONS):
        g, slope = film_g(rough, y, h0, floor)
        phi = kappa * (y - y0) + g - g_h
        if phi <= 0.0:
            lo = max(lo, y)
        if phi >= 0.0:
            hi = min(hi, y)
        tol = FILM_SOLVE_TOLERANCE * max(abs(y), floor)
        if phi == 0.0 or hi - lo <= tol:
            break
        y_new = y - phi / (kappa + slope)
        if y_new == y:  # converged to rounding
            break
        if not (math.isfinite(phi) and lo < y_new < hi):
            y_new = 0.5 * (lo + hi)
        done = abs(y_new - y) <= tol
        y = y_new
        if done:
            break
    # J from whichever side of (1) rounds less at the root: C [G(h) - G(y)] where the film
    # is weak there (G' < kappa), m~ (y - y0) / dt where it is stiff and y barely moves.
    g, slope = film_g(rough, y, h0, floor)
    j = c * (g_h - g) if slope <= kappa else m_film * (y - y0) / dt
    # The root lies in [y0, h]: J between 0 and m~ u, rounding aside.
    if u > 0.0:
        return min(m_film * u, max(0.0, j))
    return max(m_film * u, min(0.0, j))
