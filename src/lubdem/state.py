"""Particle state: plain NumPy arrays, one row per particle.

Vectors are stored as ``(n, dim)`` arrays with ``dim`` 2 or 3. Angular quantities are always
``(n, 3)``: in 2D only the z component is ever non-zero, because in-plane contact forces and
lever arms give torques about z only.

Particles carry a stable integer ``id``. Anything keyed to particles across steps (pair
history, output, clumps) must use ids, not row indices: rows move when particles are removed
or re-sorted.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numba import njit

#: Moment of inertia factor of a solid sphere, I = (2/5) m r^2.
SPHERE_INERTIA_FACTOR = 0.4


@dataclass
class ParticleState:
    """Spheres in 2D or 3D. SI units: m, kg, kg m^2, m/s, rad/s, N, N m."""

    dim: int
    id: np.ndarray  # (n,) int64, stable identity
    type: np.ndarray  # (n,) int32, material index
    radius: np.ndarray  # (n,) true radius [m]
    mass: np.ndarray  # (n,) [kg]
    inertia: np.ndarray  # (n,) [kg m^2]
    x: np.ndarray  # (n, dim) position [m]
    v: np.ndarray  # (n, dim) velocity [m/s]
    omega: np.ndarray  # (n, 3) angular velocity [rad/s]
    force: np.ndarray  # (n, dim) total force of the last evaluation [N]
    torque: np.ndarray  # (n, 3) total torque of the last evaluation [N m]

    @classmethod
    def create(
        cls,
        x: np.ndarray,
        radius: np.ndarray,
        density: np.ndarray,
        *,
        v: np.ndarray | None = None,
        omega: np.ndarray | None = None,
        type: np.ndarray | None = None,
        id: np.ndarray | None = None,
    ) -> "ParticleState":
        """Build a state from positions, radii [m] and densities [kg/m^3] (scalars broadcast)."""
        x = np.array(x, dtype=np.float64, ndmin=2)
        n, dim = x.shape
        if dim not in (2, 3):
            raise ValueError(f"positions must have 2 or 3 columns, got {dim}")
        radius = np.broadcast_to(np.asarray(radius, dtype=np.float64), (n,)).copy()
        density = np.broadcast_to(np.asarray(density, dtype=np.float64), (n,))
        if np.any(radius <= 0):
            raise ValueError("particle radius must be > 0")
        mass = 4.0 / 3.0 * np.pi * density * radius**3
        return cls(
            dim=dim,
            id=np.arange(n, dtype=np.int64) if id is None else np.asarray(id, np.int64).copy(),
            type=np.zeros(n, np.int32) if type is None else np.broadcast_to(
                np.asarray(type, np.int32), (n,)).copy(),
            radius=radius,
            mass=mass,
            inertia=SPHERE_INERTIA_FACTOR * mass * radius**2,
            x=x.copy(),
            v=np.zeros((n, dim)) if v is None else np.array(v, np.float64).reshape(n, dim),
            omega=np.zeros((n, 3)) if omega is None else np.array(omega, np.float64).reshape(n, 3),
            force=np.zeros((n, dim)),
            torque=np.zeros((n, 3)),
        )

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def _per_particle_fields(self):
        return [f.name for f in fields(self) if f.name != "dim"]

    def take(self, rows: np.ndarray) -> "ParticleState":
        """A new state holding ``rows`` (an index array or boolean mask), in that order."""
        return ParticleState(
            dim=self.dim, **{k: getattr(self, k)[rows].copy() for k in self._per_particle_fields()}
        )

    def permute(self, order: np.ndarray) -> None:
        """Reorder rows in place (arrays keep their identity, so references stay valid)."""
        for k in self._per_particle_fields():
            arr = getattr(self, k)
            arr[...] = arr[order]

    def concatenate(self, other: "ParticleState") -> "ParticleState":
        if other.dim != self.dim:
            raise ValueError("cannot join states of different dimension")
        return ParticleState(
            dim=self.dim,
            **{
                k: np.concatenate([getattr(self, k), getattr(other, k)])
                for k in self._per_particle_fields()
            },
        )

    def kinetic_energy(self) -> tuple[float, float]:
        """(translational, rotational) kinetic energy [J]."""
        return kinetic_energies(self.mass, self.inertia, self.v, self.omega)

    def momentum(self) -> np.ndarray:
        return np.sum(self.mass[:, None] * self.v, axis=0)

    def to_dict(self) -> dict[str, np.ndarray]:
        d = {k: getattr(self, k) for k in self._per_particle_fields()}
        d["dim"] = np.array(self.dim)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "ParticleState":
        return cls(dim=int(d["dim"]), **{k: np.asarray(d[k]).copy() for k in d if k != "dim"})


@njit(cache=True)
def kinetic_energies(mass, inertia, v, omega):
    """(translational, rotational) kinetic energy [J] of particles with mass [kg], inertia
    [kg m^2], v (n, dim) [m/s] and omega (n, 3) [rad/s]; one pass, no temporaries (scenarios
    call it every step)."""
    et = 0.0
    er = 0.0
    for i in range(v.shape[0]):
        s = 0.0
        for a in range(v.shape[1]):
            s += v[i, a] * v[i, a]
        et += mass[i] * s
        w = omega[i, 0] * omega[i, 0] + omega[i, 1] * omega[i, 1] + omega[i, 2] * omega[i, 2]
        er += inertia[i] * w
    return 0.5 * et, 0.5 * er
