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

import numpy as np

from lubdem.scenarios.base import Checkpointed, accumulate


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


class RotatingDrumScenario(Checkpointed):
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
        if t < self.next_sample * (1.0 - 1e-12):
            return
        self.next_sample = t + self.sample_interval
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
