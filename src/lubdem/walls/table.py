"""The run's walls: elements (``geometry``) grouped into named bodies that move (``motion``).

Planes, boxes, rectangles, discs, cylinders, cones and triangle meshes (``mesh``).

A body is what a config's ``[[walls]]`` table makes (a box makes one plane body per face): a
name, a material, its elements and its prescribed motion, and what the run reports of it (the
force and torque the particles exert on it). ``Walls.at(t)`` gives the elements where they are
at time t. In 2D the particles live in the x-y plane; element rows keep three components with
z = 0 so one kernel serves both dimensions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from lubdem.walls import geometry as geo
from lubdem.walls.motion import (place_elements, rotation, series_integral,
                                 series_value)

#: |omega x d| below this fraction of |omega| |d|: the rotation leaves a surface of revolution
#: (or a plane, about its normal) in place.
PARALLEL_TOLERANCE = 1e-12


class WallsAt(NamedTuple):
    """The walls at one time, as the kernels take them."""

    kind: np.ndarray  # (ne,) int32 element kinds (``geometry.REMOVED`` once removed)
    geom: np.ndarray  # (ne, NG) element rows
    topo: np.ndarray  # (ne, TOPO) int32 meshes' topology (-1 for other elements)
    vstart: np.ndarray  # (nv + 1,) int64 meshes' vertices: their triangles' rows in vtris
    vtris: np.ndarray  # int32
    velocity: np.ndarray  # (nb, 3) bodies' velocities [m/s]
    omega: np.ndarray  # (nb, 3) bodies' angular velocities [rad/s]
    center: np.ndarray  # (nb, 3) bodies' rotation centres now [m]


def _vec3(v, what: str, name: str) -> np.ndarray:
    out = np.zeros(3)
    v = np.asarray(v, float).ravel()
    if v.size > 3 or not np.all(np.isfinite(v)):
        raise ValueError(f"wall '{name}': {what} must be 2 or 3 finite numbers")
    out[: v.size] = v
    return out


def _unit(v, what: str, name: str) -> np.ndarray:
    out = _vec3(v, what, name)
    norm = np.linalg.norm(out)
    if norm == 0:
        raise ValueError(f"wall '{name}': {what} must be non-zero")
    return out / norm


def _parallel(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.linalg.norm(np.cross(a, b)) <= PARALLEL_TOLERANCE * np.linalg.norm(a)
                * np.linalg.norm(b))


def _on_line(c: np.ndarray, p: np.ndarray, axis: np.ndarray, scale: float) -> bool:
    d = c - p
    return bool(np.linalg.norm(d - (d @ axis) * axis) <= PARALLEL_TOLERANCE * max(scale, 1.0))


@dataclass
class Walls:
    kind: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    ref: np.ndarray = field(default_factory=lambda: np.zeros((0, geo.NG)))  # rows at t = 0
    body: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))  # element -> body
    type: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))  # material index
    # Meshes' topology (``walls.mesh``; -1 rows for other elements) and vertices' triangles:
    topo: np.ndarray = field(default_factory=lambda: np.zeros((0, geo.TOPO), np.int32))
    vertex_start: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))
    vertex_triangles: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    # Per body:
    names: list[str] = field(default_factory=list)
    # (for a body with a motion series, its fastest rows: ``at`` gives the values at a time)
    velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # [m/s]
    omega: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # [rad/s]
    center: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # at t = 0 [m]
    remove_at: np.ndarray = field(default_factory=lambda: np.zeros(0))  # [s] (inf: never)
    # Time series of motion (``walls.motion``): body b's are the rows
    # series_start[b]:series_start[b + 1] of the times [s], velocities [m/s] and angular
    # velocities [rad/s] (none: its constant velocity and omega).
    series_start: np.ndarray = field(default_factory=lambda: np.zeros(1, np.int64))
    series_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    series_velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    series_omega: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    #: How far [m] from its centre the body's geometry reaches, for the bound on how far a
    #: rotation moves it (0 where the rotation leaves it in place).
    reach: np.ndarray = field(default_factory=lambda: np.zeros(0))
    _static: WallsAt | None = field(default=None, repr=False)
    #: The element rows where moving bodies are now (``at`` updates them in place).
    _placed: np.ndarray | None = field(default=None, repr=False)
    #: (moving (nb,), static, speed bound [m/s], the bodies with a motion series), derived
    #: once: the step asks each time
    _motion_summary: tuple | None = field(default=None, repr=False)

    @property
    def count(self) -> int:
        """Number of elements."""
        return int(self.kind.shape[0])

    @property
    def bodies(self) -> int:
        return len(self.names)

    # -- building ------------------------------------------------------------------------
    def _add_body(self, name: str, kinds, rows, *, type: int, velocity, angular_velocity,
                  center, remove_at, reach: float, motion=None, topo=None) -> None:
        if name in self.names:
            raise ValueError(f"two walls are named '{name}': give each a name of its own")
        b = self.bodies
        rows = np.atleast_2d(np.asarray(rows, float))
        if topo is None:
            topo = np.full((rows.shape[0], geo.TOPO), -1, np.int32)
        self.topo = np.vstack([self.topo, topo]).astype(np.int32)
        self.kind = np.append(self.kind, np.asarray(kinds, np.int32)).astype(np.int32)
        self.ref = np.vstack([self.ref, rows])
        self.body = np.append(self.body, np.full(rows.shape[0], b, np.int32)).astype(np.int32)
        self.type = np.append(self.type, np.full(rows.shape[0], type, np.int32)).astype(np.int32)
        self.names.append(name)
        self.velocity = np.vstack([self.velocity, velocity])
        self.omega = np.vstack([self.omega, angular_velocity])
        self.center = np.vstack([self.center, center])
        self.remove_at = np.append(self.remove_at, remove_at)
        self.reach = np.append(self.reach, reach)
        if motion is not None:  # (its rows go last: this body is the last one)
            self.series_times = np.append(self.series_times, motion.times)
            self.series_velocity = np.vstack([self.series_velocity, motion.velocity])
            self.series_omega = np.vstack([self.series_omega, motion.omega])
        self.series_start = np.append(self.series_start,
                                      self.series_times.shape[0]).astype(np.int64)
        self._static = self._motion_summary = self._placed = None

    def _motion(self, name, velocity, angular_velocity, motion, center, point, remove_at):
        """(v, w, centre, removal time) of a new body. With a time series ``motion``
        (``motion.MotionSeries``) v and w are its fastest rows: they bound its surface's
        speed and decide, as a constant motion would, whether the rotation is allowed and
        leaves the body in place (a series keeps one axis)."""
        if motion is not None:
            if velocity is not None or angular_velocity is not None:
                raise ValueError(f"wall '{name}': give velocity and angular_velocity either "
                                 "as constants or in its motion series, not both")
            velocity, angular_velocity = (rows[np.argmax(np.linalg.norm(rows, axis=1))]
                                          for rows in (motion.velocity, motion.omega))
        v = _vec3(velocity if velocity is not None else (0, 0, 0), "velocity", name)
        w = _vec3(angular_velocity if angular_velocity is not None else (0, 0, 0),
                  "angular_velocity", name)
        c = _vec3(center, "center", name) if center is not None else np.asarray(point, float)
        t_off = math.inf if remove_at is None else float(remove_at)
        if not t_off > 0:
            raise ValueError(f"wall '{name}': remove_at must be > 0 s")
        return v, w, c, t_off

    def add_plane(self, point, normal, *, velocity=None, angular_velocity=None, center=None,
                  remove_at=None, motion=None, type: int = 0, name: str = "") -> None:
        """An infinite plane through ``point`` [m], ``normal`` into the particles' side. It
        may rotate only about its normal (it then stays in place and moves what touches it)."""
        name = name or f"wall{self.bodies}"
        p, n = _vec3(point, "point", name), _unit(normal, "normal", name)
        v, w, c, t_off = self._motion(name, velocity, angular_velocity, motion, center, p,
                                      remove_at)
        if np.any(w) and not _parallel(w, n):
            raise ValueError(f"wall '{name}': an infinite plane can rotate only about its "
                             f"normal")
        row = np.zeros(geo.NG)
        row[geo.P0:geo.P0 + 3], row[geo.D0:geo.D0 + 3] = p, n
        self._add_body(name, [geo.PLANE], row, type=type, velocity=v, angular_velocity=w,
                       center=c, remove_at=t_off, motion=motion, reach=0.0)

    def add_box(self, lo, hi, *, dim: int, type: int = 0, name: str = "box",
                skip_axes: tuple[bool, ...] = (), velocity=None, motion=None,
                remove_at=None) -> None:
        """Inward-facing planes on the 2*dim faces of [lo, hi]; axes in ``skip_axes`` get none
        (used for periodic axes). The faces move together (``velocity`` or a ``motion``
        series, translation only: a box of infinite planes cannot turn) and are taken out
        together (``remove_at``)."""
        if motion is not None and np.any(motion.omega):
            raise ValueError(f"wall '{name}': a box can only translate (no angular_velocity)")
        for a in range(dim):
            if a < len(skip_axes) and skip_axes[a]:
                continue
            e = np.zeros(3)
            e[a] = 1.0
            for point, normal, side in ((lo, e, "lo"), (hi, -e, "hi")):
                self.add_plane(point[:dim], normal, type=type, name=f"{name}_{side}{'xyz'[a]}",
                               velocity=velocity, motion=motion, remove_at=remove_at)

    def add_rectangle(self, point, normal, extents, *, axis=None, velocity=None,
                      angular_velocity=None, center=None, remove_at=None, motion=None,
                      type: int = 0, name: str = "") -> None:
        """A two-sided rectangle centred on ``point`` [m] with full ``extents`` [m] along
        ``axis`` (in its plane; default the direction of x, or y, projected on it) and along
        normal x axis."""
        name = name or f"wall{self.bodies}"
        p, n = _vec3(point, "point", name), _unit(normal, "normal", name)
        ext = np.asarray(extents, float).ravel()
        if ext.size != 2 or not np.all(ext > 0) or not np.all(np.isfinite(ext)):
            raise ValueError(f"wall '{name}': extents must be two lengths > 0 [m]")
        if axis is None:
            axis = (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0.0, 1.0, 0.0)
        u = _vec3(axis, "axis", name)
        u = u - (u @ n) * n
        if np.linalg.norm(u) < 1e-9:
            raise ValueError(f"wall '{name}': axis must not be along the normal")
        u /= np.linalg.norm(u)
        v, w, c, t_off = self._motion(name, velocity, angular_velocity, motion, center, p,
                                      remove_at)
        half = 0.5 * ext
        corners = [p + su * half[0] * u + sv * half[1] * np.cross(n, u)
                   for su in (-1, 1) for sv in (-1, 1)]
        reach = 0.0 if not np.any(w) else max(np.linalg.norm(q - c) for q in corners)
        row = np.zeros(geo.NG)
        row[geo.P0:geo.P0 + 3], row[geo.D0:geo.D0 + 3], row[geo.D1:geo.D1 + 3] = p, n, u
        row[geo.S0], row[geo.S0 + 1] = half
        self._add_body(name, [geo.RECTANGLE], row, type=type, velocity=v, angular_velocity=w,
                       center=c, remove_at=t_off, motion=motion, reach=reach)

    def add_disc(self, point, normal, radius, *, inner_radius: float = 0.0, velocity=None,
                 angular_velocity=None, center=None, remove_at=None, motion=None,
                 type: int = 0, name: str = "") -> None:
        """A two-sided disc of ``radius`` [m] centred on ``point`` [m]; with an
        ``inner_radius`` [m], an annulus (a plate with a round hole: a silo's floor)."""
        name = name or f"wall{self.bodies}"
        p, n = _vec3(point, "point", name), _unit(normal, "normal", name)
        if not (radius > 0 and math.isfinite(radius)):
            raise ValueError(f"wall '{name}': radius must be > 0 [m]")
        if not 0.0 <= inner_radius < radius:
            raise ValueError(f"wall '{name}': inner_radius must be >= 0 and below radius [m]")
        v, w, c, t_off = self._motion(name, velocity, angular_velocity, motion, center, p,
                                      remove_at)
        spins_in_place = _parallel(w, n) and _on_line(c, p, n, radius)
        reach = 0.0 if not np.any(w) or spins_in_place else np.linalg.norm(p - c) + radius
        row = np.zeros(geo.NG)
        row[geo.P0:geo.P0 + 3], row[geo.D0:geo.D0 + 3] = p, n
        row[geo.D1:geo.D1 + 3] = np.cross(n, (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0, 1, 0))
        row[geo.D1:geo.D1 + 3] /= np.linalg.norm(row[geo.D1:geo.D1 + 3])
        row[geo.S0], row[geo.S0 + 1] = radius, inner_radius
        self._add_body(name, [geo.DISC], row, type=type, velocity=v, angular_velocity=w,
                       center=c, remove_at=t_off, motion=motion, reach=reach)

    def add_revolution(self, point, axis, radius, *, end_radius=None, length=None,
                       inside: bool = True, velocity=None, angular_velocity=None, center=None,
                       remove_at=None, motion=None, type: int = 0, name: str = "") -> None:
        """A cylinder (``end_radius`` None or equal to ``radius``) or a cone: the surface from
        ``point`` [m] along ``axis`` over ``length`` [m] (None: an infinite cylinder), of
        radius ``radius`` [m] at ``point`` and ``end_radius`` at the other end; the
        particles inside it (``inside``) or outside."""
        name = name or f"wall{self.bodies}"
        p, ax = _vec3(point, "point", name), _unit(axis, "axis", name)
        r1 = radius if end_radius is None else end_radius
        if not (radius >= 0 and r1 >= 0 and max(radius, r1) > 0
                and math.isfinite(radius) and math.isfinite(r1)):
            raise ValueError(f"wall '{name}': radii must be >= 0 [m], one of them > 0")
        if length is None:
            if r1 != radius:
                raise ValueError(f"wall '{name}': a cone needs a length [m]")
            da, dr, t_lo, t_hi = 1.0, 0.0, -math.inf, math.inf
        else:
            if not (length > 0 and math.isfinite(length)):
                raise ValueError(f"wall '{name}': length must be > 0 [m]")
            span = math.hypot(length, r1 - radius)
            da, dr, t_lo, t_hi = length / span, (r1 - radius) / span, 0.0, span
        v, w, c, t_off = self._motion(name, velocity, angular_velocity, motion, center, p,
                                      remove_at)
        spins_in_place = _parallel(w, ax) and _on_line(c, p, ax, max(radius, r1))
        if np.any(w) and not spins_in_place:
            if length is None:
                raise ValueError(f"wall '{name}': an infinite cylinder can rotate only about "
                                 f"its own axis")
            ends = (np.linalg.norm(p - c), np.linalg.norm(p + length * ax - c))
            reach = max(ends) + max(radius, r1)
        else:
            reach = 0.0
        row = np.zeros(geo.NG)
        row[geo.P0:geo.P0 + 3], row[geo.D0:geo.D0 + 3] = p, ax
        row[geo.S0:geo.S0 + geo.NSCALARS] = (0.0, radius, da, dr, t_lo, t_hi,
                                             1.0 if inside else -1.0)
        self._add_body(name, [geo.REVOLUTION], row, type=type, velocity=v, angular_velocity=w,
                       center=c, remove_at=t_off, motion=motion, reach=reach)

    def add_mesh(self, mesh, *, velocity=None, angular_velocity=None, center=None,
                 remove_at=None, motion=None, type: int = 0, name: str = "") -> None:
        """A triangle mesh (``walls.mesh.Mesh``: vertices [m] and faces), two-sided, one
        contact per touching region (``geometry.mesh_contact``)."""
        from lubdem.walls import mesh as meshes

        name = name or f"wall{self.bodies}"
        meshes.check(mesh, name)
        rows, topo, vstart, vtris = meshes.elements(mesh)
        first = self.count
        v, w, c, t_off = self._motion(name, velocity, angular_velocity, motion, center,
                                      mesh.vertices.mean(axis=0), remove_at)
        reach = 0.0 if not np.any(w) else float(np.linalg.norm(mesh.vertices - c, axis=1).max())
        topo = topo.copy()
        nb = topo[:, geo.T_NEIGHBOUR:geo.T_NEIGHBOUR + 3]
        nb[nb >= 0] += first
        topo[:, geo.T_VERTEX:geo.T_VERTEX + 3] += self.vertex_start.shape[0] - 1
        self.vertex_start = np.concatenate([self.vertex_start,
                                            self.vertex_start[-1] + vstart[1:]]).astype(np.int64)
        self.vertex_triangles = np.concatenate([self.vertex_triangles,
                                                vtris + first]).astype(np.int32)
        self._add_body(name, np.full(rows.shape[0], geo.TRIANGLE), rows, type=type,
                       velocity=v, angular_velocity=w, center=c, remove_at=t_off, motion=motion,
                       reach=reach, topo=topo)

    # -- as arrays (run.h5 keeps them, for drawing) --------------------------------------
    ARRAYS = ("kind", "ref", "body", "type", "topo", "vertex_start", "vertex_triangles",
              "velocity", "omega", "center", "remove_at", "reach", "series_start",
              "series_times", "series_velocity", "series_omega")

    def to_arrays(self) -> dict[str, np.ndarray]:
        d = {k: getattr(self, k) for k in self.ARRAYS}
        d["names"] = np.array(self.names, dtype=object)
        return d

    @classmethod
    def from_arrays(cls, d) -> "Walls":
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in np.asarray(d["names"])]
        arrays = {k: np.asarray(d[k]) for k in cls.ARRAYS if k in d}
        # (files written before time series of motion have none: constant motion)
        arrays.setdefault("series_start", np.zeros(len(names) + 1, np.int64))
        return cls(**arrays, names=names)

    # -- at a time -----------------------------------------------------------------------
    def _summary(self) -> tuple:
        if self._motion_summary is None:
            moving = np.any(self.velocity != 0, axis=1) | np.any(self.omega != 0, axis=1)
            speed = np.linalg.norm(self.velocity, axis=1) + np.linalg.norm(self.omega,
                                                                           axis=1) * self.reach
            static = not moving.any() and not np.isfinite(self.remove_at).any()
            series = np.flatnonzero(np.diff(self.series_start))  # bodies with a series
            self._motion_summary = (moving, static, float(speed.max(initial=0.0)), series)
        return self._motion_summary

    @property
    def moving(self) -> np.ndarray:
        """(nb,) whether each body moves (translates or rotates)."""
        return self._summary()[0]

    def at(self, t: float) -> WallsAt:
        """The elements and bodies at time t [s]. (Motion and removal are read once, at the
        first call: set them before. With moving walls the rows are one array updated in
        place by each call: use them before asking for another time.)"""
        moving, static, _, series = self._summary()
        if static:
            if self._static is None:
                self._static = WallsAt(self.kind, self.ref, self.topo, self.vertex_start,
                                       self.vertex_triangles, self.velocity, self.omega,
                                       self.center)
            return self._static
        kind = self.kind
        if np.isfinite(self.remove_at).any():
            gone = self.remove_at[self.body] <= t
            if gone.any():
                kind = np.where(gone, geo.REMOVED, kind).astype(np.int32)
        geom = self.ref
        center = self.center
        velocity, omega = self.velocity, self.omega
        if moving.any():
            center = self.center + self.velocity * t
            rot = np.stack([rotation(w, t) for w in self.omega])
            if series.size:
                velocity, omega = velocity.copy(), omega.copy()
            for b in series:
                rows = slice(self.series_start[b], self.series_start[b + 1])
                times = self.series_times[rows]
                v, w = self.series_velocity[rows], self.series_omega[rows]
                velocity[b], omega[b] = series_value(times, v, t), series_value(times, w, t)
                center[b] = self.center[b] + series_integral(times, v, t)
                rot[b] = rotation(series_integral(times, w, t), 1.0)
            if self._placed is None:  # the rows of bodies at rest are copied once
                self._placed = self.ref.copy()
            geom = self._placed
            place_elements(self.ref, self.body, moving, rot, self.center, center, geom)
        return WallsAt(kind, geom, self.topo, self.vertex_start, self.vertex_triangles,
                       velocity, omega, center)

    def contacts(self, t: float, x: np.ndarray):
        """(dist (n, ne) [m], normal (n, ne, 3)) of the centres x (n, dim) with every element
        at time t (``geometry.wall_contact``), for analysis outside the step."""
        at = self.at(t)
        return geo.all_contacts(np.ascontiguousarray(x, float), at.kind, at.geom, at.topo,
                                at.vstart, at.vtris, False)

    def listing_distances(self, t: float, x: np.ndarray) -> np.ndarray:
        """(n, ne) the distances [m] by which the elements are listed for the centres x
        (``geometry.listing_distance``)."""
        at = self.at(t)
        return geo.all_contacts(np.ascontiguousarray(x, float), at.kind, at.geom, at.topo,
                                at.vstart, at.vtris, True)[0]

    def point_velocity(self, t: float, body: int, q) -> np.ndarray:
        """(3,) velocity [m/s] of body ``body``'s surface at the point q [m] at time t."""
        at = self.at(t)
        q3 = np.zeros(3)
        q3[: len(q)] = q
        return np.array(geo.wall_point_velocity(body, at.velocity, at.omega, at.center, *q3))

    def shift(self, t0: float, t1: float) -> float:
        """Bound [m] on how far any wall's surface has moved between t0 and t1 [s]."""
        return self._summary()[2] * abs(t1 - t0)

    def max_speed(self) -> float:
        """The largest speed [m/s] at which any wall's surface moves."""
        return self.shift(0.0, 1.0)
