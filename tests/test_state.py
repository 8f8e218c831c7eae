"""The run state serialises whole; threads change only the summation order."""

import numpy as np

from lubdem.simulation import RunState, Simulation
from test_history import pile


def test_state_round_trip_continues_bitwise(tmp_path):
    a = pile()
    a.run_steps(1500)
    b = pile()
    b.run_steps(700)
    assert np.count_nonzero(b.state.pairs.hist) + np.count_nonzero(b.state.pairs.wall_hist) > 0
    np.savez(tmp_path / "state.npz", **b.state.to_dict())
    with np.load(tmp_path / "state.npz") as f:
        restored = RunState.from_dict(dict(f))
    c = Simulation(b.system, restored)
    c.run_steps(800)
    for key in ("x", "v", "omega", "force"):
        assert np.array_equal(getattr(a.state.particles, key), getattr(c.state.particles, key))
    assert a.state.time == c.state.time and a.state.energy == c.state.energy


def test_two_threads_match_one_thread_and_are_deterministic():
    runs = []
    for threads in (1, 2, 2):
        sim = pile()
        sim.system.threads = threads
        sim = Simulation(sim.system, RunState.initial(sim.state.particles, sim.system.skin))
        sim.run_steps(1000)
        runs.append(sim.state.particles)
    one, two, two_again = runs
    assert np.array_equal(two.x, two_again.x) and np.array_equal(two.v, two_again.v)
    np.testing.assert_allclose(two.x, one.x, rtol=1e-9, atol=1e-12)
