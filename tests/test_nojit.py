"""Every compiled kernel agrees with the same code run as plain Python (NUMBA_DISABLE_JIT)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

SCRIPT = """
import sys, numpy as np
from lubdem.neighbors import PairList
from lubdem.walls import Walls
from lubdem.testing import floor, kv_spec, make_sim
x = [[0, 0, 0.999e-3], [3e-3, 0, 1.5e-3], [4.99e-3, 0.1e-3, 1.5e-3], [8e-3, 0, 3e-3]]
v = [[0.05, 0, -0.01], [0.02, 0.01, 0], [-0.02, 0, 0.01], [0, 0, -0.1]]
sim = make_sim(np.array(x), np.array(v), spec=kv_spec(0.5, friction=0.3), dt=1e-6,
               gravity=[0, 0, -9.81], walls=floor(3), omega=np.ones((4, 3)))
sim.run_steps(30)
p = sim.state.particles
rng = np.random.default_rng(1)
x = rng.uniform(0, 5, (40, 3)); r = rng.uniform(0.2, 0.6, 40)
pl = PairList.empty(3, 0.2)
w = Walls(); w.add_plane([0, 0, 0], [0, 1, 0])
pl.build(x, r, np.zeros(40, np.int32), np.arange(40), np.zeros((1, 1)), np.zeros(3),
         np.array([5.0, 0.0, 5.0]), w.at(0.0), w.type, 0.0)
np.savez({out!r}, x=p.x, v=p.v, omega=p.omega, force=p.force, torque=p.torque,
         hist=sim.state.pairs.hist[: sim.state.pairs.npairs], wall_hist=sim.state.pairs.wall_hist[: sim.state.pairs.nwall],
         pairs=pl.pairs[: pl.npairs], wall_pairs=pl.wall_pairs[: pl.nwall])
"""


def run(tmp_path, disable):
    out = tmp_path / f"out{disable}.npz"
    env = dict(os.environ, NUMBA_DISABLE_JIT=str(disable))
    code = SCRIPT.format(tests=str(Path(__file__).parent), out=str(out))
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=600)
    return np.load(out)


def test_jitted_kernels_equal_python_reference(tmp_path):
    jit, ref = run(tmp_path, 0), run(tmp_path, 1)
    for key in ref.files:
        assert ref[key].shape == jit[key].shape, key
        np.testing.assert_allclose(jit[key], ref[key], rtol=1e-12, atol=1e-18, err_msg=key)
    assert np.any(ref["hist"] != 0) and np.any(ref["wall_hist"] != 0)
