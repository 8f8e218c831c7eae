"""lubdem: discrete element simulation of spheres submerged in viscous fluid.

The public API is re-exported lazily here (importing ``lubdem`` stays cheap); see
``docs/getting-started.md``.
"""

__version__ = "0.1.0"

from lubdem import _cache, _threading

_cache.configure()
_threading.configure()

_EXPORTS = {
    "ParticleState": "lubdem.state",
    "Walls": "lubdem.walls",
    "Domain": "lubdem.walls",
    "Simulation": "lubdem.simulation",
    "System": "lubdem.simulation",
    "RunState": "lubdem.simulation",
    "load_config": "lubdem.config",
    "parse_config": "lubdem.config",
    "build_simulation": "lubdem.builder",
    "run_config": "lubdem.runner",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name):
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'lubdem' has no attribute '{name}'")
