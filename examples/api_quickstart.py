"""Build and run a simulation from Python instead of a TOML file.

Shows: the config as a Python dict, `parse_config` (the same validation as the CLI), the run
directory written by `run_config`, and stepping a `Simulation` by hand to watch a quantity.
Two glass spheres collide head-on (Kelvin-Voigt, e_d = 0.7). Takes a few seconds.

    python examples/api_quickstart.py [OUT_DIR]
"""

import sys

import numpy as np

import lubdem
from lubdem.builder import build_simulation

OUT = sys.argv[1] if len(sys.argv) > 1 else "runs/api_quickstart"
RESTITUTION = 0.7  # dry restitution e_d [-]
SPEED = 0.1  # approach speed of each sphere [m/s]

config = {
    "run": {"dim": 3, "duration": 1.5e-3, "steps_per_collision": 200, "gravity": [0, 0, 0]},
    "materials": [{"name": "glass", "density": 2500.0}],
    "contact": {"model": "kelvin_voigt", "restitution": RESTITUTION, "collision_time": 1e-4,
                "friction": 0.3},
    "particles": [{"material": "glass", "layout": "list", "radius": 1e-3,
                   "positions": [[0, 0, 0], [2.05e-3, 0, 0]],
                   "velocities": [[SPEED, 0, 0], [-SPEED, 0, 0]]}],
    "scenario": {"kind": "collision"},
}

cfg = lubdem.parse_config(config)

# 1. The same run the CLI does, with its run directory (run.h5, summary.json, ParaView files).
summary = lubdem.run_config(cfg, OUT)
print(f"restitution {summary['restitution']:.5f} (model {summary['model_restitution']:.5f}), "
      f"contact time {summary['contact_time'] * 1e6:.2f} us")

# 2. Stepping by hand: record the largest overlap.
sim = build_simulation(cfg)
p = sim.state.particles
overlap = []
for _ in range(sim.steps_for(cfg.run.duration)):
    sim.step()
    overlap.append(2e-3 - np.linalg.norm(p.x[1] - p.x[0]))
print(f"largest overlap {max(overlap) * 1e6:.3f} um after {sim.state.step} steps of "
      f"{sim.system.dt:.2e} s")
