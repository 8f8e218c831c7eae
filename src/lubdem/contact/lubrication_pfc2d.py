"""The paper's lubricated contact as PFC2D's user model most plausibly evaluated it
(Tomac & Gutierrez 2013, Eq. 20, with the Kelvin-Voigt contact of Eq. 21).

For a surface gap 0 < h < h_0 (h_0 = s_i + s_j, the lubrication shells) the film pushes back
with the force of Eq. 20, evaluated explicitly in each step:
    F = 6 pi mu a^2 u / h                        [N]
from the gap h at t and the approach speed u at t - dt/2 (> 0 approaching), as an explicit
DEM code that stores half-step velocities has them. u is the gap's change over the last drift,
(h(t - dt) - h(t)) / dt, which for a wall is the half-step velocity to rounding; on the first
step inside the shell (or out of contact) the loop's velocity stands in. There is no cut-off:
the force grows without bound as h -> 0, and nothing but the step size keeps it finite. In
overlap (h <= 0) the Kelvin-Voigt contact acts alone, with the friction coefficient in the fluid.

Options, each a departure the paper leaves open:
- ``pair_radius``: a = R* (``"reduced"``, lubdem's films: the leading term of the exact
  resistance) or the paper's literal "sphere radius" (``"sphere"``: a = 2 R* for a pair, the
  radius of equal spheres; a = R* = r for a wall). ``"sphere"`` needs to know which type pairs
  are particle-wall ones, so walls and particles must not share a material.
- ``film``: on approach and rebound (``"both"``) or on approach only (``"approach"``).
- ``guard``: the film's impulse over a step, F dt, is kept below m* |u|, so that it can stop
  the relative motion but not reverse it. Without it a stiff film (large
  Lambda = (c / m*) dt / h) throws the grain back faster than it came: an explicit film can
  gain energy, which the paper's scheme did not rule out.

The time step is the user's (``run.dt``); the automatic one resolves only the contact.
The film's work, F u_n dt at the loop's velocity, is booked with the dashpot's loss (the
energy budget's ``dashpot_dissipation``). History: the Kelvin-Voigt slots in contact; out of
contact slot 0 holds the gap of the last step, the others 0 (so the dashpot slot, 0, tells
the two apart).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from lubdem.contact import kelvin_voigt
from lubdem.contact.model import ContactModel, LawResult, Parameter

# Columns of the parameter row: Kelvin-Voigt's (``kelvin_voigt.NPARAM``) first, then the film's.
VISCOSITY = kelvin_voigt.NPARAM  # fluid dynamic viscosity mu [Pa s]
SHELL_GAP = VISCOSITY + 1  # h_0 = s_i + s_j [m]
RADIUS_FACTOR = SHELL_GAP + 1  # a / R* [-]
APPROACH_ONLY = RADIUS_FACTOR + 1  # 1: no film while the gap opens
GUARD = APPROACH_ONLY + 1  # 1: the film stops but never reverses the motion
NPARAM = GUARD + 1

PAIR_RADII = ("reduced", "sphere")
FILM_MODES = ("both", "approach")

_ZERO4 = (0.0, 0.0, 0.0, 0.0)


@njit(cache=True, inline="always", error_model="numpy")
def film_force(h, u, m_eff, r_eff, dt, p):
    """Eq. 20 at gap h [m] (0 < h) and approach speed u [m/s]: F [N], > 0 repulsive."""
    if p[APPROACH_ONLY] != 0.0 and u < 0.0:
        return 0.0
    a = p[RADIUS_FACTOR] * r_eff
    f = 6.0 * math.pi * p[VISCOSITY] * a * a * u / h
    if p[GUARD] != 0.0:
        cap = m_eff * abs(u) / dt
        f = min(max(f, -cap), cap)
    return f


@njit(cache=True, inline="always", error_model="numpy")
def pfc2d_law(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    """The law (``model.LawResult``; module doc)."""
    if h >= p[SHELL_GAP]:
        return LawResult(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, _ZERO4)
    in_contact_before = s[3] != 0.0
    if h <= 0.0:
        return kelvin_voigt.kelvin_voigt_pair(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt,
                                              p, s if in_contact_before else _ZERO4)
    u = vn
    if not in_contact_before and s[0] > 0.0:
        u = (s[0] - h) / dt  # v_n(t - dt/2): the gap's change over the last drift
    f = film_force(h, u, m_eff, r_eff, dt, p)
    return LawResult(f, 0.0, 0.0, 0.0, 0.0, f * vn * dt, 0.0, (h, 0.0, 0.0, 0.0))


def build_row(*, context, pair_radius: str = "reduced", film: str = "both",
              guard: bool = False, wet_friction: float, **solid) -> np.ndarray:
    if context is None or context.viscosity is None:
        raise ValueError("lubrication_pfc2d needs a [fluid] section with the viscosity")
    if pair_radius == "sphere" and context.wall is None:
        names = " and ".join(f"'{n}'" for n in context.material_names)
        raise ValueError(f"pair_radius = 'sphere' tells walls from particles by material: "
                         f"give the walls a material of their own (materials {names})")
    factor = 2.0 if pair_radius == "sphere" and not context.wall else 1.0
    row = np.zeros(NPARAM)
    row[: kelvin_voigt.NPARAM] = kelvin_voigt.build_row(friction=wet_friction, **solid)
    row[VISCOSITY] = context.viscosity
    row[SHELL_GAP] = context.shell_gap
    row[RADIUS_FACTOR] = factor
    row[APPROACH_ONLY] = 1.0 if film == "approach" else 0.0
    row[GUARD] = 1.0 if guard else 0.0
    return row


_SOLID = tuple(p for p in kelvin_voigt.SOLID_PARAMETERS if p.name != "friction")

MODEL = ContactModel(
    name="lubrication_pfc2d",
    law=pfc2d_law,
    row=("k_n", "k_n_per_mass", "zeta", "kt_ratio", "zeta_t", "friction", "viscosity",
         "shell_gap", "radius_factor", "approach_only", "guard"),
    history=("xi_x_or_gap", "xi_y", "xi_z", "dashpot"),
    parameters=(*_SOLID,
                Parameter("wet_friction", "-", "Coulomb friction coefficient in the fluid", ge=0.0),
                Parameter("pair_radius", "-", "a in Eq. 20: R* (reduced) or the sphere's radius "
                          "(sphere: 2 R* for a pair)", "reduced", choices=PAIR_RADII),
                Parameter("film", "-", "the film on approach and rebound (both) or on approach "
                          "only", "both", choices=FILM_MODES),
                Parameter("guard", "-", "keep the film's impulse per step below m* |u|: it "
                          "stops the motion but never reverses it", False)),
    build_row=build_row,
    collision_time=kelvin_voigt.collision_time,
    interaction_range=lambda row: float(row[SHELL_GAP]),
    check=kelvin_voigt.MODEL.check,
    restitution=kelvin_voigt.restitution,
    friction_key=None,
    wet=True,
    doc=__doc__ or "",
    example={"restitution": 0.5, "collision_time": 1e-4, "wet_friction": 0.3},
)
