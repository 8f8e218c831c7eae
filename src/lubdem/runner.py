"""Run a configured simulation and write its run directory.

Layout of ``DIR``:
    run.h5          time series (/series), particle frames (/frames), the full config text,
                    lubdem version and random seed (flushed after every write)
    summary.json    the scenario's scalar results (written atomically at the end)
    particles.pvd   ParaView time index of vtk/particles_NNNNNN.vtp (position, velocity,
                    radius, force, id, ...)
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np

from lubdem import __version__, scenarios
from lubdem.analysis.energy import energy_row
from lubdem.builder import build
from lubdem.config import Config
from lubdem.io import PvdIndex, RunFile, write_particles_vtp
from lubdem.simulation import Simulation


def particle_fields(p) -> dict[str, np.ndarray]:
    return {"id": p.id, "type": p.type, "radius": p.radius, "position": p.x, "velocity": p.v,
            "angular_velocity": p.omega, "force": p.force}


def write_json_atomic(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)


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


def run_config(cfg: Config, out_dir: str | Path, *, config_text: str = "",
               progress: bool = False) -> dict:
    """Build, run and write ``cfg`` into ``out_dir``; returns the summary dict."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    system, state = build(cfg)
    sim = Simulation(system, state)
    scenario = scenarios.get(cfg.scenario.kind)(sim, cfg)
    sim.observers.append(scenario.observe)
    t_end = state.time + cfg.run.duration
    frame_every = _Every(cfg.run.output_interval or cfg.run.duration / 50, state.time)
    series_every = _Every(cfg.run.series_interval or cfg.run.output_interval
                          or cfg.run.duration / 50, state.time)
    pvd = PvdIndex(out / "particles.pvd") if cfg.run.vtk else None
    if pvd:
        (out / "vtk").mkdir(exist_ok=True)

    def write_frame(rf: RunFile):
        fields = particle_fields(state.particles)
        k = rf.write_frame(state.time, fields)
        if pvd:
            name = Path("vtk") / f"particles_{k:06d}.vtp"
            write_particles_vtp(out / name, state.particles.x,
                                {key: val for key, val in fields.items() if key != "position"})
            pvd.add(state.time, name)

    t0 = time.perf_counter()
    bar = None
    with RunFile.create(out / "run.h5", config_text=config_text, version=__version__,
                        seed=cfg.run.seed, attrs={"dt": system.dt, "dim": system.dim}) as rf:
        rf.append_series(**energy_row(sim))
        write_frame(rf)
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=cfg.run.duration, unit="s", mininterval=0.5, smoothing=0.1,
                       bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s simulated "
                                  "[{elapsed}<{remaining}]")
        shown = state.time
        try:
            while state.time < t_end - 0.5 * system.dt:
                sim.step()
                if series_every(state.time):
                    rf.append_series(**energy_row(sim))
                if frame_every(state.time):
                    write_frame(rf)
                if bar is not None and state.step % 200 == 0:
                    bar.update(state.time - shown)
                    shown = state.time
                if getattr(scenario, "done", False):
                    rf.append_series(**energy_row(sim))
                    write_frame(rf)
                    break
        finally:
            if bar is not None:
                bar.close()
        wall = time.perf_counter() - t0
        summary = {
            "scenario": cfg.scenario.kind,
            "lubdem_version": __version__,
            "seed": cfg.run.seed,
            "dim": system.dim,
            "dt": system.dt,
            "flight_dt": system.flight_dt or system.dt,
            "steps": state.step,
            "simulated_time": state.time,
            "wall_time": wall,
            "neighbor_builds": state.pairs.builds,
            **scenario.summary(),
        }
        rf.write_summary(summary)
    write_json_atomic(out / "summary.json", summary)
    return summary
