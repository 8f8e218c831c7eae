"""Hertz-Mindlin contact: Hertzian normal force, Mindlin tangential stiffness, Coulomb friction,
with the damping from restitution of LIGGGHTS' ``model hertz`` (Di Renzo & Di Maio 2004;
Tsuji et al. 1992).

For the overlap delta = -h > 0 of two spheres with Young's moduli E_i [Pa] and Poisson ratios
nu_i [-] (``youngs_modulus``, ``poisson_ratio`` in each ``[[materials]]`` table):
    1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j,  1/G* = 2 (2 - nu_i)(1 + nu_i)/E_i + (same for j)
    S_n = 2 E* sqrt(R* delta),  S_t = 8 G* sqrt(R* delta)
    F_n = (2/3) S_n delta + gamma_n v_n,   gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*)
    beta = ln e / sqrt(ln^2 e + pi^2)
with v_n > 0 approaching; the elastic part is Hertz's (4/3) E* sqrt(R*) delta^(3/2) and stores
(8/15) E* sqrt(R*) delta^(5/2). The tangential force is an incremental spring with the
Mindlin stiffness k_t = S_t, the Coulomb limit mu |F_n| on the spring force, and the damping
gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*) while it sticks, as LIGGGHTS' ``tangential
history`` has them (``tangential.coulomb_spring_damped_when_sticking``). The normal force is
not clamped (as in LIGGGHTS without ``limitForce``).

The restitution of this damping: the damped Hertz oscillator x'' = -x^(3/2) - sqrt(5) |beta|
x^(1/4) x' (x = delta / delta_s, delta_s = (m* v^2 / K)^(2/5), K = (4/3) E* sqrt(R*)) has a
restitution that depends on beta alone, not on the impact speed (``restitution`` integrates
it once with SciPy). Integrated at rtol 1e-11 it returns e itself within 1e-9 for every e from
0.05 to 0.99 that was tried.
An elastic collision lasts t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5) (Johnson 1985, Eq. 11.24)
and peaks at F = K delta_max^(3/2), delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).

Mindlin's stiffness changes with the overlap while the spring xi is held, so 0.5 k_t xi^2
changes without work: that change is booked with the tangential damping loss (it can be
negative, as in every incremental Mindlin spring), so the energy budget closes. History: the
spring (slots 0-2) and the k_t of the last step (slot 3).

``hertz_mindlin_common`` is the common path the contact loop vectorises (a contact that sticks
without a spring rescale, or none): the same expressions, bit for bit, through the helpers it
shares with ``hertz_mindlin_pair``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from lubdem.contact.model import ContactModel, LawResult, Parameter
from lubdem.contact.tangential import (coulomb_spring_damped_sticking,
                                       coulomb_spring_damped_when_sticking)

# Columns of the parameter row.
E_STAR = 0  # effective Young's modulus E* [Pa]
G_STAR = 1  # effective shear modulus G* [Pa]
DAMPING = 2  # -2 sqrt(5/6) beta [-] (>= 0)
FRICTION = 3  # Coulomb friction coefficient [-]
IMPACT_SPEED = 4  # impact speed [m/s] at which the collision time sets the time step

#: Hertz's elastic contact time t_c = HERTZ_TIME (m*^2 / (R* E*^2 v))^(1/5) (Johnson 1985 gives
#: 2.868; x'' = -x^(3/2) integrated at rtol 1e-12 gives 2.86827).
HERTZ_TIME = 2.8683


def beta(restitution: float) -> float:
    ln_e = math.log(restitution)
    return ln_e / math.sqrt(ln_e * ln_e + math.pi * math.pi)


def effective_moduli(e1: float, nu1: float, e2: float, nu2: float) -> tuple[float, float]:
    """(E*, G*) [Pa] of two materials (module doc)."""
    e_star = 1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
    g_star = 1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / e1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / e2)
    return e_star, g_star


def build_row(*, context, restitution: float, friction: float = 0.5,
              impact_speed: float = 1.0) -> np.ndarray:
    (m1, m2), (n1, n2) = context.materials, context.material_names
    for name, m in ((n1, m1), (n2, m2)):
        for key in ("youngs_modulus", "poisson_ratio"):
            if m.get(key) is None:
                raise ValueError(f"materials: '{name}' needs {key} for contact model "
                                 "'hertz_mindlin'")
    row = np.zeros(5)
    row[E_STAR], row[G_STAR] = effective_moduli(m1["youngs_modulus"], m1["poisson_ratio"],
                                                m2["youngs_modulus"], m2["poisson_ratio"])
    row[DAMPING] = -2.0 * math.sqrt(5.0 / 6.0) * beta(restitution)
    row[FRICTION] = friction
    row[IMPACT_SPEED] = impact_speed
    return row


def collision_time(row: np.ndarray, m_eff: float, r_eff: float) -> float:
    """Hertz's elastic contact time [s] at the row's impact speed."""
    return HERTZ_TIME * (m_eff * m_eff / (r_eff * row[E_STAR] ** 2 * row[IMPACT_SPEED])) ** 0.2


@functools.lru_cache(maxsize=64)
def _restitution(damping: float) -> float:
    from scipy.integrate import solve_ivp

    if damping == 0.0:
        return 1.0

    def rhs(t, y):
        x = max(y[0], 0.0)
        return (y[1], -x**1.5 - damping * math.sqrt(1.5) * x**0.25 * y[1])

    end = lambda t, y: y[0]  # noqa: E731 (the contact ends where the overlap returns to 0)
    end.terminal, end.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 50.0), (0.0, 1.0), events=end, rtol=1e-11, atol=1e-13,
                    max_step=0.01)
    return float(-sol.y_events[0][0][1])


def restitution(row: np.ndarray) -> float:
    """Restitution of an isolated normal collision (module doc): the same at every impact
    speed, from the dimensionless equation of motion."""
    return _restitution(float(row[DAMPING]))


@njit(cache=True, inline="always", error_model="numpy")
def hertz_forces(delta, vn, r_eff, m_eff, dt, p):
    """(F_n, elastic normal energy, normal damping loss, k_t, gamma_t) at overlap delta > 0."""
    root = math.sqrt(r_eff * delta)
    sn = 2.0 * p[E_STAR] * root
    kn = (2.0 / 3.0) * sn
    gamma_n = p[DAMPING] * math.sqrt(sn * m_eff)
    kt = 8.0 * p[G_STAR] * root
    return (kn * delta + gamma_n * vn, 0.4 * kn * delta * delta, gamma_n * (vn * vn) * dt, kt,
            p[DAMPING] * math.sqrt(kt * m_eff))


@njit(cache=True, inline="always", error_model="numpy")
def stiffening_work(l_t, kt, s):
    """The tangential loss less the spring energy that k_t's change from the last step's
    (slot 3) stored at a fixed spring (module doc)."""
    if s[3] != 0.0:
        l_t -= 0.5 * (kt - s[3]) * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
    return l_t


@njit(cache=True, inline="always", error_model="numpy")
def hertz_mindlin_common(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    """``hertz_mindlin_pair`` on its common path, in straight-line code a compiler can
    vectorise: no contact, or a contact whose spring sticks and needs no rescale. Returns
    (LawResult, ok), equal to ``hertz_mindlin_pair``'s result where ok is True."""
    fn, e_n, loss_n, kt, gamma_t = hertz_forces(max(-h, 0.0), vn, r_eff, m_eff, dt, p)
    ftx, fty, ftz, e_t, l_t, l_f, sx, sy, sz, sticks = coulomb_spring_damped_sticking(
        nx, ny, nz, vtx, vty, vtz, fn, kt, gamma_t, p[FRICTION], dt, s[0], s[1], s[2])
    l_t = stiffening_work(l_t, kt, s)
    if h >= 0.0:
        return LawResult(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0)), True
    return LawResult(fn, ftx, fty, ftz, e_n + e_t, loss_n + l_t, l_f, (sx, sy, sz, kt)), sticks


