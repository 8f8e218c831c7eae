"""Materials and per-pair-type contact tables, computed once at set-up.

Every particle and every wall has a material index (its ``type``). For each unordered pair of
materials the contact model and its parameter row are fixed at set-up into dense tables that
the kernels index by ``(type_i, type_j)``; nothing is mixed or derived inside the time loop
except what depends on the pair's own radii and masses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lubdem.contact import registry
from lubdem.contact.dispatch import PARAM_SLOTS


@dataclass(frozen=True)
class Material:
    name: str
    density: float  # [kg/m^3]; unused for walls
    lubrication_shell: float = 0.0  # thickness s of the surface's lubrication shell [m]


@dataclass(frozen=True)
class Fluid:
    """The fluid the particles are immersed in: the one source of its properties."""

    viscosity: float  # dynamic viscosity mu [Pa s]
    density: float  # [kg/m^3]


@dataclass
class ContactSpec:
    """A contact model by name with its keyword parameters (validated by the config layer)."""

    model: str
    params: dict


@dataclass
class ContactTables:
    """Dense per-pair-type tables passed to the kernels."""

    model: np.ndarray  # (nt, nt) int32 model id
    params: np.ndarray  # (nt, nt, PARAM_SLOTS) float64 parameter rows
    gap_range: np.ndarray  # (nt, nt) float64: the law acts for gap h < gap_range [m]
    names: list[list[str]]  # model name per pair type, for reports

    @property
    def flat_params(self) -> np.ndarray:
        """Parameter rows as (nt * nt, PARAM_SLOTS), row ti * nt + tj (what the kernels read)."""
        return self.params.reshape(-1, self.params.shape[-1])

    @property
    def max_gap_range(self) -> float:
        return float(self.gap_range.max()) if self.gap_range.size else 0.0


def build_tables(materials: list[Material], default: ContactSpec,
                 overrides: dict[tuple[str, str], ContactSpec] | None = None,
                 fluid: Fluid | None = None) -> ContactTables:
    """Tables for all material pairs: ``default`` unless a pair has an override. Each row
    may use the fluid's properties and the pair's shell gap s_i + s_j."""
    index = {m.name: i for i, m in enumerate(materials)}
    nt = len(materials)
    specs = [[default] * nt for _ in range(nt)]
    for (a, b), spec in (overrides or {}).items():
        for name in (a, b):
            if name not in index:
                raise ValueError(f"contact pair names unknown material '{name}'")
        specs[index[a]][index[b]] = spec
        specs[index[b]][index[a]] = spec
    rows = [[None] * nt for _ in range(nt)]
    for i in range(nt):
        for j in range(nt):
            model = registry.get(specs[i][j].model)
            context = registry.PairContext(
                viscosity=fluid.viscosity if fluid else None,
                fluid_density=fluid.density if fluid else None,
                shell_gap=materials[i].lubrication_shell + materials[j].lubrication_shell)
            rows[i][j] = (model, model.build_row(context=context, **specs[i][j].params))
    for row in rows:
        for model, r in row:
            if r.size > PARAM_SLOTS:
                raise ValueError(f"model '{model.name}' has {r.size} parameters; the kernels "
                                 f"take at most PARAM_SLOTS = {PARAM_SLOTS}")
    tables = ContactTables(
        model=np.zeros((nt, nt), np.int32),
        params=np.zeros((nt, nt, PARAM_SLOTS)),
        gap_range=np.zeros((nt, nt)),
        names=[[rows[i][j][0].name for j in range(nt)] for i in range(nt)],
    )
    for i in range(nt):
        for j in range(nt):
            model, row = rows[i][j]
            tables.model[i, j] = model.model_id
            tables.params[i, j, : row.size] = row
            tables.gap_range[i, j] = model.interaction_range(row)
    return tables


def collision_time(tables: ContactTables, ti: int, tj: int, m_eff: float) -> float:
    model = registry.get(tables.names[ti][tj])
    return model.collision_time(tables.params[ti, tj], m_eff)
