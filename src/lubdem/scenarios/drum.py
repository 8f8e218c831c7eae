"""A rotating drum: its bed's dynamic angle of repose, and whether it is steady.

The drum is the config's wall named ``drum``, a cylinder turning about its own axis. Every
``sample_interval`` from ``measure_from`` on, the grains' centre of mass is taken in the plane
across the axis, relative to the axis: for a bed whose free surface is a plane, that offset is
perpendicular to the surface (the centroid of a circular segment lies on the radius normal to
its chord), so the surface's angle to the horizontal is the angle between the offset and
gravity. ``dynamic_repose_angle`` [deg] is the samples' mean, ``repose_angle_std`` their
spread, and the means over the first and second halves of the samples show whether it drifts.
Beside them: ``froude_number`` omega^2 R / g (the rolling regime lies near 1e-4..1e-2) and
``revolutions`` turned while measuring.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from lubdem.scenarios.base import Checkpointed, Sampling, accumulate
from lubdem.scenarios.registry import Scenario
from lubdem.schema import PosFloat, Strict


class RotatingDrumConfig(Strict):
    """The drum is the [[walls]] cylinder named ``drum``, turning about its own axis
    (``angular_velocity``); fill it from [[particles]]."""

    kind: Literal["rotating_drum"]
    drum: str
    """The turning cylinder's name."""
    measure_from: Annotated[float, Field(ge=0)]
    """When the samples start [s], once the bed's motion is steady."""
    sample_interval: PosFloat = 0.01
    """Time between samples of the angle [s]."""


def check(cfg) -> None:
    """The drum is a turning cylinder; the samples start before the run ends."""
    sc = cfg.scenario
    drum = next((w for w in cfg.walls if w.name == sc.drum), None)
    if drum is None or drum.kind != "cylinder" or drum.angular_velocity is None:
        raise ValueError(f"scenario.drum: no cylinder named '{sc.drum}' with an "
                         "angular_velocity [rad/s]")
    if sc.measure_from >= cfg.run.duration:
        raise ValueError(f"scenario.measure_from = {sc.measure_from} s must come "
                         f"before the run's end (run.duration = {cfg.run.duration} s)")


def surface_angle(mass, x, point, down, side) -> float:
    """The angle [deg] to the horizontal of the free surface of the grains of ``mass`` [kg]
    at ``x`` (n, dim) [m] in a drum whose axis passes through ``point`` [m] (module doc):
    from the centre of mass' offset across the axis, along ``down`` (gravity's unit
    direction across the axis) and ``side`` (the horizontal across it); positive where the
    surface rises towards ``side``."""
    com = np.zeros(3)
    com[: x.shape[1]] = (mass @ x) / mass.sum()
    offset = com - np.asarray(point, float)
    return math.degrees(math.atan2(offset @ side, offset @ down))


class RotatingDrumScenario(Sampling, Checkpointed):
    CHECKPOINT = ("next_sample", "sums", "first_sums", "second_sums", "half_time")

    def __init__(self, sim, cfg):
        sc = cfg.scenario
        drum = next(w for w in cfg.walls if w.name == sc.drum)
        self.sim = sim
        self.axis = np.asarray(drum.axis, float) / np.linalg.norm(drum.axis)
        self.point = np.asarray(drum.point, float)
        self.omega = float(np.asarray(drum.angular_velocity, float) @ self.axis)
        self.radius = drum.radius
        g = np.asarray(sim.system.gravity, float)
        g = g - (g @ self.axis) * self.axis  # gravity across the axis
        self.g = float(np.linalg.norm(g))
        if self.g == 0.0:
            raise ValueError("scenario 'rotating_drum' needs gravity across the drum's axis")
        self.down = g / self.g
        # The horizontal across the axis, pointing where the turning wall lifts the bed.
        self.side = np.cross(self.axis, self.down) * math.copysign(1.0, self.omega)
        self.measure_from = sc.measure_from
        self.sample_interval = sc.sample_interval
        self.next_sample = max(sim.state.time, sc.measure_from)
        self.half_time = sc.measure_from + 0.5 * (sim.state.time + cfg.run.duration
                                                  - sc.measure_from)
        self.sums = self.first_sums = self.second_sums = (0, 0.0, 0.0)

    def angle(self) -> float:
        p = self.sim.state.particles
        return surface_angle(p.mass, p.x, self.point, self.down, self.side)

    def observe(self, sim) -> None:
        t = sim.state.time
        if not self.sample_due(t):
            return
        a = self.angle()
        sample = (1, a, a * a)
        self.sums = accumulate(self.sums, sample)
        if t < self.half_time:
            self.first_sums = accumulate(self.first_sums, sample)
        else:
            self.second_sums = accumulate(self.second_sums, sample)

    def series_row(self, sim) -> dict:
        return {"repose_angle": self.angle()}

    def summary(self) -> dict:
        n, s, ss = self.sums
        mean = s / n if n else None
        std = math.sqrt(max(ss / n - mean * mean, 0.0)) if n else None
        duration = self.sim.state.time - self.measure_from
        return {
            "dynamic_repose_angle": mean,
            "repose_angle_std": std,
            "repose_angle_first_half": _mean(self.first_sums),
            "repose_angle_second_half": _mean(self.second_sums),
            "repose_samples": int(n),
            "froude_number": self.omega ** 2 * self.radius / self.g,
            "revolutions": abs(self.omega) * max(duration, 0.0) / (2 * math.pi),
            "n_particles": int(self.sim.state.particles.n),
        }


def _mean(sums):
    return sums[1] / sums[0] if sums[0] else None


SCENARIO = Scenario(
    kind="rotating_drum", config=RotatingDrumConfig, measure=RotatingDrumScenario,
    check=check, example="rotating_drum.toml",
    doc="A bed in a turning drum. The surface's angle to the horizontal is taken from the "
        "bed's centre of mass across the axis, which for a plane free surface lies on the "
        "drum's radius normal to it ([theory](theory.md#silos-and-drums)). Reports "
        "`dynamic_repose_angle` [deg] (the mean of the samples from `measure_from` on; "
        "positive where the surface rises on the side the wall lifts), `repose_angle_std`, "
        "`repose_angle_first_half` and `repose_angle_second_half` (a steady bed gives the "
        "same), `repose_samples`, `froude_number` (omega^2 R / g), `revolutions` (turned "
        "while measuring) and `n_particles`; `run.h5 /series` gains `repose_angle` [deg].")
