"""On-line measurement of one binary collision: restitution and contact duration.

Tracks the gap h of a pair of particles (or of particle 0 and wall 0) every step. Contact
starts and ends where h changes sign; both instants are interpolated linearly in h between the
two steps that bracket them, so the measured contact time is not quantised to the time step.
The impact velocity is the relative normal velocity at the last step before contact and the
rebound velocity the one at the first step after it (no contact force acts outside contact,
while a dashpot force jumps at h = 0 and would bias any interpolation across it).
"""

from __future__ import annotations

import numpy as np


class CollisionMonitor:
    def __init__(self, sim, pair: tuple[int, int] | None = (0, 1), wall: int | None = None):
        self.pair = pair
        self.wall = wall
        self.h_prev, self.vn_prev, self.t_prev = self._measure(sim)
        self.t_start = self.t_end = None
        self.v_in = self.v_out = None
        self.max_overlap = 0.0

    def _measure(self, sim):
        s = sim.state
        p = s.particles
        if self.wall is not None:
            w = sim.system.walls
            dist, normal = w.contacts(s.time, p.x[:1])
            dist, n = float(dist[0, self.wall]), normal[0, self.wall]
            q = p.x[0] + dist * n[: p.dim]
            wv = w.point_velocity(s.time, int(w.body[self.wall]), q)
            vn = float((p.v[0] - wv[: p.dim]) @ n[: p.dim])
            return dist - p.radius[0], vn, s.time
        i, j = self.pair
        dx = p.x[j] - p.x[i]
        d = float(np.linalg.norm(dx))
        vn = float((p.v[i] - p.v[j]) @ (dx / d))
        return d - p.radius[i] - p.radius[j], vn, s.time

    def __call__(self, sim):
        h, vn, t = self._measure(sim)
        if self.t_start is None and self.h_prev >= 0.0 > h:
            f = self.h_prev / (self.h_prev - h)
            self.t_start = self.t_prev + f * (t - self.t_prev)
            self.v_in = self.vn_prev
        elif self.t_start is not None and self.t_end is None:
            self.max_overlap = max(self.max_overlap, -h)
            if h >= 0.0 > self.h_prev:
                f = self.h_prev / (self.h_prev - h)
                self.t_end = self.t_prev + f * (t - self.t_prev)
                self.v_out = vn
        self.h_prev, self.vn_prev, self.t_prev = h, vn, t

    @property
    def done(self) -> bool:
        return self.t_end is not None

    def summary(self) -> dict:
        if self.t_start is None:
            return {"collided": False}
        out = {"collided": True, "impact_velocity": self.v_in,
               "max_overlap": self.max_overlap, "contact_start": self.t_start}
        if self.done:
            out.update(rebound_velocity=-self.v_out, restitution=-self.v_out / self.v_in,
                       contact_time=self.t_end - self.t_start)
        return out