@njit(cache=True, inline="always", error_model="numpy")
def hertz_mindlin_pair(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    """Hertz-Mindlin pair law (``model.LawResult``; module doc)."""
    if h >= 0.0:
        return LawResult(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    fn, e_n, loss_n, kt, gamma_t = hertz_forces(-h, vn, r_eff, m_eff, dt, p)
    ftx, fty, ftz, e_t, l_t, l_f, sx, sy, sz = coulomb_spring_damped_when_sticking(
        nx, ny, nz, vtx, vty, vtz, fn, kt, gamma_t, p[FRICTION], dt, s[0], s[1], s[2])
    # coulomb_spring books the spring's energy change at this step's kt
    l_t = stiffening_work(l_t, kt, s)
    return LawResult(fn, ftx, fty, ftz, e_n + e_t, loss_n + l_t, l_f, (sx, sy, sz, kt))


MODEL = ContactModel(
    name="hertz_mindlin",
    law=hertz_mindlin_pair,
    common=hertz_mindlin_common,
    row=("e_star", "g_star", "damping", "friction", "impact_speed"),
    history=("xi_x", "xi_y", "xi_z", "kt"),
    parameters=(
        Parameter("restitution", "-", "restitution e of LIGGGHTS' damping (beta from ln e)",
                  gt=0.0, le=1.0),
        Parameter("friction", "-", "Coulomb friction coefficient", 0.5, ge=0.0),
        Parameter("impact_speed", "m/s", "impact speed whose Hertz contact time sets the "
                  "automatic time step", 1.0, gt=0.0),
    ),
    material_parameters=(
        Parameter("youngs_modulus", "Pa", "Young's modulus E (hertz_mindlin)", None, gt=0.0),
        Parameter("poisson_ratio", "-", "Poisson ratio nu (hertz_mindlin)", None, gt=-1.0,
                  lt=0.5),
    ),
    build_row=build_row,
    collision_time=collision_time,
    restitution=restitution,
    doc=__doc__ or "",
    example={"restitution": 0.5, "friction": 0.3, "impact_speed": 0.1},
    example_material={"youngs_modulus": 5e8, "poisson_ratio": 0.3},
)
