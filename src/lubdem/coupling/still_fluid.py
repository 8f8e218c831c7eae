"""Forces of a fluid at rest on spheres, without a grid (physics.md sec. 5).

Buoyancy  F_b = -rho_f V g                                     (V = 4/3 pi r^3)
Drag      F_d = -(1/2) rho_f C_d (pi d^2 / 4) |v| v,  Re = rho_f |v| d / mu,
          C_d = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, 0.44 above (Schiller & Naumann 1933);
          equally F_d = -3 pi mu d (C_d Re / 24) v, the form computed (finite at rest)
with rho_f [kg/m^3] and mu [Pa s] from the run's fluid section and v the particle velocity at
which the step evaluates its forces. Rotation feels no fluid torque here.

Added mass (optional, coefficient C_a, 0.5 for a sphere): the fluid accelerated with the
particle, F_a = -C_a rho_f V dv/dt. It is taken implicitly, as inertia: the particle's mass
column holds m + C_a rho_f V (``with_added_mass``), and this provider takes the weight of the
added part back off (-C_a rho_f V g), so the body force stays (rho_p - rho_f) V g. Contacts then
see the inertial mass too, as they should. The potential-energy column of the run's series
uses the mass column, so it includes the added part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from scipy.optimize import brentq

#: Particle Reynolds number above which C_d is constant (Newton regime).
RE_NEWTON = 1000.0
CD_NEWTON = 0.44


@njit(cache=True, inline="always", error_model="numpy")
def schiller_naumann_factor(re):
    """C_d Re / 24 [-] at particle Reynolds number re >= 0: the drag over Stokes' drag."""
    if re >= RE_NEWTON:
        return CD_NEWTON * re / 24.0
    return 1.0 + 0.15 * re**0.687


@njit(cache=True, inline="always", error_model="numpy")
def schiller_naumann_cd(re):
    """Drag coefficient of a sphere [-] at particle Reynolds number re > 0."""
    if re >= RE_NEWTON:
        return CD_NEWTON
    return 24.0 / re * schiller_naumann_factor(re)


@njit(cache=True, error_model="numpy")
def add_still_fluid_forces(force, v, radius, g, rho_f, mu, buoyancy, drag, added_mass,
                           parts=None):
    """force (n, dim) += buoyancy and/or Schiller-Naumann drag for velocities v (n, dim), and
    minus the weight of the added mass C_a rho_f V (``added_mass`` = C_a); ``parts`` (2, n,
    dim), if given, receives the drag [0] and the buoyancy with the added weight [1] apart.

    The drag is written F_d = -3 pi mu d f v with f = C_d Re / 24 (1 + 0.15 Re^0.687, or
    0.44 Re / 24 in the Newton regime), which is finite at rest. It takes three passes
    (Re, f, forces) so that the power runs back to back in the middle one: 40 % off the
    pass against one loop doing all (docs/performance.md)."""
    n, dim = v.shape
    lift = (1.0 if buoyancy else 0.0) + added_mass
    f = np.zeros(n)  # drag factor C_d Re / 24; none without drag
    if drag:
        for i in range(n):
            speed2 = 0.0
            for a in range(dim):
                speed2 += v[i, a] * v[i, a]
            f[i] = rho_f * math.sqrt(speed2) * 2.0 * radius[i] / mu
        for i in range(n):
            f[i] = schiller_naumann_factor(f[i])
    for i in range(n):
        r = radius[i]
        weight_off = lift * rho_f * 4.0 / 3.0 * math.pi * r**3
        coef = 6.0 * math.pi * mu * r * f[i]
        for a in range(dim):
            force[i, a] -= weight_off * g[a] + coef * v[i, a]
            if parts is not None:
                parts[0, i, a] = -coef * v[i, a]
                parts[1, i, a] = -weight_off * g[a]


@njit(cache=True, error_model="numpy")
def parts_power(parts, v, force, mass, h):
    """(drag, buoyancy) power [W] of the forces ``parts`` (2, n, dim) at velocities v, and
    the same at the mean velocity of the half kick v -> v + h force / m ([W], h [s])."""
    p = np.zeros(4)
    for i in range(v.shape[0]):
        b = 0.5 * h / mass[i]
        for a in range(v.shape[1]):
            v_mid = v[i, a] + b * force[i, a]
            p[0] += parts[0, i, a] * v[i, a]
            p[1] += parts[1, i, a] * v[i, a]
            p[2] += parts[0, i, a] * v_mid
            p[3] += parts[1, i, a] * v_mid
    return p


