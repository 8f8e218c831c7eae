"""Drag closures of the grid coupling: registered pure functions (physics.md sec. 5).

Every closure has the signature

    beta = closure(porosity, slip, diameter, fluid_density, viscosity)

porosity e [-] in (0, 1]; slip |U| [m/s], the magnitude of the interstitial slip between
particle and fluid velocity (U = u_p - v, v the interstitial fluid velocity of Eq. 9);
diameter d [m]; fluid_density rho_f [kg/m^3]; viscosity mu [Pa s]; NumPy arrays broadcast.
It returns the interphase momentum coefficient beta [kg/(m^3 s)]: f_b = beta U is the force
per unit MIXTURE volume of the particles on the fluid (the +f_b of Eq. 9), and a particle of
volume V_p in it feels the drag V_p beta (v - u_p) / (1 - e) (Eq. 12), so its force
coefficient is ``particle_coefficient`` = V_p beta / (1 - e) [kg/s]. The drag excludes the
pressure-gradient (buoyancy) force -V_p grad p, which the coupling applies separately, and
matches a fluid momentum equation written with -e grad p (Eq. 9).

Convention trap (physics.md sec. 5): all slips are interstitial. Ergun's law is written for
the superficial velocity U_s = e |U|; in the interstitial form used here,
beta_Ergun = 150 mu (1-e)^2 / (e d^2) + 1.75 rho_f (1-e) |U| / d, a frozen bed gives
dP/L = beta U_s / e^2 = 150 mu (1-e)^2 U_s / (e^3 d^2) + 1.75 rho_f (1-e) U_s^2 / (e^3 d),
Ergun's law. The paper's Eq. 15 as printed equals this only with the superficial slip.

Add a closure with ``@register_drag("name")``; the coupling's tests run every registered one
through the generic checks (finite, >= 0, the single-particle limit).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: name -> closure; see the module docstring for the signature.
DRAG_CLOSURES: dict[str, Callable[..., np.ndarray]] = {}

#: Porosity below which ``ergun_wen_yu`` uses Ergun, at and above which Wen-Yu (Eq. 15-16).
ERGUN_POROSITY_LIMIT = 0.8
#: Particle Reynolds number above which Cd is the Newton-regime constant (Eq. 17).
RE_NEWTON = 1000.0
CD_NEWTON = 0.44


def register_drag(name: str):
    """Decorator: add a closure to ``DRAG_CLOSURES`` under ``name``."""

    def wrap(fn):
        if name in DRAG_CLOSURES:
            raise ValueError(f"drag closure {name!r} is already registered")
        DRAG_CLOSURES[name] = fn
        return fn

    return wrap


def drag_closure(name: str) -> Callable[..., np.ndarray]:
    """The registered closure called ``name``."""
    try:
        return DRAG_CLOSURES[name]
    except KeyError:
        raise ValueError(f"drag closure {name!r} is unknown; choose one of "
                         f"{sorted(DRAG_CLOSURES)}") from None


def _args(porosity, slip, diameter, fluid_density, viscosity):
    return tuple(np.asarray(a, dtype=np.float64)
                 for a in (porosity, slip, diameter, fluid_density, viscosity))


def schiller_naumann_cd_speed(slip, porosity, diameter, fluid_density, viscosity):
    """Cd |U| [m/s] with Cd = 24 (1 + 0.15 Re^0.687) / Re for Re < 1000, 0.44 above
    (Eq. 17; Schiller & Naumann 1933), Re = rho_f e |U| d / mu (Eq. 18). Written as Cd |U|,
    24 mu / (rho_f e d) (1 + 0.15 Re^0.687), so it stays finite at zero slip."""
    re = fluid_density * porosity * slip * diameter / viscosity
    low = 24.0 * viscosity / (fluid_density * porosity * diameter) * (1.0 + 0.15 * re**0.687)
    return np.where(re < RE_NEWTON, low, CD_NEWTON * slip)


@register_drag("ergun_wen_yu")
def ergun_wen_yu(porosity, slip, diameter, fluid_density, viscosity):
    """The paper's closure (Tomac & Gutierrez 2013, Eqs. 15-18), interstitial slip U.

    e < 0.8 (Ergun 1952, interstitial form, physics.md sec. 5):
        beta = 150 mu (1 - e)^2 / (e d^2) + 1.75 rho_f (1 - e) |U| / d
    e >= 0.8 (Wen & Yu 1966; Eq. 16 with the 3/4 erratum of physics.md sec. 5):
        beta = (3/4) Cd |U| rho_f (1 - e) / (d e^1.7),  Cd of ``schiller_naumann_cd_speed``
    Returns beta [kg/(m^3 s)]. Single-particle limit: as e -> 1 a particle's drag
    V_p beta / (1 - e) |U| -> Cd (pi d^2 / 4) (1/2) rho_f |U|^2. Beta jumps at e = 0.8 (the
    paper's model): Ergun / Wen-Yu there is 1.14 at zero slip and grows with the particle
    Reynolds number (measured 1.02-1.14 for Re_p < 20, 2.0 at Re_p = 160, 3.7 at 1600).
    """
    e, slip, d, rho, mu = _args(porosity, slip, diameter, fluid_density, viscosity)
    solid = 1.0 - e
    ergun = 150.0 * mu * solid**2 / (e * d * d) + 1.75 * rho * solid * slip / d
    wen_yu = 0.75 * schiller_naumann_cd_speed(slip, e, d, rho, mu) * rho * solid / (d * e**1.7)
    return np.where(e < ERGUN_POROSITY_LIMIT, ergun, wen_yu)


@register_drag("di_felice")
def di_felice(porosity, slip, diameter, fluid_density, viscosity):
    """Di Felice (1994), Int. J. Multiphase Flow 20, 153: per particle
        F = (1/8) Cd rho_f pi d^2 e^(2 - chi) |U| U,  Cd = (0.63 + 4.8 / sqrt(Re))^2
    (Dallavalle), Re = rho_f d e |U| / mu, chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2).
    As beta = (1 - e) F / (V_p |U|): beta = (3/4) Cd |U| rho_f (1 - e) e^(2 - chi) / d
    [kg/(m^3 s)]. Drag only; the pressure-gradient force is applied separately.
    Cd |U| = (0.63 sqrt|U| + 4.8 sqrt(mu / (rho_f d e)))^2 keeps it finite at zero slip.
    """
    e, slip, d, rho, mu = _args(porosity, slip, diameter, fluid_density, viscosity)
    re = rho * d * e * slip / mu
    with np.errstate(divide="ignore"):
        log_re = np.log10(re)
    chi = 3.7 - 0.65 * np.exp(-((1.5 - log_re) ** 2) / 2.0)
    cd_speed = (0.63 * np.sqrt(slip) + 4.8 * np.sqrt(mu / (rho * d * e))) ** 2
    return 0.75 * cd_speed * rho * (1.0 - e) * e ** (2.0 - chi) / d


def particle_coefficient(beta, porosity, volume):
    """Force coefficient of one particle V_p beta / (1 - e) [kg/s] (its drag is this times
    v - u_p); beta [kg/(m^3 s)], porosity e < 1 [-], volume V_p [m^3]."""
    e = np.asarray(porosity, dtype=np.float64)
    if np.any(e >= 1.0):
        raise ValueError("particle_coefficient: porosity must be < 1 where a particle is")
    return np.asarray(volume) * np.asarray(beta) / (1.0 - e)


def closure_settling_velocity(closure: str, phi: float, d: float, rho_p: float, rho_f: float,
                              mu: float, g: float) -> float:
    """The settling speed [m/s] of a uniform suspension at solid fraction ``phi`` under the
    drag ``closure`` alone: where a grain's drag at the slip U / (1 - phi) (no net volume flux)
    balances its weight less the mixture's hydrostatic pressure gradient. What the grid
    coupling gives a suspension that stays uniform, cell by cell; by the same balance, the
    superficial velocity that holds a uniform fluidised bed at porosity 1 - phi."""
    from scipy.optimize import brentq

    e = 1.0 - phi
    vol = math.pi / 6.0 * d**3
    weight = (rho_p - (e * rho_f + phi * rho_p)) * vol * g
    beta = drag_closure(closure)

    def residual(u):
        slip = np.array([u / e])
        k = float(particle_coefficient(beta(np.array([e]), slip, d, rho_f, mu), e, vol)[0])
        return k * slip[0] - weight

    return brentq(residual, 1e-9, 100.0, xtol=1e-12, rtol=1e-12)


def closure_porosity(closure: str, superficial: float, d: float, rho_p: float, rho_f: float,
                     mu: float, g: float, packed: float = 0.36) -> float | None:
    """The porosity of a uniform bed that the ``closure`` alone holds fluidised at the
    superficial velocity [m/s] (``closure_settling_velocity`` inverted); None where no
    porosity between ``packed`` and 1 does. A closure discontinuous in e (``ergun_wen_yu``
    at 0.8) holds a range of velocities at its switch."""
    from scipy.optimize import brentq

    def excess(e):
        return closure_settling_velocity(closure, 1.0 - e, d, rho_p, rho_f, mu, g) - superficial

    lo, hi = packed, 1.0 - 1e-9
    if excess(lo) > 0.0 or excess(hi) < 0.0:
        return None
    return brentq(excess, lo, hi, xtol=1e-10)

