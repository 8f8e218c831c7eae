"""Registry of contact models: name -> how to build its parameter row and its time scales.

A model entry couples the jitted pair law (selected in ``dispatch.py`` by ``model_id``) with the
Python side computed once at set-up: the parameter row from validated config values, the extra
interaction range beyond touching (a lubrication shell; 0 for dry contact) and the collision
time used for the automatic time step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from lubdem.contact import dispatch, kelvin_voigt, lubrication


@dataclass(frozen=True)
class ContactModel:
    name: str
    model_id: int
    build_row: Callable[..., np.ndarray]  # (context=PairContext, **config values) -> row
    collision_time: Callable[[np.ndarray, float], float]  # (row, m_eff [kg]) -> t_c [s]
    interaction_range: Callable[[np.ndarray], float]  # row -> gap below which it acts [m]
    doc: str = ""


_MODELS: dict[str, ContactModel] = {}


def register(model: ContactModel) -> None:
    if model.name in _MODELS:
        raise ValueError(f"contact model '{model.name}' already registered")
    _MODELS[model.name] = model


def get(name: str) -> ContactModel:
    try:
        return _MODELS[name]
    except KeyError:
        raise KeyError(f"unknown contact model '{name}'; known: {', '.join(sorted(_MODELS))}")


def names() -> list[str]:
    return sorted(_MODELS)


@dataclass(frozen=True)
class PairContext:
    """What a parameter row may depend on besides the model's own config values."""

    viscosity: float | None = None  # fluid dynamic viscosity [Pa s] (None: no fluid)
    fluid_density: float | None = None  # [kg/m^3]
    shell_gap: float = 0.0  # sum of the two surfaces' lubrication shells [m]


def _without_context(build):
    return lambda *, context=None, **params: build(**params)


register(
    ContactModel(
        name="kelvin_voigt",
        model_id=dispatch.KELVIN_VOIGT,
        build_row=_without_context(kelvin_voigt.build_row),
        collision_time=kelvin_voigt.collision_time,
        interaction_range=lambda row: 0.0,
        doc=kelvin_voigt.__doc__ or "",
    )
)

for _name, _id, _build in (
        ("lubrication_paper", dispatch.LUBRICATION_PAPER, lubrication.build_paper_row),
        ("lubrication_rough", dispatch.LUBRICATION_ROUGH, lubrication.build_rough_row)):
    register(ContactModel(name=_name, model_id=_id, build_row=_build, collision_time=kelvin_voigt.collision_time,
                          interaction_range=lubrication.interaction_range,
                          doc=lubrication.__doc__ or ""))
