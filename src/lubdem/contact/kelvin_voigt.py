"""Kelvin-Voigt contact: linear normal spring-dashpot plus Coulomb tangential spring.

Normal force for overlap delta = -h > 0 (Tomac & Gutierrez 2013, Eq. 21):
    F_n = k_n delta + c_n v_n,    c_n = 2 zeta sqrt(m* k_n)
with v_n > 0 approaching. From a dry restitution e_d:
    zeta = -ln e_d / sqrt(pi^2 + ln^2 e_d)
and the stiffness either given, or derived per pair from a collision time t_c:
    k_n = m* (pi^2 + ln^2 e_d) / t_c^2   (so that t_c = pi / (omega0 sqrt(1 - zeta^2))).
The total normal force is *not* clamped: near separation the dashpot can make it slightly
attractive, which is what gives e = e_d exactly for an isolated pair.

Time discretisation of the dashpot jump: c_n v_n switches on and off discontinuously at
delta = 0, which would make the restitution first-order in dt. Each force evaluation stands for
the kick interval [t - dt/2, t + dt/2]; the dashpot force is weighted by the fraction phi of
that interval spent in contact, estimated from delta and v_n. On the first evaluation in
contact phi also takes the part of the previous interval that was in contact; on the predicted
last one it prepays the part of the next interval, and the prepayment (kept in history slot 3)
is refunded if the pair turns out to be still in contact. The dashpot impulse is then exact to
first order and e converges to e_d at second order in dt.

Parameter row (``PARAMS``): see the column constants below; units in the names' comments.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lubdem.contact.model import ContactModel, LawResult, Parameter
from lubdem.contact.tangential import coulomb_spring, coulomb_spring_sticking

# Columns of the parameter row.
K_N = 0  # normal stiffness [N/m]
K_N_PER_MASS = 1  # stiffness per reduced mass [1/s^2]: k = K_N + K_N_PER_MASS * m*
ZETA = 2  # normal damping ratio [-]
KT_RATIO = 3  # k_t / k_n [-]
ZETA_T = 4  # tangential damping ratio [-]: c_t = 2 zeta_t sqrt(m* k_t)
FRICTION = 5  # Coulomb friction coefficient [-]
NPARAM = 6


def damping_ratio(restitution: float) -> float:
    """zeta(e_d) of the linear spring-dashpot, e_d in (0, 1]."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution must be in (0, 1], got {restitution}")
    ln_e = math.log(restitution)
    return -ln_e / math.sqrt(math.pi**2 + ln_e**2)


def build_row(*, restitution: float, friction: float, stiffness: float | None = None,
              collision_time: float | None = None, tangential_stiffness_ratio: float = 2.0 / 7.0,
              tangential_damping_ratio: float = 0.0) -> np.ndarray:
    """Parameter row from physical inputs: exactly one of stiffness [N/m] or collision_time [s]."""
    if (stiffness is None) == (collision_time is None):
        raise ValueError("give exactly one of stiffness or collision_time")
    row = np.zeros(NPARAM)
    zeta = damping_ratio(restitution)
    row[ZETA] = zeta
    if stiffness is not None:
        row[K_N] = stiffness
    else:
        row[K_N_PER_MASS] = (math.pi**2 + math.log(restitution) ** 2) / collision_time**2
    row[KT_RATIO] = tangential_stiffness_ratio
    row[ZETA_T] = tangential_damping_ratio
    row[FRICTION] = friction
    return row


def restitution(row: np.ndarray) -> float:
    """Restitution coefficient of an isolated collision, exp(-zeta pi / sqrt(1 - zeta^2))."""
    zeta = row[ZETA]
    return math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta))


def collision_time(row: np.ndarray, m_eff: float, r_eff: float = 0.0) -> float:
    """Duration [s] of an isolated normal collision of reduced mass m_eff [kg] (any
    reduced radius r_eff [m])."""
    k = row[K_N] + row[K_N_PER_MASS] * m_eff
    zeta = row[ZETA]
    return math.pi / (math.sqrt(k / m_eff) * math.sqrt(1.0 - zeta * zeta))


@njit(cache=True, inline="always", error_model="numpy")
def steady_dashpot(delta, vn, k, zeta, m_eff, dt, state):
    """(steady, F_n [N], elastic energy [J], dashpot loss over the step [J]) of a contact
    well inside its overlap and staying there over the kick interval (steady): phi = 1 and no
    prepayment, so the new state is 1. ``spring_dashpot``'s arguments."""
    # The loss is cn (vn vn) dt, not (cn vn) vn dt: a product shared with the force would
    # stop the compiler fusing it into an FMA there (forces.FMA) only with the bookkeeping
    # on, and the trajectory would then depend on the bookkeeping at round-off level.
    cn = 2.0 * zeta * math.sqrt(m_eff * k)
    steady = state == 1.0 and 2.0 * delta >= abs(vn) * dt and (
        vn >= 0.0 or (delta + vn * dt) * m_eff > 0.5 * k * delta * dt * dt)
    return steady, k * delta + cn * vn, 0.5 * k * delta * delta, cn * (vn * vn) * dt


