"""Run a configured simulation and write its run directory.

Layout of ``DIR``:
    run.h5          time series (/series), particle frames (/frames), the full config text,
                    lubdem version and random seed (flushed after every write)
    summary.json    the scenario's scalar results (written atomically at the end)
    checkpoint.h5   the whole run state every run.checkpoint_interval, written atomically;
                    ``lubdem run --restart DIR`` continues from it (``io/checkpoint.py``)
    blowup_checkpoint.h5  the state where a broken run was stopped (``health.py``)
    lock.json       while a run writes: its host, process id and start time (``io/lock.py``)
    particles.pvd   ParaView time index of vtk/particles_NNNNNN.vtp (position, velocity,
                    radius, force, id, ...)
    fluid.pvd       with a fluid grid: index of vtk/fluid_NNNNNN.vtr (cell velocity,
                    pressure, porosity, drag_force), written with each particle frame
"""

from __future__ import annotations

import contextlib
import json
import math
import signal
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lubdem import __version__, health, memory, scenarios
from lubdem.analysis.energy import BUDGET_RESIDUALS, BUDGET_TERMS, energy_budget, energy_row
from lubdem.builder import build
from lubdem.config import Config, ConfigError, parse_config
from lubdem.coupling import GridFluid
from lubdem.io import PvdIndex, RunFile, write_grid_vtr, write_particles_vtp, write_surface_vtp
from lubdem.io.checkpoint import read_checkpoint, write_checkpoint
from lubdem.io.files import WriteError, reason, replace_atomic
from lubdem.io.lock import RunLock
from lubdem.simulation import Simulation
from lubdem.walls.tessellate import triangles, view_box


def particle_fields(p) -> dict[str, np.ndarray]:
    return {"id": p.id, "type": p.type, "radius": p.radius, "position": p.x, "velocity": p.v,
            "angular_velocity": p.omega, "force": p.force}


#: The load on a wall body in its series columns ``wall_<name>_<quantity>_<axis>``: the force
#: the particles exert on it [N] and its torque about the wall's centre [N m].
WALL_LOAD_COLUMNS = tuple((q, a) for q in ("force", "torque") for a in "xyz")


def wall_loads(sim) -> dict[str, dict[str, list[float]]]:
    """Each wall body's load at the last evaluation: name -> ``force`` [N], ``torque``
    [N m] (3 components each; about the wall's centre)."""
    load = sim.wall_load
    return {name: {"force": load[b, 0:3].tolist(), "torque": load[b, 3:6].tolist()}
            for b, name in enumerate(sim.system.walls.names)}


def flat_summary(summary: dict) -> dict:
    """The summary with ``wall_forces`` as scalars (run.h5 keeps scalars only), named as the
    series columns: ``wall_<name>_force_x`` ..."""
    flat = {k: v for k, v in summary.items() if k != "wall_forces"}
    for name, load in summary.get("wall_forces", {}).items():
        for q, a in WALL_LOAD_COLUMNS:
            flat[f"wall_{name}_{q}_{a}"] = load[q]["xyz".index(a)]
    return flat


def series_row(sim, scenario) -> dict[str, float]:
    """One run.h5 time-series row: the energies, each wall's load, then the scenario's own
    columns."""
    row = energy_row(sim)
    load = sim.wall_load
    for b, name in enumerate(sim.system.walls.names):
        row.update({f"wall_{name}_{q}_{a}": float(load[b, k])
                    for k, (q, a) in enumerate(WALL_LOAD_COLUMNS)})
    if hasattr(scenario, "series_row"):
        row.update(scenario.series_row(sim))
    return row


def write_json_atomic(path: Path, data: dict) -> None:
    text = json.dumps(data, indent=2, sort_keys=True) + "\n"
    replace_atomic(path, lambda tmp: tmp.write_text(text))


class _Every:
    """Fires once each time the simulated time passes a multiple of ``interval`` [s] (steps
    may vary in length: see ``System.flight_dt``)."""

    def __init__(self, interval: float, t0: float = 0.0):
        self.interval = interval
        self.next = t0 + interval

    def __call__(self, t: float) -> bool:
        if t < self.next * (1.0 - 1e-12):
            return False
        self.next += self.interval * max(1, math.floor((t - self.next) / self.interval) + 1)
        return True


class Interrupted(RuntimeError):
    """The run was stopped by Ctrl-C (SIGINT) after writing a checkpoint."""


