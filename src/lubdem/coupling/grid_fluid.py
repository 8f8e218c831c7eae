"""Two-way (or one-way) coupling of the particles with a ``FluidSolver`` on a fixed grid
(Tomac & Gutierrez 2013, Eqs. 9-18; physics.md secs. 5-6), as a ``ForceProvider``.

    fluid = FluidSolver(grid, bc, viscosity=1e-3, density=1000.0, gravity=g)
    coupling = GridFluid(fluid, dt=system.dt, interval=20)   # fluid step = 20 DEM steps
    system.providers.append(coupling)                         # beside Gravity(g)

Schedule ("the fluid leads"). The DEM calls ``add`` once per step, at the step's new
positions and predictor velocities. At every ``interval``-th call (the first at the first
call) the coupling exchanges: it deposits the porosity e(x(t)) and the drag coefficients at
the particles' state at time t, advances the fluid from t to t + Dt (Dt = interval dt) with
that porosity as e^{n+1} and the drag implicit (``FluidSolver.step``), and computes each
particle's fluid force from the new fluid field. The particles then feel that force, held
constant, for the next ``interval`` calls, which cover the same Dt: the fluid's drag impulse
over the interval and the particles' are equal and opposite. The particle side is explicit
over Dt, so keep Dt below the particles' drag relaxation time m / K (``CouplingInfo``
reports max Dt K / m, and an exchange raises above ``MAX_RELAXATION``) and below the fluid's
``max_stable_dt`` (checked). The DEM time step must be constant (``System.flight_dt`` None).

Drag (``SCHEMES``; both deposit and interpolate with the same weights, ``interpolation.py``).
Per particle j and cell c a coefficient K_jc [kg/s]; the fluid solve gets, per cell,
beta_c = sum_j K_jc / V_c and u_p,c = sum_j K_jc u_j / sum_j K_jc.

- ``"cell_mean"`` (the paper's Eqs. 12-14, default): beta_c from the closure at the cell's
  porosity, the cell's Sauter-mean diameter sum w d^3 / sum w d^2 and the cell-mean slip
  |u_p,c - v_c| (u_p,c the volume-weighted mean particle velocity); K_jc = V_c beta_c times
  j's share w_jc V_j / sum_k w_kc V_k of the cell's particle volume. Particle j feels its
  share of its cells' drag, sum_c K_jc (v_c - u_p,c) (Eq. 12: V_j beta (v - u_p) / (1 - e)
  when e is not clamped).
- ``"interpolated"``: fluid velocity and porosity interpolated to the particle; the closure at
  e_j and the particle's own slip |u_j - v(x_j)| gives K_j = V_j beta_j / (1 - e_j), spread as
  K_jc = w_jc K_j. Particle j feels K_j (v(x_j) - u_j), v(x_j) = sum_c w_jc v_c.

v_c is the fluid's new cell velocity (mean of the cell's two faces per axis), beta is
evaluated with the slip of the fluid before the step (lagged). Momentum exchange: the fluid
receives ``StepInfo.drag_force`` D_c. The solver has no momentum equation on the non-periodic
boundary faces (walls, inflow, outflow), so in the cells beside them the half of the normal
drag that belongs to the boundary face is not in D_c; the particles still feel the whole
drag V_c beta_c (v_c - u_p,c), and that half goes to the boundary: ``boundary_force`` W_c
(zero away from such faces). Per exchange, sum_j F_j + sum_c (D_c + W_c) = 0 to rounding.

Pressure and buoyancy, never both: every particle feels -V_j grad p of the solver's pressure
interpolated to it; with ``pressure="dynamic"`` (the solver default, p excludes the
hydrostatic part) it also gets the explicit buoyancy -rho_f V_j g, with ``"total"`` the
hydrostatic gradient is in grad p and nothing is added. g is the solver's ``gravity``: give
it the same g as the particles' ``Gravity``.

Work (for energy budgets): ``work`` holds the work done on the particles by the drag
(``drag_work``) and by the pressure and buoyancy (``pressure_work``) [J], by the trapezoidal
rule over the DEM steps on the power F . v at each call's (predictor) velocities; to second
order in dt this is what the held forces add to the particles' kinetic energy.

One-way coupling (``two_way=False``): the fluid is solved as if the particles were not there
(porosity 1, no drag), and the particles feel drag and pressure of that undisturbed fluid.
Fluid torque on the particles is not modelled.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lubdem.coupling.drag import drag_closure
from lubdem.coupling.interpolation import KERNELS, cell_weights, interpolate
from lubdem.coupling.porosity import MIN_POROSITY, cell_porosity, sphere_volume
from lubdem.fluid.boundary import Periodic
from lubdem.fluid.solver import FluidSolver, FluidState, StepInfo

SCHEMES = ("cell_mean", "interpolated")
#: Largest Dt K_j / m_j allowed at an exchange (the explicit particle drag over one fluid
#: step would overshoot the fluid velocity above 1).
MAX_RELAXATION = 1.0


@dataclass(frozen=True)
class CouplingInfo:
    """What the last exchange did.

    time [s]: DEM time of the exchange (the fluid went from there to time + Dt).
    fluid: the fluid solver's ``StepInfo``.
    clamped_cells: cells whose porosity the lower clamp raised; min_raw_porosity: the lowest
    porosity before clamping [-].
    fluid_force: (*shape, dim) drag of the particles on the fluid per cell [N] (D_c).
    boundary_force: (*shape, dim) the share of the drag on the boundary faces [N] (W_c).
    particle_drag: (n, dim) drag on each particle [N], rows in the order of the exchange.
    particle_ids: (n,) their ids.
    max_relaxation: max over particles of Dt K_j / m_j [-].
    """

    time: float
    fluid: StepInfo
    clamped_cells: int
    min_raw_porosity: float
    fluid_force: np.ndarray = field(repr=False)
    boundary_force: np.ndarray = field(repr=False)
    particle_drag: np.ndarray = field(repr=False)
    particle_ids: np.ndarray = field(repr=False)
    max_relaxation: float


class GridFluid:
    """``ForceProvider`` that owns a ``FluidSolver`` and its state (module docstring).

    solver: the fluid (grid, boundaries, mu, rho_f, g, pressure mode).
    dt: the DEM time step [s] (constant); interval: DEM steps per fluid step (>= 1).
    drag: a name in ``DRAG_CLOSURES``; scheme: one of ``SCHEMES``; kernel: one of ``KERNELS``.
    min_porosity: lower clamp of the cell porosity [-]; two_way: feed the drag back.
    body_force: extra fluid body force b [N/m^3], (dim,) or (*shape, dim), e.g. a driving
    pressure gradient of a periodic channel; state: a ``FluidState`` to start from, its
    ``time`` the DEM time of the first call (default: at rest at the first call's time, with
    the porosity of the particles then).
    """

    #: Where checkpoints before the providers' own keys held this state (``simulation``).
    LEGACY_STATE_PREFIX = "coupling/"

    def __init__(self, solver: FluidSolver, *, dt: float, interval: int = 1,
                 drag: str = "ergun_wen_yu", scheme: str = "cell_mean",
                 kernel: str = "overlap", min_porosity: float = MIN_POROSITY,
                 two_way: bool = True, body_force=None, state: FluidState | None = None):
        if not dt > 0:
            raise ValueError(f"GridFluid dt = {dt}: the DEM time step must be > 0 [s]")
        if int(interval) != interval or interval < 1:
            raise ValueError(f"GridFluid interval = {interval}: DEM steps per fluid step, an "
                             "integer >= 1")
        if scheme not in SCHEMES:
            raise ValueError(f"GridFluid scheme = {scheme!r}: choose one of {SCHEMES}")
        if kernel not in KERNELS:
            raise ValueError(f"GridFluid kernel = {kernel!r}: choose one of {KERNELS}")
        if not 0.0 < min_porosity < 1.0:
            raise ValueError(f"GridFluid min_porosity = {min_porosity}: must lie in (0, 1)")
        self.solver = solver
        self.grid = solver.grid
        self.dt = float(dt)
        self.interval = int(interval)
        self.drag_name = drag
        self.closure = drag_closure(drag)
        self.scheme = scheme
        self.kernel = kernel
        self.min_porosity = float(min_porosity)
        self.two_way = bool(two_way)
        self.body_force = body_force
        self.state = state
        self.periodic = tuple(isinstance(lo, Periodic) for lo, _ in solver.faces)
        self.info: CouplingInfo | None = None
        self.exchanges = 0
        self.start_time: float | None = None  # DEM time of the first call [s]
        self._held_ids = np.zeros(0, dtype=np.int64)
        self._held = np.zeros((0, 2, self.grid.dim))  # per particle: drag, pressure [N]
        self._held_drag = self._held_pressure = self._held_total = np.zeros((0, self.grid.dim))
        self.work = {"drag_work": 0.0, "pressure_work": 0.0}  # on the particles [J]
        self._power: tuple[float, float] | None = None  # at the last call [W]

    @property
    def fluid_dt(self) -> float:
        """The fluid time step Dt = interval dt [s]."""
        return self.interval * self.dt

    # ---- the ForceProvider ---------------------------------------------------------------

    def add(self, state, v, omega, t, force, torque):
        """force (n, dim) += the fluid force on each particle [N] (held between exchanges)."""
        if self.start_time is None:  # the schedule starts at the first call
            self.start_time = float(t)
        if self.state is None:
            self.state = self._initial_state(state)
            self.state.time = float(t)
        steps = (t - self.start_time) / self.dt
        k = round(steps)
        due = self.exchanges * self.interval
        if abs(steps - k) > 1e-6 or k > due:
            raise ValueError(
                f"GridFluid: DEM time {t:.9g} s is not on the coupling's schedule (start "
                f"{self.start_time:.9g} s, DEM step dt = {self.dt:g} s, next fluid step at DEM "
                f"step {due}): the coupling needs a constant DEM step (System.flight_dt = None)"
            )
        if k == due:
            self.exchange(state, v, t)
        self._hold_for(state.id)
        force += self._held_total
        v = np.ascontiguousarray(v)
        power = (float(np.vdot(self._held_drag, v)), float(np.vdot(self._held_pressure, v)))
        if self._power is not None:
            for c, key in enumerate(("drag_work", "pressure_work")):
                self.work[key] += 0.5 * self.dt * (self._power[c] + power[c])
        self._power = power

    # ---- the exchange --------------------------------------------------------------------

    def _initial_state(self, particles) -> FluidState:
        e = 1.0
        if self.two_way:
            w = self.weights(particles.x, particles.radius)
            e = cell_porosity(self.grid, w, particles.radius,
                              min_porosity=self.min_porosity).porosity
        return self.solver.initial_state(porosity=e)

    def weights(self, x, radius):
        """``CellWeights`` of particles at x with radii radius on this grid and kernel."""
        return cell_weights(self.grid, x, radius, periodic=self.periodic, kernel=self.kernel)

    def exchange(self, particles, v, t: float) -> CouplingInfo:
        """Advance the fluid by Dt from the particle state at time t; set the held forces."""
        grid, solver = self.grid, self.solver
        dim = grid.dim
        vc = grid.cell_volume
        dt_fluid = self._checked_dt()
        w = self.weights(particles.x, particles.radius)
        por = cell_porosity(grid, w, particles.radius, min_porosity=self.min_porosity)
        e_cells = por.porosity
        vol = sphere_volume(particles.radius)
        diam = 2.0 * particles.radius
        v = np.asarray(v, dtype=np.float64)
        rho, mu = solver.density, solver.viscosity
        v_old = solver.cell_velocity(self.state)
        k_jc = self._coefficients(w, e_cells, v_old, v, vol, diam, rho, mu)
        flat = w.cells.ravel()
        kc = np.bincount(flat, weights=k_jc.ravel(), minlength=w.ncells)
        ku = np.stack([np.bincount(flat, weights=(k_jc * v[:, None, a]).ravel(),
                                   minlength=w.ncells) for a in range(dim)], axis=-1)
        has = kc > 0.0
        u_pc = np.zeros_like(ku)
        u_pc[has] = ku[has] / kc[has, None]
        beta_c = (kc / vc).reshape(grid.shape)
        u_pc = u_pc.reshape(*grid.shape, dim)
        relax = float(np.max(self.fluid_dt * k_jc.sum(axis=1) / particles.mass, initial=0.0))
        if relax > MAX_RELAXATION:
            raise ValueError(
                f"GridFluid: the fluid step Dt = {self.fluid_dt:.3g} s exceeds the drag "
                f"relaxation time of a particle (Dt K / m = {relax:.3g} > {MAX_RELAXATION}); "
                "lower the coupling interval or the DEM dt"
            )

        if self.two_way:
            new, step = solver.step(self.state, dt_fluid, porosity_new=e_cells,
                                    beta=beta_c, particle_velocity=u_pc,
                                    body_force=self.body_force)
            fluid_force = step.drag_force
            boundary = self._boundary_force(new, beta_c, u_pc)
            cell_drag = -(fluid_force + boundary)  # on the particles of each cell
        else:
            new, step = solver.step(self.state, dt_fluid, body_force=self.body_force)
            fluid_force = np.zeros((*grid.shape, dim))
            boundary = np.zeros((*grid.shape, dim))
            cell_drag = vc * beta_c[..., None] * (solver.cell_velocity(new) - u_pc)

        share = np.zeros_like(k_jc)
        kc_j = kc[w.cells]
        np.divide(k_jc, kc_j, out=share, where=kc_j > 0.0)
        cd = cell_drag.reshape(w.ncells, dim)[w.cells]  # (n, m, dim)
        drag = np.sum(share[..., None] * cd, axis=1)
        if self.scheme == "interpolated":
            upc = u_pc.reshape(w.ncells, dim)[w.cells]
            drag += np.sum(k_jc[..., None] * (upc - v[:, None, :]), axis=1)

        grad_p = solver.pressure_gradient(new, total=solver.pressure_mode == "total")
        pressure_force = -vol[:, None] * interpolate(w, grad_p)
        if solver.pressure_mode == "dynamic":
            pressure_force -= rho * vol[:, None] * solver.gravity[None, :]

        self.state = new
        self._held_ids = particles.id.copy()
        self._set_held(np.stack([drag, pressure_force], axis=1))
        self.exchanges += 1
        self.info = CouplingInfo(time=t, fluid=step, clamped_cells=por.clamped_cells,
                                 min_raw_porosity=por.min_raw, fluid_force=fluid_force,
                                 boundary_force=boundary, particle_drag=drag,
                                 particle_ids=particles.id.copy(), max_relaxation=relax)
        return self.info

    def _checked_dt(self) -> float:
        dt = self.fluid_dt
        limit = self.solver.max_stable_dt(self.state)
        if dt > limit:
            raise ValueError(
                f"GridFluid: the fluid step Dt = interval x dt = {dt:.3g} s exceeds the "
                f"fluid's stability limit {limit:.3g} s (FluidSolver.max_stable_dt); lower "
                "the coupling interval"
            )
        return dt

    def _coefficients(self, w, e_cells, v_cells, u, vol, diam, rho, mu) -> np.ndarray:
        """K_jc [kg/s], shape (n, m), of the chosen scheme."""
        grid = self.grid
        dim = grid.dim
        if self.scheme == "interpolated":
            e_j = interpolate(w, e_cells)
            slip = np.linalg.norm(u - interpolate(w, v_cells), axis=1)
            beta = self.closure(e_j, slip, diam, rho, mu)
            k_j = vol * beta / (1.0 - e_j)
            return w.weights * k_j[:, None]
        q = w.weights * vol[:, None]  # particle volume per (particle, cell)
        flat = w.cells.ravel()
        solid = np.bincount(flat, weights=q.ravel(), minlength=w.ncells)
        has = solid > 0.0
        qu = np.stack([np.bincount(flat, weights=(q * u[:, None, a]).ravel(),
                                   minlength=w.ncells) for a in range(dim)], axis=-1)
        d3 = np.bincount(flat, weights=(w.weights * diam[:, None] ** 3).ravel(),
                         minlength=w.ncells)
        d2 = np.bincount(flat, weights=(w.weights * diam[:, None] ** 2).ravel(),
                         minlength=w.ncells)
        beta = np.zeros(w.ncells)
        u_mean = qu[has] / solid[has, None]
        slip = np.linalg.norm(u_mean - v_cells.reshape(w.ncells, dim)[has], axis=1)
        beta[has] = self.closure(e_cells.ravel()[has], slip, d3[has] / d2[has], rho, mu)
        share = np.zeros_like(q)
        sj = solid[w.cells]
        np.divide(q, sj, out=share, where=sj > 0.0)
        return share * (grid.cell_volume * beta)[w.cells]

    def _boundary_force(self, new: FluidState, beta_c, u_pc) -> np.ndarray:
        """W_c: V_c beta_c / 2 (u_p,c - v_face) on each non-periodic boundary face [N]."""
        grid = self.grid
        dim = grid.dim
        half = 0.5 * grid.cell_volume * beta_c
        out = np.zeros((*grid.shape, dim))
        for d in range(dim):
            if self.periodic[d]:
                continue
            u = new.velocity[d]
            n = grid.shape[d]
            for face, cell in ((0, 0), (n, n - 1)):
                sl_f = [slice(None)] * dim
                sl_f[d] = face
                sl_c = [slice(None)] * dim
                sl_c[d] = cell
                sl_c = tuple(sl_c)
                out[sl_c + (d,)] += half[sl_c] * (u_pc[sl_c + (d,)] - u[tuple(sl_f)])
        return out

    def _hold_for(self, ids: np.ndarray) -> None:
        """Put the held fluid forces (drag, pressure) in the rows of ``ids``; particles
        unknown at the last exchange get none until the next."""
        if np.array_equal(ids, self._held_ids):
            return
        order = np.argsort(self._held_ids)
        sorted_ids = self._held_ids[order]
        pos = np.searchsorted(sorted_ids, ids)
        pos = np.clip(pos, 0, max(sorted_ids.size - 1, 0))
        out = np.zeros((ids.size, 2, self.grid.dim))
        if sorted_ids.size:
            found = sorted_ids[pos] == ids
            out[found] = self._held[order[pos[found]]]
        # Keep the forces in the new row order (after a re-sort or a removal), so the next
        # calls take the fast path above.
        self._held_ids = ids.copy()
        self._set_held(out)

    def _set_held(self, held: np.ndarray) -> None:
        """Hold (n, 2, dim) forces, with contiguous copies of the parts and their sum."""
        self._held = held
        self._held_drag = np.ascontiguousarray(held[:, 0])
        self._held_pressure = np.ascontiguousarray(held[:, 1])
        self._held_total = self._held_drag + self._held_pressure

    # ---- fields and restart --------------------------------------------------------------

    def fields(self) -> dict[str, np.ndarray]:
        """Cell fields for output: velocity (*shape, dim) [m/s] (interstitial, cell centres),
        pressure [Pa] (as the solver holds it), porosity [-], drag_force (*shape, dim) [N]."""
        if self.state is None:
            raise ValueError("GridFluid.fields: no fluid state yet (before the first step)")
        out = {"velocity": self.solver.cell_velocity(self.state),
               "pressure": self.state.pressure.copy(),
               "porosity": self.state.porosity.copy()}
        out["drag_force"] = (self.info.fluid_force.copy() if self.info is not None
                             else np.zeros((*self.grid.shape, self.grid.dim)))
        return out

    def to_dict(self) -> dict[str, np.ndarray]:
        """Everything that evolves: the fluid state, the held forces by particle id, the
        exchange count and the schedule's start (``from_dict`` restores it bit for bit)."""
        out = {} if self.state is None else {f"fluid/{k}": v
                                             for k, v in self.state.to_dict().items()}
        out.update({"held_ids": self._held_ids.copy(), "held": self._held.copy(),
                    "work": np.array([self.work["drag_work"], self.work["pressure_work"]]),
                    "power": np.array(self._power if self._power is not None
                                      else (np.nan, np.nan)),
                    "exchanges": np.int64(self.exchanges),
                    "start_time": np.float64(np.nan if self.start_time is None
                                             else self.start_time)})
        return out

    def from_dict(self, data) -> None:
        """Restore what ``to_dict`` saved (into a GridFluid built with the same set-up)."""
        fluid = {k.split("/", 1)[1]: v for k, v in data.items() if k.startswith("fluid/")}
        self.state = FluidState.from_dict(fluid) if fluid else None
        self._held_ids = np.array(data["held_ids"], dtype=np.int64)
        self._set_held(np.array(data["held"], dtype=np.float64).reshape(-1, 2, self.grid.dim))
        work = np.asarray(data["work"], float)
        self.work = {"drag_work": float(work[0]), "pressure_work": float(work[1])}
        power = np.asarray(data["power"], float)
        self._power = None if np.isnan(power).any() else (float(power[0]), float(power[1]))
        self.exchanges = int(data["exchanges"])
        start = float(data["start_time"])
        self.start_time = None if np.isnan(start) else start
        self.info = None