@njit(cache=True, inline="always", error_model="numpy")
def spring_dashpot(delta, vn, k, zeta, m_eff, dt, state):
    """Return (F_n [N], elastic energy [J], dashpot loss over the step [J], new state) for
    overlap delta [m] and approach speed vn [m/s].

    The dashpot is weighted by the in-contact fraction phi of the kick interval (module doc);
    ``state`` is 0 before contact, else 1 + the fraction prepaid for the next interval.
    """
    steady, fn, e_el, loss = steady_dashpot(delta, vn, k, zeta, m_eff, dt, state)
    if steady:
        return fn, e_el, loss, 1.0
    cn = 2.0 * zeta * math.sqrt(m_eff * k)
    travel = abs(vn) * dt
    ratio = delta / travel if travel > 0.0 else 1e300
    phi = min(1.0, 0.5 + ratio)
    if state == 0.0:
        phi += min(1.0, max(0.0, ratio - 0.5))
    else:
        phi -= state - 1.0
    prepay = 0.0
    if vn < 0.0 and delta + vn * dt - 0.5 * k * delta / m_eff * dt * dt <= 0.0:
        prepay = min(1.0, max(0.0, ratio - 0.5))
        phi += prepay
    cn *= phi
    return k * delta + cn * vn, e_el, cn * (vn * vn) * dt, 1.0 + prepay


@njit(cache=True, inline="always", error_model="numpy")
def kelvin_voigt_common(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    """``kelvin_voigt_pair`` on its common path, in straight-line code that a compiler can
    vectorise: no contact, or a steady contact whose spring sticks and needs no rescale.
    Returns (LawResult, ok); the result equals ``kelvin_voigt_pair``'s where ok is True and
    is meaningless elsewhere."""
    kn = p[K_N] + p[K_N_PER_MASS] * m_eff
    steady, fn, e_n, l_n = steady_dashpot(-h, vn, kn, p[ZETA], m_eff, dt, s[3])
    kt = p[KT_RATIO] * kn
    ct = 2.0 * p[ZETA_T] * math.sqrt(m_eff * kt) if p[ZETA_T] != 0.0 else 0.0
    ftx, fty, ftz, e_t, l_t, l_f, sx, sy, sz, sticks = coulomb_spring_sticking(
        nx, ny, nz, vtx, vty, vtz, fn, kt, ct, p[FRICTION], dt, s[0], s[1], s[2])
    if h >= 0.0:
        return LawResult(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0)), True
    return (LawResult(fn, ftx, fty, ftz, e_n + e_t, l_n + l_t, l_f, (sx, sy, sz, 1.0)),
            steady and sticks)


@njit(cache=True, inline="always", error_model="numpy")
def kelvin_voigt_pair(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    """Kelvin-Voigt pair law (``model.LawResult``); history: the tangential spring (slots
    0-2) and the dashpot's sub-step state (slot 3)."""
    if h >= 0.0:
        return LawResult(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0))
    kn = p[K_N] + p[K_N_PER_MASS] * m_eff
    fn, e_n, l_n, state = spring_dashpot(-h, vn, kn, p[ZETA], m_eff, dt, s[3])
    kt = p[KT_RATIO] * kn
    ct = 2.0 * p[ZETA_T] * math.sqrt(m_eff * kt) if p[ZETA_T] != 0.0 else 0.0
    ftx, fty, ftz, e_t, l_t, l_f, sx, sy, sz = coulomb_spring(
        nx, ny, nz, vtx, vty, vtz, fn, kt, ct, p[FRICTION], dt, s[0], s[1], s[2]
    )
    return LawResult(fn, ftx, fty, ftz, e_n + e_t, l_n + l_t, l_f, (sx, sy, sz, state))


def _one_stiffness(values: dict) -> None:
    if (values.get("stiffness") is None) == (values.get("collision_time") is None):
        raise ValueError("give exactly one of stiffness [N/m] or collision_time [s]")


#: The keys of the solid contact, shared with the lubrication models on this contact.
SOLID_PARAMETERS = (
    Parameter("restitution", "-", "dry restitution e_d of an isolated collision", gt=0.0, le=1.0),
    Parameter("stiffness", "N/m", "normal stiffness k_n (or give collision_time)", None, gt=0.0),
    Parameter("collision_time", "s", "duration t_c of a collision; k_n then derived per pair",
              None, gt=0.0),
    Parameter("tangential_stiffness_ratio", "-", "k_t / k_n", 2.0 / 7.0, gt=0.0),
    Parameter("tangential_damping_ratio", "-", "zeta_t: c_t = 2 zeta_t sqrt(m* k_t)", 0.0,
              ge=0.0, le=1.0),
    Parameter("friction", "-", "Coulomb friction coefficient", 0.5, ge=0.0),
)

MODEL = ContactModel(
    name="kelvin_voigt",
    law=kelvin_voigt_pair,
    common=kelvin_voigt_common,
    row=("k_n", "k_n_per_mass", "zeta", "kt_ratio", "zeta_t", "friction"),
    history=("xi_x", "xi_y", "xi_z", "dashpot"),
    parameters=SOLID_PARAMETERS,
    build_row=lambda *, context, **values: build_row(**values),
    collision_time=collision_time,
    check=_one_stiffness,
    restitution=restitution,
    doc=__doc__ or "",
    example={"restitution": 0.5, "collision_time": 1e-4, "friction": 0.3},
)