class WriteFailed(RuntimeError):
    """A file of the run directory could not be written; the message (one line) names it, the
    reason, and what was kept: the last intact checkpoint and how to continue from it."""


def _write_failure(exc: WriteError, out: Path, kept: tuple[float, int] | None) -> WriteFailed:
    again = f"once the cause is fixed, start the run again with `lubdem run CONFIG --out {out}`"
    if kept is None:
        where = f"no checkpoint was written yet: {again}"
    elif not (out / CHECKPOINT).is_file():  # the directory itself vanished, say
        where = f"its checkpoint {out / CHECKPOINT} is gone too: {again}"
    else:
        t, step = kept
        where = (f"kept {out / CHECKPOINT} at t = {t:.6g} s (step {step}), with run.h5 up to "
                 f"it: once the cause is fixed, continue with `lubdem run --restart {out}`")
    return WriteFailed(f"could not write {exc.path}: {exc.reason}; {where}")


class _Stop:
    """Turns SIGINT into a flag checked between steps, so a checkpoint is never taken of a
    half-finished step. Outside the main thread (a sweep worker) it leaves signals alone."""

    def __init__(self):
        self.requested = False
        self._old = None

    def __enter__(self):
        try:
            self._old = signal.signal(signal.SIGINT, self._handle)
        except ValueError:  # not the main thread
            self._old = None
        return self

    def _handle(self, signum, frame):
        self.requested = True

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)


CHECKPOINT = "checkpoint.h5"
BLOWUP_CHECKPOINT = "blowup_checkpoint.h5"


def grid_fluid(system) -> GridFluid | None:
    """The run's fluid-grid coupling, if it has one."""
    return next((p for p in system.providers if isinstance(p, GridFluid)), None)


#: Checkpoint keys of the force providers' own state: "providers/<index>/<key>" for each
#: provider with ``to_dict``/``from_dict``; "coupling/" is where earlier versions kept the
#: fluid grid's.
def _fluid_grid_attrs(fluid: GridFluid) -> dict:
    g = fluid.grid
    return {"lo": np.array(g.lo), "hi": np.array(g.hi), "shape": np.array(g.shape),
            "depth": g.depth if g.depth is not None else np.nan}


def _grid_nodes(fluid: GridFluid) -> list[np.ndarray]:
    g = fluid.grid
    nodes = [np.linspace(lo, hi, n + 1) for lo, hi, n in zip(g.lo, g.hi, g.shape)]
    if g.dim == 2:
        nodes.append(np.array([0.0, g.depth]))
    return nodes


@dataclass
class _Outputs:
    """The run directory's writers and their schedules."""

    out: Path
    rf: RunFile
    pvd: PvdIndex | None
    frame_every: _Every
    series_every: _Every
    checkpoint_every: _Every
    fluid: GridFluid | None = None
    fluid_pvd: PvdIndex | None = None
    walls_pvd: PvdIndex | None = None
    system: object = None  # (for the walls' drawing)
    _view: tuple | None = None  # the box the infinite walls are drawn across

    def write_walls(self, k: int, state) -> None:
        """vtk/walls_NNNNNN.vtp: the walls where they are at the frame's time."""
        st = self.system
        if self._view is None:
            d = st.domain
            finite = [d.lo[a] if d.hi[a] > d.lo[a] else 0.0 for a in range(3)]
            self._view = view_box(state.particles.x, state.particles.radius, finite,
                                  [d.hi[a] for a in range(3)])
        points, tris, body = triangles(st.walls.at(state.time), st.walls.body, *self._view,
                                       st.dim)
        name = Path("vtk") / f"walls_{k:06d}.vtp"
        write_surface_vtp(self.out / name, points, tris, {"wall": body})
        self.walls_pvd.add(state.time, self.out / name)

    def write_frame(self, state) -> None:
        fields = particle_fields(state.particles)
        cells = self.fluid.fields() if self.fluid is not None and self.fluid.state else None
        k = self.rf.write_frame(state.time, fields, fluid=cells,
                                fluid_grid=_fluid_grid_attrs(self.fluid) if cells else None)
        if self.pvd:
            name = Path("vtk") / f"particles_{k:06d}.vtp"
            write_particles_vtp(self.out / name, state.particles.x,
                                {key: val for key, val in fields.items() if key != "position"})
            self.pvd.add(state.time, self.out / name)
            if self.walls_pvd is not None:
                self.write_walls(k, state)
            if cells is not None and self.fluid_pvd is not None:
                name = Path("vtk") / f"fluid_{k:06d}.vtr"
                write_grid_vtr(self.out / name, _grid_nodes(self.fluid), cells)
                self.fluid_pvd.add(state.time, self.out / name)