@dataclass
class StillFluid:
    """Force provider: buoyancy and drag of a fluid at rest (``simulation.ForceProvider``).

    Work (for energy budgets): ``work`` holds the work done on the particles by the drag
    (``drag_work``) and by buoyancy and the added mass's weight taken off
    (``pressure_work``: the hydrostatic pressure's force) [J]. ``book_work``, called after
    each step's closing kick, adds dt F . v(t_n+1) for the forces of that step's evaluation:
    what their two half kicks add to the kinetic energy (velocity Verlet), so the budget
    closes on them however the forces relax the motion; ``work_ahead`` is the second half
    kick's part. ``to_dict``/``from_dict`` carry both through a checkpoint."""

    density: float  # rho_f [kg/m^3]
    viscosity: float  # mu [Pa s]
    gravity: np.ndarray  # (dim,) [m/s^2], the same g that acts on the particles
    buoyancy: bool = True
    drag: bool = True
    added_mass: float = 0.0  # C_a [-]; the mass column must include it (``with_added_mass``)
    #: Keep each evaluation's forces apart for ``book_work`` (48 bytes per particle in 3D).
    track_work: bool = True
    work: dict = field(default_factory=lambda: {"drag_work": 0.0, "pressure_work": 0.0})
    #: The part of ``work`` [J] that the next step's opening half kick will do: an energy
    #: budget at the current time leaves it out (``analysis.energy.energy_row``).
    work_ahead: dict = field(default_factory=dict)
    #: The last evaluation's drag and buoyancy per particle (2, n, dim) [N].
    parts: np.ndarray | None = None

    def add(self, state, v, omega, t, force, torque):
        if self.track_work and (self.parts is None or self.parts.shape[1:] != v.shape):
            self.parts = np.zeros((2, *v.shape))
        add_still_fluid_forces(force, v, state.radius, self.gravity, self.density,
                               self.viscosity, self.buoyancy, self.drag, self.added_mass,
                               self.parts if self.track_work else None)

    def book_work(self, v: np.ndarray, force: np.ndarray, mass: np.ndarray, dt: float) -> None:
        """Book the last evaluation's work over its step dt [s] at the velocities v (n, dim)
        after the closing kick, and in ``work_ahead`` the part of it that the next opening
        half kick (by the total force [N] over the masses [kg]) will do."""
        if self.parts is None:
            return
        p = parts_power(self.parts, v, force, mass, 0.5 * dt)
        self.work["drag_work"] += dt * p[0]
        self.work["pressure_work"] += dt * p[1]
        self.work_ahead = {"drag_work": 0.5 * dt * p[2], "pressure_work": 0.5 * dt * p[3]}

    def to_dict(self) -> dict:
        """The provider's evolving state as arrays (for checkpoints)."""
        keys = ("drag_work", "pressure_work")
        return {"work": np.array([self.work[k] for k in keys]),
                "work_ahead": np.array([self.work_ahead.get(k, 0.0) for k in keys])}

    def from_dict(self, d: dict) -> None:
        keys = ("drag_work", "pressure_work")
        self.work = dict(zip(keys, map(float, np.asarray(d["work"], float))))
        self.work_ahead = dict(zip(keys, map(float, np.asarray(d["work_ahead"], float))))

    def with_added_mass(self, mass: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """Inertial mass [kg]: m + C_a rho_f (4/3) pi r^3."""
        return mass + added_mass(radius, self.added_mass, self.density)

    def relaxation_time(self, mass: np.ndarray, radius: np.ndarray) -> float:
        """Shortest Stokes relaxation time m / (6 pi mu r) [s] (an upper bound on the drag's
        time scale, which shortens as Re grows); inf without drag."""
        if not self.drag or mass.size == 0:
            return math.inf
        return float(np.min(mass / (6.0 * math.pi * self.viscosity * radius)))


def added_mass(radius, coefficient: float, fluid_density: float):
    """The fluid's added mass C_a rho_f (4/3) pi r^3 [kg] of spheres of ``radius`` [m], which
    the particles' mass column carries beside their own (``StillFluid.with_added_mass``)."""
    return coefficient * fluid_density * 4.0 / 3.0 * np.pi * np.asarray(radius) ** 3


def terminal_velocity(diameter: float, rho_p: float, rho_f: float, mu: float,
                      g: float = 9.81) -> float:
    """Settling speed [m/s] where Schiller-Naumann drag balances the buoyant weight."""
    vol = math.pi * diameter**3 / 6.0
    weight = (rho_p - rho_f) * vol * g

    def residual(u):
        re = rho_f * u * diameter / mu
        return 0.5 * rho_f * schiller_naumann_cd(re) * math.pi * diameter**2 / 4.0 * u * u - weight

    return brentq(residual, 1e-12, 100.0, xtol=1e-14, rtol=1e-13)


def rowe_exponent(reynolds: float) -> float:
    """Richardson-Zaki's exponent n at the terminal Reynolds number rho_f U_t d / mu: Rowe's
    fit to their data (Rowe 1987, Chem. Eng. Sci. 42, 2795),
    n = (4.7 + 0.41 Re_t^0.75) / (1 + 0.175 Re_t^0.75)."""
    r = reynolds**0.75
    return (4.7 + 0.41 * r) / (1.0 + 0.175 * r)
