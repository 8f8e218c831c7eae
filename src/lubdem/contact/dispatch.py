"""Dispatch from a literal model id to the model's jitted pair law.

One dispatching function (rather than a loop built per model by a factory) keeps every compiled
loop cacheable across processes: Numba cannot cache a function that closes over another jitted
function. To add a model, give it the next id here and a branch below, and register it in
``registry.py``.

Every pair law has the signature
    law(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, hist, k)
      -> (fn, ftx, fty, ftz, e_elastic, p_dashpot, p_lubrication, p_friction)
h [m] surface gap (< 0 overlap); n unit normal from i to j; vn [m/s] approach speed (> 0
approaching); v_t [m/s] tangential velocity of i's contact point relative to j's; r_eff [m],
m_eff [kg] reduced radius and mass; dt [s] time step (for implicit per-pair integration);
p the pair type's parameter row; hist[k] the pair's history slot (written in place).
Outputs: fn [N] normal force (> 0 repulsive), f_t [N] tangential force on i, elastic energy [J]
and dissipation rates [W] by mechanism (for energy budgets).
"""

from __future__ import annotations

from numba import njit

from lubdem.contact.kelvin_voigt import kelvin_voigt_pair

KELVIN_VOIGT = 0

#: History slots per pair: 0-2 the tangential spring (x, y, z) [m]; 3 the normal law's own
#: state (Kelvin-Voigt: the dashpot's sub-step bookkeeping, see kelvin_voigt.py).
HIST_SIZE = 4


@njit(cache=True, inline="always")
def pair_law(model, h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, hist, k):
    if model == KELVIN_VOIGT:
        return kelvin_voigt_pair(h, nx, ny, nz, vn, vtx, vty, vtz, r_eff, m_eff, dt, p, hist, k)
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