def _confined_axes(cfg: Config, dim: int) -> np.ndarray | None:
    d = cfg.domain
    if d is None or not d.walls:
        return None
    periodic = d.periodic or [False] * dim
    return ~np.array(periodic[:dim], bool)


class _Run:
    """One run in progress: simulation, scenario, outputs; checkpoints all of it."""

    def __init__(self, cfg, config_text, sim, scenario, outputs, t_end, wall_before=0.0,
                 energy_start=None, kept=None):
        self.cfg, self.config_text = cfg, config_text
        self.sim, self.scenario, self.outputs = sim, scenario, outputs
        self.t_end = t_end
        self.wall_before = wall_before
        #: The energies at the run's start, for the summary's energy budget.
        self.energy_start = energy_start if energy_start is not None else energy_row(sim)
        self.confined = _confined_axes(cfg, sim.system.dim)
        self.t0 = time.perf_counter()
        #: (time [s], step) of the last checkpoint written intact, if any.
        self.kept: tuple[float, int] | None = kept

    def wall_time(self) -> float:
        return self.wall_before + time.perf_counter() - self.t0

    def check(self) -> None:
        health.check(self.sim, self.cfg.run.max_overlap, self.confined)

    def checkpoint(self, name: str = CHECKPOINT) -> Path:
        o, sim = self.outputs, self.sim
        o.rf.flush()
        meta = {
            "t_end": self.t_end,
            "series_rows": o.rf.series_rows,
            "frames": o.rf.frames,
            "next_frame": o.frame_every.next,
            "next_series": o.series_every.next,
            "next_checkpoint": o.checkpoint_every.next,
            "pvd": o.pvd.entries if o.pvd else None,
            "fluid_pvd": o.fluid_pvd.entries if o.fluid_pvd else None,
            "walls_pvd": o.walls_pvd.entries if o.walls_pvd else None,
            "walls_view": [v.tolist() for v in o._view] if o._view is not None else None,
            "scenario": self.scenario.state_dict(),
            "diagnostics": sim.diagnostics,
            "wall_time": self.wall_time(),
            "threads": sim.system.threads,
            "energy_start": self.energy_start,
            "plugins": self.cfg.plugins,  # absolute paths (config.resolve_plugins)
            "mesh_files": {str(k): w.file for k, w in enumerate(self.cfg.walls)
                           if getattr(w, "file", None) is not None},  # absolute likewise
        }
        arrays = sim.state_dict()
        path = write_checkpoint(o.out / name, arrays, meta,
                                config_text=self.config_text, version=__version__)
        if name == CHECKPOINT:
            self.kept = (sim.state.time, sim.state.step)
        return path

    def execute(self, progress: bool) -> dict:
        """Run to the end and write the summary; a failed write raises WriteFailed."""
        try:
            return self._execute(progress)
        except WriteError as exc:
            raise _write_failure(exc, self.outputs.out, self.kept) from None

    def _execute(self, progress: bool) -> dict:
        sim, o, state = self.sim, self.outputs, self.sim.state
        system = sim.system
        bar = None
        if progress:
            from tqdm import tqdm

            total = self.cfg.run.duration
            bar = tqdm(total=total, initial=total - (self.t_end - state.time), unit="s",
                       mininterval=0.5, smoothing=0.1,
                       bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s simulated "
                                  "[{elapsed}<{remaining}]")

            def show():
                # Absolute, not a sum of increments, and capped: the last step may pass
                # t_end by round-off, and tqdm warns beyond its total.
                bar.n = min(total, total - (self.t_end - state.time))
                bar.update(0)
        try:
            with _Stop() as stop:
                while state.time < self.t_end - 0.5 * system.dt:
                    sim.step()
                    done = getattr(self.scenario, "done", False)
                    if state.step % health.CHECK_STEPS == 0:
                        self.check()
                    if o.series_every(state.time) or done:
                        o.rf.append_series(**series_row(sim, self.scenario))
                    if o.frame_every(state.time) or done:
                        self.check()
                        o.write_frame(state)
                    if bar is not None and state.step % 200 == 0:
                        show()
                    if done:
                        break
                    if o.checkpoint_every(state.time):
                        self.check()
                        self.checkpoint()
                    if stop.requested:
                        self.check()
                        path = self.checkpoint()
                        raise Interrupted(f"interrupted at step {state.step} (t = "
                                          f"{state.time:.6g} s); checkpoint {path}: continue "
                                          f"with `lubdem run --restart {o.out}`")
        except health.BlowUp as exc:
            o.rf.flush()
            path = self.checkpoint(BLOWUP_CHECKPOINT)
            good = o.out / CHECKPOINT
            last = f"; last good checkpoint: {good}" if good.is_file() else ""
            raise health.BlowUp(f"{exc}. State at the stop: {path}{last}") from None
        finally:
            if bar is not None:
                show()
                bar.close()
            _flush_unless_failing(o.rf)
        summary = {
            "scenario": self.cfg.scenario.kind,
            "lubdem_version": __version__,
            "seed": self.cfg.run.seed,
            "dim": system.dim,
            "dt": system.dt,
            "flight_dt": system.flight_dt or system.dt,
            "steps": state.step,
            "simulated_time": state.time,
            "wall_time": self.wall_time(),
            "neighbor_builds": state.pairs.builds,
            "wall_forces": wall_loads(self.sim),
            **self.scenario.summary(),
        }
        if system.track_energy and "budget_residual" not in summary:  # (sediment: its own)
            budget = energy_budget(self.energy_start, energy_row(self.sim))
            summary.update({f"budget_{k}": budget[k] for k in (*BUDGET_TERMS,
                                                                *BUDGET_RESIDUALS)})
        if o.fluid is not None and o.fluid.info is not None:
            info = o.fluid.info
            summary.update(fluid_exchanges=o.fluid.exchanges,
                           fluid_clamped_cells=int(info.clamped_cells),
                           fluid_min_raw_porosity=float(info.min_raw_porosity),
                           fluid_continuity_residual=float(info.fluid.continuity_residual))
        o.rf.write_summary(flat_summary(summary))
        write_json_atomic(o.out / "summary.json", summary)
        return summary


