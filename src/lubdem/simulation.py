"""The orchestrator: owns the run state, the static set-up and the observers; no physics here.

``System`` is what stays fixed during a run (dimension, domain, walls, contact tables, body
forces, time step). ``RunState`` is everything that evolves, as plain arrays, so it can be
serialised whole (``RunState.to_dict``) for checkpoints and bitwise restarts.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numba
import numpy as np

from lubdem import health
from lubdem.contact import generate, registry
from lubdem.film import film_pass
from lubdem.forces import (DIAG_NAMES, NDIAG, WALL_LOAD, add_chunks_and_kick,
                           add_chunks_and_kick_parallel, chunk_bounds, chunk_reach, chunk_rows)
from lubdem.integrate import (add_acceleration, add_acceleration_parallel, advance,
                              advance_parallel)
from lubdem.materials import ContactTables, collision_time
from lubdem.neighbors import PairList, cell_order, list_cutoff
from lubdem.state import ParticleState
from lubdem.walls import Domain, Walls
from lubdem.walls.geometry import TRIANGLE


class ForceProvider(Protocol):
    """Adds non-contact forces [N] and torques [N m] at time t [s] (gravity, fluid, ...).

    Optional: ``work`` (a dict of the work done on the particles [J], by name, for energy
    budgets) and ``work_ahead`` (its part still to come in the next opening half kick),
    ``book_work(v, force, mass, dt)`` (called after each step's closing kick with the
    velocities v(t_n+1), the total forces and the step dt, with the energy budget on), and
    ``to_dict``/``from_dict`` (the provider's evolving state, kept in checkpoints)."""

    def add(self, state: ParticleState, v: np.ndarray, omega: np.ndarray, t: float,
            force: np.ndarray, torque: np.ndarray) -> None:
        """v, omega: the velocities the forces are evaluated at (the step's predictor)."""
        ...


@dataclass(frozen=True)
class Gravity:
    g: np.ndarray  # (dim,) [m/s^2]

    def add(self, state, v, omega, t, force, torque):
        kernel = add_acceleration_parallel if numba.get_num_threads() > 1 else add_acceleration
        kernel(force, state.mass, self.g)


@dataclass
class System:
    """Fixed set-up of a run."""

    dim: int
    domain: Domain
    walls: Walls
    tables: ContactTables
    dt: float  # [s]
    skin: float  # neighbour-list skin [m]
    threads: int = 1
    providers: list = field(default_factory=list)  # ForceProvider objects
    #: Re-sort particle rows by neighbour cell at the first neighbour-list rebuild at least
    #: this many steps after the last sort (0: never), so a sort never costs a rebuild of its
    #: own (as in LAMMPS and LIGGGHTS). The step of the last sort is part of the state: a
    #: restarted run sorts at the same steps.
    sort_interval: int = 1000
    #: Book contact elastic energy and dissipation by mechanism; without it the energy terms
    #: read NaN and the contact kernel skips that arithmetic.
    track_energy: bool = True
    #: Time step [s] while no particle has anything within its neighbour range (a dilute free
    #: flight, such as the drop test's fall); None: always ``dt``. Each such step is further
    #: limited to move nothing more than ``FLIGHT_STEP_SKIN`` of the skin.
    flight_dt: float | None = None

    @property
    def has_film(self) -> bool:
        """Whether a lubricated model acts between any pair of types: its films act in a
        pass of their own (``lubdem.film``), which also books their loss."""
        return self.tables.has_film

    @property
    def gravity(self) -> np.ndarray:
        """The gravitational acceleration acting on the particles (dim,) [m/s^2]."""
        return sum((prov.g for prov in self.providers if isinstance(prov, Gravity)),
                   np.zeros(self.dim))


@dataclass
class RunState:
    """Everything that evolves during a run."""

    particles: ParticleState
    pairs: PairList  # particle pairs and particle-wall candidates, with their history
    time: float = 0.0  # [s]
    step: int = 0
    sort_step: int = 0  # step of the last spatial sort
    #: Particle row edges of the force loop's chunks (``forces.chunk_rows``), set when the
    #: rows were last balanced; None until a ``Simulation`` sets them.
    chunk_rows: np.ndarray | None = None
    #: Integrated contact dissipation by mechanism [J] (``ENERGY_KEYS``).
    energy: dict = field(default_factory=lambda: {k: 0.0 for k in ENERGY_KEYS})
    rng_state: dict = field(default_factory=dict)

    @classmethod
    def initial(cls, particles: ParticleState, skin: float, seed: int = 0):
        return cls(
            particles=particles,
            pairs=PairList.empty(particles.dim, skin),
            rng_state=np.random.default_rng(seed).bit_generator.state,
        )

    def to_dict(self) -> dict:
        d = {f"particles/{k}": v for k, v in self.particles.to_dict().items()}
        pl = self.pairs
        d.update({"pairs/pairs": pl.pairs[: pl.npairs], "pairs/hist": pl.hist[: pl.npairs],
                  "pairs/x_ref": pl.x_ref, "pairs/skin": np.array(pl.skin),
                  "pairs/builds": np.array(pl.builds),
                  "pairs/wall_pairs": pl.wall_pairs[: pl.nwall],
                  "pairs/wall_hist": pl.wall_hist[: pl.nwall],
                  "pairs/wall_ref_time": np.array(pl.wall_ref_time),
                  "time": np.array(self.time), "step": np.array(self.step),
                  "sort_step": np.array(self.sort_step)})
        if self.chunk_rows is not None:
            d["chunk_rows"] = self.chunk_rows
        d.update({f"energy/{k}": np.array(v) for k, v in self.energy.items()})
        d["rng_state"] = np.array(json.dumps(self.rng_state))
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "RunState":
        """Inverse of ``to_dict``: the same state, bit for bit."""
        particles = ParticleState.from_dict(
            {k.split("/", 1)[1]: v for k, v in d.items() if k.startswith("particles/")})
        pairs = np.asarray(d["pairs/pairs"], np.int32)
        wall_pairs = np.asarray(d["pairs/wall_pairs"], np.int32)
        pl = PairList(pairs=pairs.copy(), npairs=pairs.shape[0],
                      hist=np.asarray(d["pairs/hist"], float).copy(),
                      x_ref=np.asarray(d["pairs/x_ref"], float).copy(),
                      skin=float(d["pairs/skin"]), builds=int(d["pairs/builds"]),
                      wall_pairs=wall_pairs.copy(), nwall=wall_pairs.shape[0],
                      wall_hist=np.asarray(d["pairs/wall_hist"], float).copy(),
                      # (a checkpoint from before moving walls: they were planes at rest)
                      wall_ref_time=float(d.get("pairs/wall_ref_time", d["time"])))
        return cls(particles=particles, pairs=pl,
                   time=float(d["time"]), step=int(d["step"]),
                   sort_step=int(d.get("sort_step", 0)),
                   chunk_rows=(np.asarray(d["chunk_rows"], np.int64).copy()
                               if "chunk_rows" in d else None),
                   energy=dict.fromkeys(ENERGY_KEYS, 0.0) | {
                       k.split("/", 1)[1]: float(v) for k, v in d.items()
                       if k.startswith("energy/")},
                   rng_state=json.loads(str(d["rng_state"])))


#: Largest fraction of the skin a particle (or wall) may cover in one free-flight step. With the
#: list rebuilt after half the usual displacement (``FLIGHT_REBUILD_MARGIN``), no pair can enter
#: its interaction range during a long step: it is listed, and stepped with ``dt``, first.
FLIGHT_STEP_SKIN = 0.125
#: The band of gaps the contact loop lists for the film pass beyond the shells, in units of
#: the last step's bound on a gap's drift (``film.film_pass``): wide enough that the next
#: step's drift rarely exceeds it.
FILM_BAND_MARGIN = 4.0
FLIGHT_REBUILD_MARGIN = 0.5

#: Integrated over the run from each evaluation's diagnostics: the contacts' and films' losses
#: and the work the walls' prescribed motion does on the particles [J].
WALL_WORK = "wall_work"
ENERGY_KEYS = ("dashpot_dissipation", "lubrication_dissipation", "friction_dissipation",
               WALL_WORK)
#: The diagnostics of one evaluation: the contact loop's, and the walls' work.
DIAGNOSTICS = (*DIAG_NAMES, WALL_WORK)
#: Diagnostic: the part of the films' booked loss [J] that the next step's opening half kick
#: will realise (``film.film_pass``); the energy series leave it out (``analysis.energy``).
LUBRICATION_AHEAD = "lubrication_dissipation_ahead"
#: Diagnostic: likewise the part of the walls' booked work [J] still ahead.
WALL_WORK_AHEAD = "wall_work_ahead"


def automatic_time_step(particles: ParticleState, walls: Walls, tables: ContactTables,
                        steps_per_collision: float) -> float:
    """dt = (shortest collision time among the pair types present) / steps_per_collision."""
    types = np.unique(particles.type)
    lightest = {t: np.flatnonzero(particles.type == t)[np.argmin(particles.mass[particles.type == t])]
                for t in types}
    m_min = {t: particles.mass[k] for t, k in lightest.items()}
    r_of = {t: particles.radius[k] for t, k in lightest.items()}
    times = []
    for a in types:
        for b in types:
            times.append(collision_time(tables, a, b, m_min[a] * m_min[b] / (m_min[a] + m_min[b]),
                                        r_of[a] * r_of[b] / (r_of[a] + r_of[b])))
        for tw in np.unique(walls.type):
            times.append(collision_time(tables, a, tw, m_min[a], r_of[a]))
    t_c = min(times)
    if not math.isfinite(t_c) or t_c <= 0:
        raise ValueError("cannot derive a time step: contact stiffness is zero")
    return t_c / steps_per_collision


#: Keys of ``Simulation.state_dict`` that are not the ``RunState``'s: the force providers'
#: (``coupling/``: how checkpoints before the providers' own keys stored a fluid grid's).
PROVIDER_PREFIXES = ("providers/", "coupling/")
DIAGNOSTICS_KEY = "diagnostics"
WALL_LOAD_KEY = "wall_load"  # the last evaluation's load on each wall body


def provider_arrays(providers) -> dict:
    """The evolving state of every force provider that has one (``to_dict``), as arrays."""
    return {f"providers/{k}/{key}": v for k, prov in enumerate(providers)
            if hasattr(prov, "to_dict") for key, v in prov.to_dict().items()}


def load_provider_arrays(providers, arrays: dict) -> None:
    """Inverse of ``provider_arrays``, into the providers of a freshly built system (a
    provider with a ``LEGACY_STATE_PREFIX`` also reads an older checkpoint's keys)."""
    for k, prov in enumerate(providers):
        if not hasattr(prov, "from_dict"):
            continue
        prefix = f"providers/{k}/"
        legacy = getattr(prov, "LEGACY_STATE_PREFIX", None)
        if legacy and not any(key.startswith(prefix) for key in arrays):
            prefix = legacy
        prov.from_dict({key[len(prefix):]: v for key, v in arrays.items()
                        if key.startswith(prefix)})


class Simulation:
    """Steps a ``RunState`` under a ``System``; observers are called after every step.

    A state at step 0 gets its pair list and initial forces computed here; a later state (for
    example ``RunState.from_dict`` of a saved one) continues exactly where it stopped.

    Between steps the force buffers hold the next evaluation's weights m g (see
    ``compute_forces``), which the next evaluation uses only if the masses and g are the
    same; change the row order only through this class's methods (``sort_particles``,
    ``remove_particles``), which keep the pair lists in step with it.
    """

    def __init__(self, system: System, state: RunState,
                 observers: list[Callable[["Simulation"], None]] | None = None):
        if state.particles.dim != system.dim:
            raise ValueError("particle dimension differs from the system's")
        self.system = system
        self.state = state
        self.observers = list(observers or [])
        self.diagnostics = dict.fromkeys(DIAGNOSTICS, 0.0)
        self._box_len = system.domain.lengths()
        self._lo = system.domain.lo_array()
        # The contact loop for the models the tables use, with their ids in it.
        used = np.unique(system.tables.model)
        self._kernels = generate.kernels([registry.models()[k] for k in used])
        self._model_ids = np.searchsorted(used, system.tables.model).astype(np.int32)
        state.pairs.fit_history(self._kernels.HIST_SIZE)
        numba.set_num_threads(max(1, min(system.threads, numba.config.NUMBA_NUM_THREADS)))
        self._rows = None  # the chunks' particle row edges (_set_chunks)
        self._alloc()
        if state.step == 0:
            self._rebuild(rebalance=True)
            self.compute_forces(state.particles.v, state.particles.omega)
        else:  # a restored state carries its pair list and the forces of its last step
            self._set_chunks()

    # -- the whole evolving state --------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything that evolves, as plain arrays: the run state (``RunState.to_dict``),
        every force provider's own state under ``providers/<k>/`` (a fluid grid's fields and
        solver warm starts, a still fluid's booked work) and the diagnostics. A checkpoint
        holds exactly this; ``Simulation.restore`` continues from it bit for bit."""
        d = self.state.to_dict()
        d.update(provider_arrays(self.system.providers))
        d[DIAGNOSTICS_KEY] = np.array(json.dumps(self.diagnostics))
        d[WALL_LOAD_KEY] = self.wall_load
        return d

    @classmethod
    def restore(cls, system: System, d: dict) -> "Simulation":
        """A simulation continuing from ``state_dict``'s arrays, on ``system`` built afresh
        from the same config."""
        state = RunState.from_dict({k: v for k, v in d.items()
                                    if not k.startswith(PROVIDER_PREFIXES)
                                    and k not in (DIAGNOSTICS_KEY, WALL_LOAD_KEY)})
        load_provider_arrays(system.providers, d)
        sim = cls(system, state)
        if DIAGNOSTICS_KEY in d:
            sim.diagnostics.update(json.loads(str(np.asarray(d[DIAGNOSTICS_KEY]))))
        if WALL_LOAD_KEY in d:
            sim._wall_load_sum = np.array(d[WALL_LOAD_KEY], float)
        return sim

    @property
    def wall_load(self) -> np.ndarray:
        """(nb, ``forces.WALL_LOAD``) the last evaluation's load on each wall body: the force
        [N] and torque about its centre [N m] the particles exert on it, the power [W] it
        delivers to them."""
        if self._wall_load_sum is None:
            self._wall_load_sum = self._wall_load.sum(axis=0)
        return self._wall_load_sum

    # -- set-up helpers ------------------------------------------------------------------
    def _alloc(self):
        p = self.state.particles
        nchunks = max(1, self.system.threads)
        self._fbuf = np.zeros((nchunks, p.n, 3))
        self._tbuf = np.zeros((nchunks, p.n, 3))
        self._diag = np.zeros((nchunks, NDIAG)) if self.system.track_energy else None
        self._wall_load = np.zeros((nchunks, self.system.walls.bodies, WALL_LOAD))
        self._wall_load_sum = None  # (wall_load: summed when asked for)
        if self._diag is None:  # the diagnostics and the energy terms read NaN
            self.diagnostics = dict.fromkeys(DIAGNOSTICS, math.nan)
            self.state.energy.update(dict.fromkeys(ENERGY_KEYS, math.nan))
        self._has_film = self.system.has_film
        self._shell_max = float(self.system.tables.gap_range.max(initial=0.0))
        self._film_band = math.inf  # (first evaluation: every entry is listed)
        self._no_list = self._listed = self._wall_listed = np.zeros(0, np.int64)
        self._film_count = np.zeros((nchunks, 2), np.int64)
        self._mass_min = float(p.mass.min(initial=np.inf))  # for the films' drift bound
        # The gravity provider whose m g the buffers hold (compute_forces), if any, and the
        # masses it was computed from.
        self._preloaded = None
        self._preload_mass = None
        self._g3 = np.zeros(3)  # its g, padded to 3 components
        self._no_body = np.zeros(3)
        self._params = self.system.tables.flat_params  # views: edits to the tables show
        self._film_params = self.system.tables.flat_film_params
        self._wall_speed = self.system.walls.max_speed()
        self._walls_move = bool(self.system.walls.moving.any())
        self._has_mesh = bool(np.any(self.system.walls.kind == TRIANGLE))

    def _film_lists(self, pl: PairList):
        """Arrays for the contact loop's lists of entries near a film's band, as long as the
        pair lists' capacities (``forces.contact_forces``); empty without a film model."""
        if not self._has_film:
            return self._no_list, self._no_list
        if self._listed.shape[0] < pl.pairs.shape[0]:
            self._listed = np.zeros(pl.pairs.shape[0], np.int64)
        if self._wall_listed.shape[0] < pl.wall_pairs.shape[0]:
            self._wall_listed = np.zeros(pl.wall_pairs.shape[0], np.int64)
        return self._listed, self._wall_listed

    def _drop_preload(self):
        """Clear the m g the last sum pass left in the buffers (rows or masses moved)."""
        if self._preloaded is not None:
            self._fbuf.fill(0.0)
            self._preloaded = None

    def _set_chunks(self, rebalance: bool = False):
        """The force loop's chunks. Their particle rows are balanced by listed work
        (``forces.chunk_rows``) at a fresh start, after a sort or a removal (``rebalance``,
        each right after a fresh build), or if the state holds none for this thread count;
        plain rebuilds keep them, so the order in which forces are summed does not depend on
        when the list was rebuilt."""
        s = self.state
        pl, n, nchunks = s.pairs, s.particles.n, self._fbuf.shape[0]
        rows = s.chunk_rows
        if rebalance or rows is None or rows.shape != (nchunks + 1,) or rows[-1] != n:
            rows = chunk_rows(pl.pairs, pl.npairs, pl.wall_pairs, pl.nwall, n, nchunks)
            s.chunk_rows = rows
        if self._rows is not None and not np.array_equal(rows, self._rows):
            self._drop_preload()  # its m g sits in the rows' old owner chunks
        self._rows = rows
        self._chunks = chunk_bounds(pl.pairs, pl.npairs, rows)
        self._wall_chunks = chunk_bounds(pl.wall_pairs, pl.nwall, rows, by_first=True)
        # The rows each chunk's buffer can be non-zero on, for the sum pass; body forces
        # (added to the first buffer on every row) extend the first chunk's to all rows.
        self._reach = chunk_reach(pl.pairs, self._chunks, rows)
        self._reach_body = self._reach.copy()
        self._reach_body[0] = n

    def _rebuild(self, old_ids=None, rebalance: bool = False):
        p, w = self.state.particles, self.system.walls
        health.check_finite(self)  # a NaN must not reach the cell binning
        at = w.at(self.state.time)
        self.state.pairs.build(p.x, p.radius, p.type, p.id, self.system.tables.gap_range,
                               self._lo, self._box_len, at, w.type, self.state.time,
                               old_ids=old_ids)
        self._set_chunks(rebalance)

    def rebuild_neighbors(self):
        """Rebuild the pair list now (history is carried over), sorting the rows first if a
        sort is due (``System.sort_interval``)."""
        interval = self.system.sort_interval
        if interval and self.state.step - self.state.sort_step >= interval:
            self.sort_particles()
        else:
            self._rebuild()

    # -- the step ------------------------------------------------------------------------
    def compute_forces(self, v, omega, kick: float = 0.0, walls_now=None):
        """Total force and torque at the current positions, given velocities, into the state;
        then, if ``kick`` [s] is not 0, the closing kick in the same pass: the state's v and
        omega, which must then hold the predictor that ``integrate.advance`` left (and v and
        omega be those arrays), become v + kick (F - F_old)/m and omega + kick (T - T_old)/I,
        F_old and T_old being the state's force and torque on entry (velocity Verlet:
        ``lubdem.integrate``). ``walls_now``: the walls at the current time
        (``Walls.at``), if at hand."""
        s, st = self.state, self.system
        p = s.particles
        w = st.walls
        pl = s.pairs
        at = w.at(s.time) if walls_now is None else walls_now
        # Contacts always see system.dt: free-flight steps have no listed pairs.
        # Body forces go into the first chunk buffer (zero between evaluations, or holding the
        # gravity the last sum left in each row's owner chunk), contacts add to the buffers,
        # and one pass sums them into the state and kicks.
        providers = st.providers
        # The masses and g of the last sum's m g, compared rather than trusted: a user may
        # change either between steps (about 5 us at N = 1e4, half a gravity pass).
        same_mass = self._preload_mass is not None and np.array_equal(self._preload_mass,
                                                                      p.mass)
        if not same_mass:
            self._preload_mass = p.mass.copy()
        if (providers and providers[0] is self._preloaded and same_mass
                and np.array_equal(self._g3[: self._preloaded.g.shape[0]], self._preloaded.g)):
            providers = providers[1:]  # the last sum left this gravity's m g in the buffer
        else:
            self._drop_preload()  # the providers, masses or g changed since
        for prov in providers:
            prov.add(p, v, omega, s.time, self._fbuf[0, :, : p.dim], self._tbuf[0])
        listed, wall_listed = self._film_lists(pl)
        band = self._film_band
        load = self._wall_load
        self._kernels.contact_forces(p.x, v, omega, p.radius, p.mass, p.type, pl.pairs,
                                     self._chunks, pl.wall_pairs, self._wall_chunks, at.kind,
                                     at.geom, at.topo, at.vstart, at.vtris, self._has_mesh,
                                     w.body, w.type, at.velocity, at.omega, at.center,
                                     self._model_ids, self._params, st.tables.gap_range,
                                     self._box_len, st.dt, pl.hist, pl.wall_hist, self._fbuf,
                                     self._tbuf, load, self._diag, listed, wall_listed,
                                     self._film_count, -band, self._shell_max + band)
        # The sum pass resets the buffers to the next evaluation's m g of a gravity provider
        # listed first: the same numbers as adding it to zeros, without a pass.
        first = st.providers[0] if st.providers else None
        self._preloaded = first if isinstance(first, Gravity) else None
        g = self._no_body
        if self._preloaded is not None:  # read afresh each step: g may be changed in place
            g = self._g3
            g[: self._preloaded.g.shape[0]] = self._preloaded.g  # (the rest stays 0)
        summing = add_chunks_and_kick_parallel if st.threads > 1 else add_chunks_and_kick
        reach = self._reach_body if providers else self._reach
        summing(self._fbuf, self._tbuf, self._rows, reach, p.force, p.torque, p.v, p.omega,
                p.mass, p.inertia, kick, g)
        if self._has_film:  # the films see every other force of the step (lubdem.film)
            _, drift, loss, ahead = film_pass(p.x, p.v, p.force, p.mass, p.radius, p.type,
                                       pl.pairs, pl.npairs, pl.hist, pl.wall_pairs, pl.nwall,
                                       pl.wall_hist, at.kind, at.geom, at.topo, at.vstart,
                                       at.vtris, w.body, w.type,
                                       at.velocity, at.omega, at.center, self._wall_speed,
                                       load[0], st.tables.film, self._film_params,
                                       st.tables.gap_range, self._box_len, st.dt, kick,
                                       listed, wall_listed, self._film_count, self._chunks,
                                       self._wall_chunks, band, self._mass_min,
                                       st.tables.resistance_table)
            # The next evaluation flags gaps within a margin of FILM_BAND_MARGIN times this
            # drift (a wider band only visits more entries; a drift beyond it visits all).
            self._film_band = FILM_BAND_MARGIN * drift
        self._wall_load_sum = None
        if self._diag is not None:  # (without, they stay NaN: _alloc)
            d = self._diag.sum(axis=0)
            for k, name in enumerate(DIAG_NAMES):
                self.diagnostics[name] = float(d[k])
            # The walls' power over this kick interval, as the films' loss (lubdem.film);
            # none from walls at rest.
            power = float(self.wall_load[:, -1].sum()) if self._walls_move else 0.0
            self.diagnostics[WALL_WORK] = power * st.dt if kick != 0.0 else 0.0
            self.diagnostics[WALL_WORK_AHEAD] = 0.5 * st.dt * power
            if self._has_film and kick != 0.0:  # the films' loss over this kick
                self.diagnostics["lubrication_dissipation"] += loss
                self.diagnostics[LUBRICATION_AHEAD] = ahead

    def step_size(self) -> float:
        """The next step's dt [s]: ``system.dt``, or a longer free-flight step while nothing
        is listed as a neighbour of anything (see ``System.flight_dt``)."""
        st, s = self.system, self.state
        if st.flight_dt is None or st.flight_dt <= st.dt or s.pairs.npairs or s.pairs.nwall:
            return st.dt
        p = s.particles
        a = np.abs(p.force).max(initial=0.0) / p.mass.min(initial=np.inf) if p.n else 0.0
        speed = (float(np.abs(p.v).max(initial=0.0)) + a * st.flight_dt) * math.sqrt(st.dim)
        speed += self._wall_speed
        if speed == 0.0:
            return st.flight_dt
        return float(max(st.dt, min(st.flight_dt, FLIGHT_STEP_SKIN * s.pairs.skin / speed)))

    def step(self):
        s, st = self.state, self.system
        dt = st.dt if st.flight_dt is None else self.step_size()
        flight = dt != st.dt
        p = s.particles
        half = 0.5 * dt
        if st.threads > 1:
            disp2 = advance_parallel(p.x, p.v, p.omega, p.force, p.torque, p.mass, p.inertia,
                                     dt, self._lo, self._box_len, s.pairs.x_ref,
                                     st.threads)
        else:
            disp2 = advance(p.x, p.v, p.omega, p.force, p.torque, p.mass, p.inertia, dt,
                            self._lo, self._box_len, s.pairs.x_ref)
        s.time = s.time + dt if st.flight_dt else (s.step + 1) * dt
        s.step += 1
        w = st.walls
        if s.pairs.needs_rebuild(disp2, w.shift(s.pairs.wall_ref_time, s.time),
                                 FLIGHT_REBUILD_MARGIN if flight else 1.0):
            self.rebuild_neighbors()
        self.compute_forces(p.v, p.omega, kick=half, walls_now=w.at(s.time))
        if self._diag is not None:  # work of providers that book it at v(t_n+1)
            for prov in st.providers:
                if hasattr(prov, "book_work"):
                    prov.book_work(p.v, p.force, p.mass, dt)
        if self._diag is not None:  # (without, the energy terms stay NaN: _alloc)
            for key in ENERGY_KEYS:
                s.energy[key] += self.diagnostics[key]
        for obs in self.observers:
            obs(self)

    def run_steps(self, nsteps: int, progress: Callable[[int], None] | None = None):
        for k in range(nsteps):
            self.step()
            if progress is not None:
                progress(k)

    def steps_for(self, duration: float) -> int:
        """Number of steps that cover ``duration`` [s] from the current time."""
        return max(0, int(round(duration / self.system.dt)))

    # -- particle order and removal -------------------------------------------------------------
    def sort_particles(self) -> None:
        """Reorder particle rows by neighbour cell (spatial locality) and rebuild the lists;
        ids, history and physics are unchanged (only the summation order of forces is).
        Also valid within a step, between ``advance`` and the force evaluation: the
        predictor velocities that v then holds follow their rows."""
        s = self.state
        p = s.particles
        s.sort_step = s.step
        cutoff = list_cutoff(p.radius, self.system.tables.gap_range, s.pairs.skin)
        order = cell_order(p.x, cutoff, self._lo, self._box_len)
        if np.array_equal(order, np.arange(p.n)):
            self._rebuild(rebalance=True)  # already sorted
            return
        old_ids = p.id.copy()
        self._drop_preload()
        p.permute(order)
        s.pairs.x_ref[...] = s.pairs.x_ref[order]
        self._rebuild(old_ids=old_ids, rebalance=True)

    def remove_particles(self, remove: np.ndarray) -> int:
        """Remove particles where ``remove`` is True; pair history survives by id."""
        remove = np.asarray(remove, bool)
        if not remove.any():
            return 0
        s = self.state
        old_ids = s.particles.id
        keep = ~remove
        s.particles = s.particles.take(keep)
        s.pairs.x_ref = s.pairs.x_ref[keep]
        self._alloc()
        self._rebuild(old_ids=old_ids, rebalance=True)
        return int(remove.sum())
