"""Hertz-Mindlin side by side with LIGGGHTS' ``gran model hertz tangential history``.

What it compares
    Two glass-like spheres (d = 2 mm, 2650 kg/m^3, E = 5e8 Pa, nu = 0.3, e = 0.5, mu = 0.3)
    collide at 0.2 m/s relative speed, head-on and oblique (0.4 mm off-centre, 0.02 m/s
    sideways: the spheres slide, then roll apart), with the same initial state and time step
    in both codes. It prints each code's velocities and spins after the collision and their
    differences; lubdem's restitution beside the given e. Needs ``liggghts`` on the PATH
    (Debian: ``apt-get install liggghts``); without it, prints lubdem's numbers only.

Run: ``python benchmarks/vs_liggghts/hertz_collision.py [--dt 6.9e-7] [--steps 600]``
(a few seconds, plus compiling lubdem's loop once).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

R, RHO, E, NU, REST, MU = 1e-3, 2650.0, 5e8, 0.3, 0.5, 0.3

INPUT = """atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region reg block -0.01 0.01 -0.01 0.01 -0.01 0.01 units box
create_box 1 reg
neighbor 0.0003 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {E}
fix m2 all property/global poissonsRatio peratomtype {NU}
fix m3 all property/global coefficientRestitution peratomtypepair 1 {REST}
fix m4 all property/global coefficientFriction peratomtypepair 1 {MU}
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
fix integr all nve/sphere
create_atoms 1 single 0 0 0 units box
create_atoms 1 single {x2} {y2} 0 units box
set atom 1 diameter {d} density {RHO}
set atom 2 diameter {d} density {RHO}
velocity all set 0 0 0 units box
set atom 1 vx 0.1 vy {vy}
set atom 2 vx -0.1
dump d all custom {steps} out.dump id vx vy vz omegax omegay omegaz
run {steps}
"""


def cases():
    return {"head-on": (2 * R + 1e-5, 0.0, 0.0), "oblique": (2 * R + 1e-5, 0.4 * R, 0.02)}


def liggghts(exe, dt, steps, x2, y2, vy):
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "in.hertz").write_text(INPUT.format(E=E, NU=NU, REST=REST, MU=MU, dt=dt,
                                                         x2=x2, y2=y2, d=2 * R, RHO=RHO,
                                                         vy=vy, steps=steps))
        subprocess.run([exe, "-in", "in.hertz", "-log", "log.txt"], cwd=tmp, check=True,
                       capture_output=True)
        rows = (Path(tmp) / "out.dump").read_text().strip().splitlines()[-2:]
    a = np.array([[float(v) for v in r.split()] for r in rows])
    a = a[np.argsort(a[:, 0])]
    return a[:, 1:4], a[:, 4:7]


def lubdem(dt, steps, x2, y2, vy):
    from lubdem.materials import ContactSpec
    from lubdem.testing import make_sim

    x = np.array([[0.0, 0, 0], [x2, y2, 0]])
    v = np.array([[0.1, vy, 0], [-0.1, 0, 0]])
    spec = ContactSpec("hertz_mindlin", {"restitution": REST, "friction": MU})
    sim = make_sim(x, v, radius=R, density=RHO, spec=spec, dt=dt,
                   material={"youngs_modulus": E, "poisson_ratio": NU})
    sim.run_steps(steps)
    p = sim.state.particles
    return p.v.copy(), p.omega.copy()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=6.9e-7, help="time step [s] (t_c / 100)")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--liggghts", default=shutil.which("liggghts"))
    args = ap.parse_args()
    for name, (x2, y2, vy) in cases().items():
        v, w = lubdem(args.dt, args.steps, x2, y2, vy)
        print(f"{name}: lubdem     v = {np.round(v, 6).tolist()}  "
              f"omega = {np.round(w, 4).tolist()}")
        if y2 == 0.0:
            print(f"  lubdem restitution {(v[1, 0] - v[0, 0]) / 0.2:.5f} (given e = {REST})")
        if args.liggghts:
            lv, lw = liggghts(args.liggghts, args.dt, args.steps, x2, y2, vy)
            print(f"  LIGGGHTS   v = {np.round(lv, 6).tolist()}  "
                  f"omega = {np.round(lw, 4).tolist()}")
            print(f"  |dv| max = {np.abs(v - lv).max():.3e} m/s, |domega| max = "
                  f"{np.abs(w - lw).max():.3e} rad/s")


if __name__ == "__main__":
    main()
