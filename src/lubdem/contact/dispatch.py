"""Dispatch from a literal model id to the model's jitted pair law.

One dispatching function (rather than a loop built per model by a factory) keeps every compiled
loop cacheable across processes: Numba cannot cache a function that closes over another jitted
function. To add a model, give it the next id here and compose it below, and register it in
``registry.py``. The lubricated models share the solid contact and add their film in a pass of
its own (``lubdem.film``, after every other force of the step): one law in the inlined loop
keeps it small (three complete laws side by side made the Kelvin-Voigt loop about 10 %
slower).

Every pair law is a pure function of scalars and tuples,
    law(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s)
      -> (fn, ftx, fty, ftz, e_elastic, loss_dashpot, loss_lubrication, loss_friction, s_new)
h [m] surface gap (< 0 overlap); n unit normal from i to j; vn [m/s] approach speed (> 0
approaching); v_t [m/s] tangential velocity of i's contact point relative to j's; r_eff [m],
m_eff [kg] reduced radius and mass; dt [s] time step (for implicit per-pair integration);
p the pair type's parameter row as a PARAM_SLOTS-tuple; s the pair's history as a
HIST_SIZE-tuple, its slots 0-3 returned updated as the 4-tuple s_new (zeros once the pair no
longer interacts); ``pair_law`` adds the film impulse, slot FILM_SLOT, as its own last output
(0 here: the film pass writes it).
Tuples rather than array views keep the inlined law free of reference counting in the loop.
Outputs: fn [N] normal force (> 0 repulsive), f_t [N] tangential force on i, elastic energy
stored in the contact [J] and the energy dissipated over this step [J] by mechanism (for
energy budgets; energies rather than rates so no law divides by dt).

``pair_law_common`` is the same on each model's common path, in straight-line code the
contact loop vectorises over a block of pairs, with a flag where it does not hold (the loop
then calls ``pair_law``; docs/adding-a-contact-model.md).
"""

from __future__ import annotations

from numba import njit

from lubdem.contact.kelvin_voigt import kelvin_voigt_common, kelvin_voigt_pair

KELVIN_VOIGT = 0
LUBRICATION_PAPER = 1
LUBRICATION_ROUGH = 2

#: History slots per pair: 0-2 the tangential spring (x, y, z) [m]; 3 the normal law's own
#: state (Kelvin-Voigt: the dashpot's sub-step bookkeeping, see kelvin_voigt.py); 4 the film
#: impulse of the last step [N s] (lubricated models: ``lubdem.film``, for their energy
#: booking).
HIST_SIZE = 5
FILM_SLOT = 4


#: Parameter columns a model may use (the width of the parameter tables).
PARAM_SLOTS = 12


@njit(cache=True, inline="always", error_model="numpy")
def pair_law(model, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    """The solid contact of every model: Kelvin-Voigt, whose code is shared so the loop
    inlines it once. The lubricated models' film acts in a pass of its own after the other
    forces (``lubdem.film``), which writes the film impulse (slot FILM_SLOT); this law
    returns 0 for it."""
    fn, ftx, fty, ftz, e_el, l_d, l_l, l_f, s_kv = kelvin_voigt_pair(
        h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s)
    return fn, ftx, fty, ftz, e_el, l_d, l_l, l_f, s_kv, 0.0


@njit(cache=True, inline="always", error_model="numpy")
def pair_law_common(model, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s):
    """``pair_law`` on its common path, in straight-line code that the contact loop
    vectorises: the solid law on its common path (``kelvin_voigt_common``). Returns
    ``pair_law``'s outputs and ok: equal to ``pair_law``'s where ok is True, meaningless
    elsewhere (the loop then calls ``pair_law``). A model not named here gets ok = False: it
    is correct without a common path, only not vectorised."""
    fn, ftx, fty, ftz, e_el, l_d, l_l, l_f, s_kv, ok = kelvin_voigt_common(
        h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, s)
    if model != KELVIN_VOIGT and model != LUBRICATION_PAPER and model != LUBRICATION_ROUGH:
        ok = False  # a model without a common path here: the loop calls pair_law for it
    return fn, ftx, fty, ftz, e_el, l_d, l_l, l_f, s_kv, 0.0, ok


@njit(cache=True, inline="always")
def has_film(model):
    """Whether model id ``model`` has a squeeze film (``lubdem.film``)."""
    return model == LUBRICATION_PAPER or model == LUBRICATION_ROUGH


@njit(cache=True, inline="always")
def film_is_rough(model):
    """Whether a film model freezes its coefficient below h_min (else: a cut-off)."""
    return model == LUBRICATION_ROUGH


@njit(cache=True, inline="always", error_model="numpy")
def param_row(params, pt):
    """Row ``pt`` of the (n_pair_types, PARAM_SLOTS) table as a tuple."""
    return (params[pt, 0], params[pt, 1], params[pt, 2], params[pt, 3], params[pt, 4],
            params[pt, 5], params[pt, 6], params[pt, 7], params[pt, 8], params[pt, 9],
            params[pt, 10], params[pt, 11])