def _flush_unless_failing(rf: RunFile) -> None:
    """Write the buffered series rows on the way out, unless a write just failed (whose error
    must be the one reported)."""
    failing = isinstance(sys.exc_info()[1], WriteError)
    try:
        rf.flush()
    except WriteError:
        if not failing:
            raise


def _schedules(cfg: Config, t_start: float):
    duration = cfg.run.duration
    frame = cfg.run.output_interval or duration / 50
    series = cfg.run.series_interval or cfg.run.output_interval or duration / 50
    checkpoint = cfg.run.checkpoint_interval or duration / 10
    return _Every(frame, t_start), _Every(series, t_start), _Every(checkpoint, t_start)


def run_config(cfg: Config, out_dir: str | Path, *, config_text: str = "",
               progress: bool = False) -> dict:
    """Build, run and write ``cfg`` into ``out_dir``; returns the summary dict.

    Raises ValueError for a set-up that cannot run (nothing is written then),
    ``io.lock.DirectoryInUse`` if another live run writes into ``out_dir``,
    ``health.BlowUp`` when the run breaks down and ``Interrupted`` on Ctrl-C (both after a
    checkpoint), ``WriteFailed`` when a file cannot be written (after which the last
    checkpoint is intact)."""
    system, state = build(cfg)
    memory.check(system, state)
    sim = Simulation(system, state)
    scenario = scenarios.get(cfg.scenario.kind)(sim, cfg)
    sim.observers.append(scenario.observe)
    out = Path(out_dir)
    with _setting_up(out, None):
        out.mkdir(parents=True, exist_ok=True)
    with _locked(out, None):
        with _setting_up(out, None):
            for stale in (CHECKPOINT, BLOWUP_CHECKPOINT, "summary.json"):
                (out / stale).unlink(missing_ok=True)
            pvd = PvdIndex(out / "particles.pvd") if cfg.run.vtk else None
            if pvd:
                (out / "vtk").mkdir(exist_ok=True)
            rf = RunFile.create(out / "run.h5", config_text=config_text, version=__version__,
                                seed=cfg.run.seed, attrs={"dt": system.dt, "dim": system.dim},
                                walls=system.walls.to_arrays() if system.walls.count else None)
            fluid = grid_fluid(system)
            fluid_pvd = PvdIndex(out / "fluid.pvd") if pvd and fluid else None
            walls_pvd = PvdIndex(out / "walls.pvd") if pvd and system.walls.count else None
            outputs = _Outputs(out, rf, pvd, *_schedules(cfg, state.time), fluid, fluid_pvd,
                               walls_pvd, system)
            run = _Run(cfg, config_text, sim, scenario, outputs, state.time + cfg.run.duration)
            run.check()
            rf.append_series(**series_row(sim, scenario))
            outputs.write_frame(state)
        return run.execute(progress)


