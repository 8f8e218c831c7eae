"""Volume-averaged incompressible Navier-Stokes on a fixed staggered grid (Tomac & Gutierrez
2013, Eqs. 9-11; physics.md sec. 6), by a projection (fractional-step) method.

    rho_f [d(e v)/dt + div(e v v)] = -e grad p + mu lap(e v) + f + e rho_f g     (Eq. 9)
    d e/dt + div(e v) = 0                                                       (Eq. 10)

v: interstitial fluid velocity [m/s] (e v is the superficial velocity); e: porosity [-], given
per cell by the caller at every step; p: pressure [Pa]; mu: viscosity [Pa s]; rho_f: density
[kg/m^3]; f = beta (u_p - v) + b: the drag of the particles, with beta [kg/(m^3 s)] and mean
particle velocity u_p per cell, plus an optional body force b [N/m^3].

With Eq. 10 the left side of Eq. 9 equals rho_f e (dv/dt + v . grad v), the form discretised.
One step of size dt:

1. predictor, at every face with a momentum equation (porosity at the new time level):
   (rho_f e/dt + beta) v* = rho_f e/dt v^n - rho_f e (v.grad v)^n + mu lap(e v^n) + b
                            + beta u_p [+ e rho_f g],
   advection and viscosity explicit, drag implicit (so beta dt / (rho_f e) >> 1 is stable);
2. pressure: div(e a grad p) = div(e v*) + (e^{n+1} - e^n)/dt with a = e / (rho_f e/dt + beta)
   (``pressure.py``), a sparse SPD system solved by SciPy;
3. correction v^{n+1} = v* - a grad p, so that (e^{n+1} - e^n)/dt + div(e v^{n+1}) = 0 holds
   cell by cell to solver tolerance, and the drag and pressure are both implicit:
   (rho_f e/dt + beta) v^{n+1} = ... + beta u_p - e grad p^{n+1}.

Pressure: by default ``pressure="dynamic"``: p excludes the hydrostatic part rho_f g.(x - lo),
the term e rho_f g is omitted and ``gravity`` serves only to report the total pressure
gradient; particles then need an explicit buoyancy -rho_f V_p g (physics.md sec. 5).
``pressure="total"`` keeps e rho_f g in Eq. 9 and hydrostatic p (Outflow faces then hold the
hydrostatic value). Particles get buoyancy either through -V_p grad p_total
(``pressure_gradient(state, total=True)``) or explicitly, never both.

Grid and storage: MAC staggering (``grid.py``), which makes the discrete divergence of the
corrected velocity vanish exactly and needs no pressure smoothing. Face porosity, drag
coefficient and body force are means of the two adjacent cells; the drag is split per cell, so
the force of cell i's particles on the fluid is V beta_i (u_p,i - v_cell) on cells away from
boundaries; a face of prescribed velocity (wall, inflow) or an Outflow face carries no momentum
equation, so its half is missing in the cells beside it. ``StepInfo.drag_force`` is exactly
what the fluid received: apply its negative to the particles for a zero-sum exchange.

Limits: advection and viscosity are explicit (``max_stable_dt``); Outflow is a plain
zero-gradient condition, so keep it where the flow leaves (backflow through it is not
controlled).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lubdem.fluid import operators as ops
from lubdem.fluid.boundary import Boundaries, Outflow, Periodic, normal_velocity
from lubdem.fluid.grid import AXES, Grid
from lubdem.fluid.pressure import PressureSolve, has_dirichlet

PRESSURE_MODES = ("dynamic", "total")


@dataclass
class FluidState:
    """Fluid fields at one time level; plain arrays, serialisable with ``to_dict``.

    velocity: one face array per component (``Grid.face_shape(d)``), interstitial [m/s].
    pressure: cell array [Pa] (also the warm start of an iterative pressure solve).
    porosity: cell array [-], the e of this time level.
    time [s], step: counters.
    """

    velocity: tuple[np.ndarray, ...]
    pressure: np.ndarray
    porosity: np.ndarray
    time: float = 0.0
    step: int = 0

    def to_dict(self) -> dict[str, np.ndarray]:
        out = {f"velocity_{AXES[d]}": u.copy() for d, u in enumerate(self.velocity)}
        out.update(pressure=self.pressure.copy(), porosity=self.porosity.copy(),
                   time=np.float64(self.time), step=np.int64(self.step))
        return out

    @classmethod
    def from_dict(cls, data) -> FluidState:
        dim = sum(f"velocity_{a}" in data for a in AXES)
        return cls(
            velocity=tuple(np.array(data[f"velocity_{AXES[d]}"], dtype=np.float64)
                           for d in range(dim)),
            pressure=np.array(data["pressure"], dtype=np.float64),
            porosity=np.array(data["porosity"], dtype=np.float64),
            time=float(data["time"]),
            step=int(data["step"]),
        )

    def copy(self) -> FluidState:
        return FluidState.from_dict(self.to_dict())


@dataclass(frozen=True)
class StepInfo:
    """What one step did.

    drag_force: (*shape, dim) force of the particles on the fluid in each cell [N] (the
    particles of that cell feel its negative).
    continuity_residual: max |(e^{n+1} - e^n)/dt + div(e v^{n+1})| over cells [1/s].
    compatibility_defect: with no Outflow face, the rate V sum(de/dt) [m^3/s] that an
    incompressible fluid in a closed box cannot follow (e.g. from clamping porosity); it is
    removed uniformly before the solve and shows up in the continuity residual. 0 otherwise.
    pressure_iterations: CG iterations (0 for the direct solver).
    matrix_rebuilt: whether the pressure matrix (and its factorisation) was rebuilt.
    """

    drag_force: np.ndarray = field(repr=False)
    continuity_residual: float
    compatibility_defect: float
    pressure_iterations: int
    matrix_rebuilt: bool


class FluidSolver:
    """Projection solver of Eqs. 9-10 on ``grid`` with ``boundaries``.

    viscosity mu [Pa s] > 0; density rho_f [kg/m^3] > 0; gravity g [m/s^2] (dim entries) or
    None; pressure "dynamic" (default) or "total" (see module doc); upwind in [0, 1]: weight
    of first-order upwinding in the advective term (1, the default, is robust on coarse
    particle grids; 0 is second-order central, stable only at cell Reynolds numbers <= 2);
    pressure_solver "direct" (banded Cholesky or SuperLU, refactorised only when dt, porosity
    or beta change: ``pressure.PressureSolve``) or "cg" (Jacobi-preconditioned CG to
    ``pressure_rtol``, warm-started).
    """

    def __init__(self, grid: Grid, boundaries: Boundaries, *, viscosity: float, density: float,
                 gravity=None, pressure: str = "dynamic", upwind: float = 1.0,
                 pressure_solver: str = "direct", pressure_rtol: float = 1e-10,
                 pressure_maxiter: int | None = None):
        self.grid = grid
        self.boundaries = boundaries
        self.faces = boundaries.faces(grid.dim)
        if not viscosity > 0:
            raise ValueError(f"fluid viscosity = {viscosity} [Pa s]: must be > 0")
        if not density > 0:
            raise ValueError(f"fluid density = {density} [kg/m^3]: must be > 0")
        if pressure not in PRESSURE_MODES:
            raise ValueError(f"pressure = {pressure!r}: choose one of {PRESSURE_MODES}")
        if not 0.0 <= upwind <= 1.0:
            raise ValueError(f"upwind = {upwind}: must lie in [0, 1]")
        self.viscosity = float(viscosity)
        self.density = float(density)
        self.pressure_mode = pressure
        self.upwind = float(upwind)
        if gravity is None:
            self.gravity = np.zeros(grid.dim)
        else:
            g = np.asarray(gravity, dtype=np.float64)
            if g.shape != (grid.dim,):
                raise ValueError(f"gravity = {gravity}: needs {grid.dim} entries [m/s^2]")
            self.gravity = g
        self._periodic = tuple(isinstance(lo, Periodic) for lo, _ in self.faces)
        self._pressure = PressureSolve(pressure_solver, pressure_rtol, pressure_maxiter)
        self._outflow_pressure = tuple(self._boundary_pressure(d) for d in range(grid.dim))
        # 1 on faces that carry a momentum equation, 0 on non-periodic boundary faces.
        self._momentum_face = tuple(self._interior_mask(d) for d in range(grid.dim))

    # ---- set-up helpers -------------------------------------------------------------------

    def _interior_mask(self, d: int) -> np.ndarray:
        m = np.ones(self.grid.face_shape(d))
        if not self._periodic[d]:
            m[ops._at(self.grid.dim, d, 0)] = 0.0
            m[ops._at(self.grid.dim, d, -1)] = 0.0
        return m

    def _boundary_pressure(self, d: int):
        """Pressure held on the lo/hi Outflow faces of axis d: 0, or hydrostatic in "total"."""
        if self.pressure_mode == "dynamic" or not np.any(self.gravity):
            return 0.0, 0.0
        x = self.grid.cell_coordinates() - np.asarray(self.grid.lo)
        out = []
        for wall in (self.grid.lo[d], self.grid.hi[d]):
            xf = x[ops._at(self.grid.dim, d, 0)].copy()
            xf[..., d] = wall - self.grid.lo[d]
            out.append(self.density * xf @ self.gravity)
        return tuple(out)

    def hydrostatic_pressure(self) -> np.ndarray:
        """rho_f g . (x - lo) at cell centres [Pa] (zero without gravity)."""
        x = self.grid.cell_coordinates() - np.asarray(self.grid.lo)
        return self.density * (x @ self.gravity)

    def initial_state(self, *, velocity=None, porosity=1.0) -> FluidState:
        """Uniform velocity [m/s] (default at rest) and porosity, zero pressure; the normal
        velocity on boundary faces with a prescribed one is set to it. Not projected: the first
        step does that."""
        dim = self.grid.dim
        vel = np.zeros(dim) if velocity is None else np.asarray(velocity, dtype=np.float64)
        if vel.shape != (dim,):
            raise ValueError(f"initial velocity {velocity}: needs {dim} entries [m/s]")
        comps = [np.full(self.grid.face_shape(d), vel[d]) for d in range(dim)]
        self._apply_normal_conditions(comps)
        e = self._cell_field(porosity, "porosity")
        self._check_porosity(e, "porosity")
        return FluidState(tuple(comps), np.zeros(self.grid.shape), e)

    def _apply_normal_conditions(self, comps) -> None:
        for d, u in enumerate(comps):
            if self._periodic[d]:
                u[ops._at(self.grid.dim, d, -1)] = u[ops._at(self.grid.dim, d, 0)]
                continue
            for idx, nb, bc in ((0, 1, self.faces[d][0]), (-1, -2, self.faces[d][1])):
                value = normal_velocity(bc, d)
                face = ops._at(self.grid.dim, d, idx)
                if value is None:  # Outflow: zero normal gradient
                    u[face] = u[ops._at(self.grid.dim, d, nb)]
                else:
                    u[face] = value

    # ---- input checks ---------------------------------------------------------------------

    def _cell_field(self, value, name: str) -> np.ndarray:
        a = np.asarray(value, dtype=np.float64)
        try:
            return np.broadcast_to(a, self.grid.shape).copy()
        except ValueError:
            raise ValueError(
                f"{name}: shape {a.shape} does not fit the grid's cells {self.grid.shape}"
            ) from None

    def _cell_vector(self, value, name: str) -> np.ndarray:
        shape = (*self.grid.shape, self.grid.dim)
        if value is None:
            return np.zeros(shape)
        a = np.asarray(value, dtype=np.float64)
        try:
            return np.broadcast_to(a, shape)
        except ValueError:
            raise ValueError(
                f"{name}: shape {a.shape} fits neither ({self.grid.dim},) nor {shape}"
            ) from None

    @staticmethod
    def _check_porosity(e: np.ndarray, name: str) -> None:
        if not (np.all(e > 0.0) and np.all(e <= 1.0)):
            raise ValueError(
                f"{name}: porosity must lie in (0, 1], got min {e.min():.3g}, max {e.max():.3g}"
                " (clamp it from below when depositing particle volume)"
            )

    def check_state(self, state: FluidState) -> None:
        """Raise if the state's arrays do not fit this solver's grid."""
        if len(state.velocity) != self.grid.dim:
            raise ValueError(f"state has {len(state.velocity)} velocity components, grid is "
                             f"{self.grid.dim}D")
        for d, u in enumerate(state.velocity):
            if u.shape != self.grid.face_shape(d):
                raise ValueError(f"state velocity_{AXES[d]} has shape {u.shape}, the grid needs "
                                 f"{self.grid.face_shape(d)}")
        for name in ("pressure", "porosity"):
            if getattr(state, name).shape != self.grid.shape:
                raise ValueError(f"state {name} has shape {getattr(state, name).shape}, the "
                                 f"grid needs {self.grid.shape}")

    # ---- the step -------------------------------------------------------------------------

    def step(self, state: FluidState, dt: float, *, porosity_new=None, beta=None,
             particle_velocity=None, body_force=None) -> tuple[FluidState, StepInfo]:
        """Advance by dt [s]; returns the new state and a ``StepInfo``. ``state`` is unchanged.

        porosity_new: e^{n+1} per cell [-] (default: state.porosity, a static bed).
        beta: drag coefficient per cell or scalar [kg/(m^3 s)] >= 0 (default 0).
        particle_velocity: mean particle velocity u_p per cell (*shape, dim) or (dim,) [m/s].
        body_force: b per cell (*shape, dim) or (dim,) [N/m^3], explicit.
        Stability needs dt <= ``max_stable_dt(state)``; the drag sets no limit.
        """
        if not dt > 0:
            raise ValueError(f"fluid dt = {dt}: must be > 0")
        self.check_state(state)
        grid, faces, dim = self.grid, self.faces, self.grid.dim
        h = grid.spacing
        rho, mu = self.density, self.viscosity
        e_old = state.porosity
        e_new = e_old if porosity_new is None else self._cell_field(porosity_new, "porosity_new")
        self._check_porosity(e_new, "porosity_new")
        beta = self._cell_field(0.0 if beta is None else beta, "beta")
        if np.any(beta < 0) or not np.all(np.isfinite(beta)):
            raise ValueError("beta: the drag coefficient must be finite and >= 0 [kg/(m^3 s)]")
        u_p = self._cell_vector(particle_velocity, "particle_velocity")
        body = self._cell_vector(body_force, "body_force")
        gravity_term = self.pressure_mode == "total"

        padded = [ops.pad_face(u, d, faces, velocity=True) for d, u in enumerate(state.velocity)]
        predicted, coef, e_face = [], [], []
        for d in range(dim):
            per = self._periodic[d]
            ef = ops.cell_to_face(e_new, d, per)
            bf = ops.cell_to_face(beta, d, per)
            source = ops.cell_to_face(beta * u_p[..., d] + body[..., d], d, per)
            if gravity_term:
                source = source + ef * rho * self.gravity[d]
            w = ops.pad_face(ef, d, faces, velocity=False) * padded[d]
            inertia = rho * ef / dt
            rhs = (inertia * state.velocity[d] - rho * ef * ops.advection(padded, d, h, self.upwind)
                   + mu * ops.laplacian(w, h) + source)
            denom = inertia + bf
            predicted.append(rhs / denom)
            coef.append(ef / denom)
            e_face.append(ef)
        self._apply_normal_conditions(predicted)

        p, defect, iterations, rebuilt = self._solve_pressure(
            state.pressure, predicted, coef, e_face, (e_new - e_old) / dt)
        velocity = []
        for d in range(dim):
            lo_p, hi_p = self._outflow_pressure[d]
            grad = ops.face_gradient(p, d, h[d], faces, lo_p, hi_p)
            velocity.append(predicted[d] - coef[d] * grad)
        new = FluidState(tuple(velocity), p, e_new.copy(), state.time + dt, state.step + 1)
        residual = self.continuity_residual(new, e_old, e_new, dt)
        info = StepInfo(
            drag_force=self._drag_force(velocity, beta, u_p),
            continuity_residual=float(np.max(np.abs(residual))),
            compatibility_defect=defect,
            pressure_iterations=iterations,
            matrix_rebuilt=rebuilt,
        )
        return new, info

    def _solve_pressure(self, p_old, predicted, coef, e_face, dedt):
        grid, faces, dim = self.grid, self.faces, self.grid.dim
        h = grid.spacing
        conductance = []
        for d in range(dim):
            c = e_face[d] * coef[d] * grid.face_area(d) / h[d]
            if not self._periodic[d]:
                for idx, bc in ((0, faces[d][0]), (-1, faces[d][1])):
                    face = ops._at(dim, d, idx)
                    c[face] = 2.0 * c[face] if isinstance(bc, Outflow) else 0.0
            conductance.append(c)
        matrix, rebuilt = self._pressure.operator(grid.shape, faces, conductance)
        flux = [e_face[d] * predicted[d] for d in range(dim)]
        rhs = -grid.cell_volume * (ops.divergence(flux, h) + dedt)
        for d in range(dim):
            for idx, cell, bc, pb in ((0, 0, faces[d][0], self._outflow_pressure[d][0]),
                                      (-1, -1, faces[d][1], self._outflow_pressure[d][1])):
                if isinstance(bc, Outflow):
                    rhs[ops._at(dim, d, cell)] += conductance[d][ops._at(dim, d, idx)] * pb
        rhs = rhs.ravel()
        defect = 0.0
        guess = p_old.ravel()
        pinned = not has_dirichlet(faces)
        if pinned:
            defect = -float(rhs.sum())
            rhs = rhs + defect / rhs.size
            rhs[0] = 0.0
            guess = guess - guess[0]
        p, iterations = self._pressure.solve(matrix, rhs, guess)
        if pinned:
            p = p - p.mean()
        return p.reshape(grid.shape), defect, iterations, rebuilt

    def _drag_force(self, velocity, beta, u_p) -> np.ndarray:
        """Force on the fluid per cell [N]: each face with a momentum equation splits its drag
        V (beta u_p - beta v)_f into the halves V/2 beta_i (u_p,i - v_f) of its two cells."""
        half = 0.5 * self.grid.cell_volume * beta
        out = np.empty((*self.grid.shape, self.grid.dim))
        for d, v in enumerate(velocity):
            m = self._momentum_face[d]
            n = self.grid.shape[d]
            lo = ops._at(self.grid.dim, d, slice(0, n))
            hi = ops._at(self.grid.dim, d, slice(1, n + 1))
            out[..., d] = half * (m[lo] * (u_p[..., d] - v[lo]) + m[hi] * (u_p[..., d] - v[hi]))
        return out

    # ---- diagnostics and fields for the coupling -------------------------------------------

    def continuity_residual(self, state: FluidState, porosity_old, porosity_new,
                            dt: float) -> np.ndarray:
        """(e_new - e_old)/dt + div(e_new v) per cell [1/s], v = state's velocity (Eq. 10)."""
        e_new = self._cell_field(porosity_new, "porosity_new")
        e_old = self._cell_field(porosity_old, "porosity_old")
        flux = [ops.cell_to_face(e_new, d, self._periodic[d]) * u
                for d, u in enumerate(state.velocity)]
        return (e_new - e_old) / dt + ops.divergence(flux, self.grid.spacing)

    def cell_velocity(self, state: FluidState) -> np.ndarray:
        """Interstitial velocity at cell centres, (*shape, dim) [m/s]: mean of the two faces."""
        return np.stack([ops.face_to_cell(u, d) for d, u in enumerate(state.velocity)], axis=-1)

    def pressure_gradient(self, state: FluidState, *, total: bool = False) -> np.ndarray:
        """grad p at cell centres, (*shape, dim) [Pa/m]: mean of the two face gradients.

        total=False gives the dynamic pressure's gradient, total=True includes the hydrostatic
        rho_f g (for buoyancy through -V_p grad p). Faces with a prescribed normal velocity
        take the gradient of the nearest interior face.
        """
        dim = self.grid.dim
        out = np.empty((*self.grid.shape, dim))
        for d in range(dim):
            lo_p, hi_p = self._outflow_pressure[d]
            g = ops.face_gradient(state.pressure, d, self.grid.spacing[d], self.faces, lo_p, hi_p)
            n = self.grid.shape[d]
            if not self._periodic[d] and n > 1:
                for idx, nb, bc in ((0, 1, self.faces[d][0]), (n, n - 1, self.faces[d][1])):
                    if not isinstance(bc, Outflow):
                        g[ops._at(dim, d, idx)] = g[ops._at(dim, d, nb)]
            out[..., d] = ops.face_to_cell(g, d)
        hydro = self.density * self.gravity
        if self.pressure_mode == "dynamic" and total:
            out += hydro
        elif self.pressure_mode == "total" and not total:
            out -= hydro
        return out

    def max_stable_dt(self, state: FluidState) -> float:
        """Explicit limit of the advective and viscous terms [s]:
        1 / (sum_k max|v_k| / h_k + 2 nu sum_k 1/h_k^2), nu = mu/rho_f. Multiply by a safety
        factor (e.g. 0.5). The implicit drag adds no limit."""
        h = np.asarray(self.grid.spacing)
        nu = self.viscosity / self.density
        rate = sum(float(np.max(np.abs(u))) / h[d] for d, u in enumerate(state.velocity))
        rate += 2.0 * nu * float(np.sum(1.0 / h**2))
        return 1.0 / rate
