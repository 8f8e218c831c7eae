"""A user's contact model as a plugin: a Hertzian spring with a constant damping coefficient.

Shows how to add a contact law without editing lubdem: declare it once as a
``lubdem.contact.ContactModel`` and register it. A config uses it by name after naming this
file in its ``plugins`` (see ``examples/plugin_collision.toml``); an installed package would
list the model under the entry-point group ``lubdem.contact_models`` instead.

Normal force for the overlap delta = -h > 0 of two spheres (E* from ``youngs_modulus`` and
``poisson_ratio`` of the two materials, as for ``hertz_mindlin``):
    F_n = (4/3) E* sqrt(R*) delta^(3/2) + c v_n        (c = ``damping`` [N s/m])
No tangential force. An elastic collision (c = 0) lasts t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5)
and peaks at F = (4/3) E* sqrt(R*) delta_max^(3/2), delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)
(Johnson 1985, sec. 11.4), with the relative impact speed v.
"""

import math

from numba import njit

from lubdem.contact import ContactModel, LawResult, Parameter, register
from lubdem.contact.hertz_mindlin import effective_moduli  # lubdem's E*, G* of two materials

E_STAR, DAMPING = 0, 1  # the parameter row: E* [Pa], c [N s/m]


def build_row(*, context, damping):
    """The row from the config's values and the pair's two materials."""
    (a, b), (na, nb) = context.materials, context.material_names
    for name, m in ((na, a), (nb, b)):
        if m.get("youngs_modulus") is None or m.get("poisson_ratio") is None:
            raise ValueError(f"materials: '{name}' needs youngs_modulus and poisson_ratio")
    e_star, _ = effective_moduli(a["youngs_modulus"], a["poisson_ratio"], b["youngs_modulus"],
                                 b["poisson_ratio"])
    return [e_star, damping]


def collision_time(row, m_eff, r_eff):
    """Hertz's elastic contact time [s] at an impact speed of 1 m/s."""
    return 2.868 * (m_eff**2 / (r_eff * row[E_STAR] ** 2 * 1.0)) ** 0.2


@njit(cache=True, inline="always", error_model="numpy")
def hertz_constant_damping(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    if h >= 0.0:
        return LawResult(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ())
    delta = -h
    k = (4.0 / 3.0) * p[E_STAR] * math.sqrt(r_eff * delta)  # F_el = k delta
    fn = k * delta + p[DAMPING] * vn
    return LawResult(fn, 0.0, 0.0, 0.0, 0.4 * k * delta * delta, p[DAMPING] * (vn * vn) * dt,
                     0.0, ())


MODEL = register(ContactModel(
    name="hertz_constant_damping",
    law=hertz_constant_damping,
    row=("e_star", "damping"),
    parameters=(Parameter("damping", "N s/m", "constant normal damping coefficient c", 0.0,
                          ge=0.0),),
    build_row=build_row,
    collision_time=collision_time,
    friction_key=None,  # no friction: a film on it takes no wet_friction
    restitution=lambda row: 1.0 if row[DAMPING] == 0.0 else None,
    doc=__doc__,
    example={"damping": 0.0},
    example_material={"youngs_modulus": 5e8, "poisson_ratio": 0.3},
))