@contextlib.contextmanager
def _setting_up(out: Path, kept: tuple[float, int] | None):
    """OSErrors of the block (the writes before the first step) come out as WriteFailed."""
    try:
        yield
    except OSError as exc:
        named = exc if isinstance(exc, WriteError) else WriteError(
            exc.filename or out, reason(exc), exc.errno)
        raise _write_failure(named, out, kept) from None


@contextlib.contextmanager
def _locked(out: Path, kept: tuple[float, int] | None):
    """Hold the run directory's lock for the block (``io/lock.py``)."""
    lock = RunLock(out)
    with _setting_up(out, kept):
        lock.acquire()
    try:
        yield
    finally:
        lock.release()


def restart_run(out_dir: str | Path, *, progress: bool = False) -> dict:
    """Continue the run in ``out_dir`` from its checkpoint, to the end its config asks for.
    On the same machine and thread count the result is bitwise the uninterrupted run's."""
    out = Path(out_dir)
    arrays, meta, config_text = read_checkpoint(out / CHECKPOINT)
    kept = (float(arrays["time"]), int(arrays["step"]))
    try:
        data = tomllib.loads(config_text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{out / CHECKPOINT}: its config is not valid TOML: {exc}") from None
    if meta.get("plugins"):  # the plugins as first resolved (relative to the config's folder)
        data["plugins"] = meta["plugins"]
    for k, path in meta.get("mesh_files", {}).items():  # the mesh files likewise
        data["walls"][int(k)]["file"] = path
    cfg = parse_config(data)
    cfg.run.threads = meta["threads"]  # as run, even if set by `lubdem run --threads`
    system, built = build(cfg)
    memory.check(system, built)
    fluid = grid_fluid(system)
    sim = Simulation.restore(system, arrays)
    sim.diagnostics.update(meta["diagnostics"])  # (a checkpoint before state_dict had none)
    scenario = scenarios.get(cfg.scenario.kind)(sim, cfg)
    scenario.load_state_dict(meta["scenario"])
    sim.observers.append(scenario.observe)
    with _locked(out, kept):
        with _setting_up(out, kept):
            (out / f".{CHECKPOINT}.tmp").unlink(missing_ok=True)  # a killed checkpoint write's
            rf = RunFile(out / "run.h5")
            rf.truncate(meta["series_rows"], meta["frames"])
            pvd = None
            if meta["pvd"] is not None:
                pvd = PvdIndex(out / "particles.pvd")
                pvd.entries = [tuple(e) for e in meta["pvd"]]
            fluid_pvd = None
            if meta.get("fluid_pvd") is not None:
                fluid_pvd = PvdIndex(out / "fluid.pvd")
                fluid_pvd.entries = [tuple(e) for e in meta["fluid_pvd"]]
            walls_pvd = None
            if meta.get("walls_pvd") is not None:
                walls_pvd = PvdIndex(out / "walls.pvd")
                walls_pvd.entries = [tuple(e) for e in meta["walls_pvd"]]
            schedules = _schedules(cfg, 0.0)
            for every, key in zip(schedules, ("next_frame", "next_series", "next_checkpoint")):
                every.next = meta[key]
            (out / BLOWUP_CHECKPOINT).unlink(missing_ok=True)
        outputs = _Outputs(out, rf, pvd, *schedules, fluid, fluid_pvd, walls_pvd, system)
        if meta.get("walls_view") is not None:
            outputs._view = tuple(np.asarray(v, float) for v in meta["walls_view"])
        run = _Run(cfg, config_text, sim, scenario, outputs, meta["t_end"], meta["wall_time"],
                   meta.get("energy_start"), kept)
        return run.execute(progress)
