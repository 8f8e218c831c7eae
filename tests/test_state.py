"""The run state serialises whole; threads change only the summation order."""

import numpy as np
import pytest

from lubdem.simulation import Gravity, RunState, Simulation
from lubdem.testing import floor, kv_spec, make_sim
from test_history import pile, step_with_forced_rebuilds


def pile_on(threads):
    sim = pile()
    sim.system.threads = threads
    return Simulation(sim.system, RunState.initial(sim.state.particles, sim.system.skin))


@pytest.mark.parametrize("threads", [1, 2])
def test_state_round_trip_continues_bitwise(tmp_path, threads):
    """Saved at step 700 and continued to 1500, across a sort (due at step 1000) that also
    rebalances the chunks: the same run bit for bit."""
    a = pile_on(threads)
    a.run_steps(1500)
    b = pile_on(threads)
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
    assert a.state.sort_step > 700 and np.array_equal(a.state.chunk_rows, c.state.chunk_rows)


def test_two_threads_match_one_thread_and_are_deterministic():
    runs = []
    for threads in (1, 2, 2):
        sim = pile_on(threads)
        sim.run_steps(1000)
        runs.append(sim.state.particles)
    one, two, two_again = runs
    assert np.array_equal(two.x, two_again.x) and np.array_equal(two.v, two_again.v)
    np.testing.assert_allclose(two.x, one.x, rtol=1e-9, atol=1e-12)


def sliding_group():
    x = np.array([[0.0, 0.0, 0.999e-3], [1.99e-3, 0.1e-3, 0.999e-3], [0.03, 0, 0.999e-3],
                  [-0.03, 0.0, 2e-3], [0.01, 0.01, 0.999e-3]])
    v = np.array([[0.05, 0.0, 0], [-0.02, 0.03, 0.0], [0.01, 0, 0], [0, 0, 0], [0.02, 0, 0]])
    return make_sim(x, v, spec=kv_spec(0.5, friction=0.3), dt=1e-6, walls=floor(3),
                    gravity=[0, 0, -9.81])


def test_spatial_sorting_changes_order_not_physics():
    a, b = sliding_group(), sliding_group()
    a.system.sort_interval = 0
    b.system.sort_interval = 50
    a.run_steps(52)
    b.run_steps(52)
    assert np.any(b.state.pairs.hist) and np.any(b.state.pairs.wall_hist)
    # Sorting waits for a list rebuild: none yet in this slow group, so one is forced, in
    # both runs; in b it sorts (due since step 50) while contacts carry history.
    assert b.state.sort_step == 0 and np.array_equal(b.state.particles.id, np.arange(5))
    a.rebuild_neighbors()
    b.rebuild_neighbors()
    assert a.state.sort_step == 0 and b.state.sort_step == 52
    b.run_steps(248)
    a.run_steps(248)
    pa, pb = a.state.particles, b.state.particles
    assert not np.array_equal(pb.id, np.arange(pb.n))  # rows really were reordered
    by_id = np.argsort(pb.id)
    for key in ("x", "v", "omega"):
        assert np.array_equal(getattr(pb, key)[by_id], getattr(pa, key))
    assert a.state.energy == b.state.energy


def test_parallel_integration_passes_equal_the_serial_ones_bitwise():
    from lubdem.forces import add_chunks_and_kick, add_chunks_and_kick_parallel
    from lubdem.integrate import advance, advance_parallel

    rng = np.random.default_rng(5)
    n = 1001
    args = [rng.random((n, 3)) for _ in range(5)] + [1.0 + rng.random(n), 1.0 + rng.random(n)]
    buffers = rng.random((2, n, 3)), rng.random((2, n, 3))
    rows = np.array([0, n // 2, n])
    reach = np.array([n, n])  # both buffers hold forces on every row
    box = np.array([0.5, 0.0, 0.0])  # one periodic axis
    runs = []
    for parallel in (False, True):
        x, v, w, f, t, m, inertia = (a.copy() for a in args)
        fbuf, tbuf = (b.copy() for b in buffers)
        common = (x, v, w, f, t, m, inertia, 1e-3, np.zeros(3), box, args[0])
        d2 = advance_parallel(*common, 2) if parallel else advance(*common)
        kick = add_chunks_and_kick_parallel if parallel else add_chunks_and_kick
        kick(fbuf, tbuf, rows, reach, f, t, v, w, m, inertia, 5e-4, np.array([0.0, 0.0, -9.81]))
        runs.append((d2, x, v, w, f, t, fbuf, tbuf))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("parallel", [False, True])
def test_the_sum_pass_reads_each_buffer_only_where_its_chunk_can_reach(parallel):
    """Three chunk buffers of uneven row ranges, each zero from its reach on (and, as
    contacts leave them, below its own rows): the pass gives the chunk-order sum
    b0 + b1 + b2 on every row, and leaves m g in each row's owner buffer and zeros elsewhere.
    Chunk 0 reaches past chunk 1's rows, chunk 1 only just into chunk 2's."""
    from lubdem.forces import add_chunks_and_kick, add_chunks_and_kick_parallel

    rng = np.random.default_rng(7)
    n = 900
    rows = np.array([0, 200, 440, n])
    reach = np.array([700, 450, n])
    fbuf, tbuf = rng.random((3, n, 3)), rng.random((3, n, 3))
    for c in range(3):
        for buf in (fbuf, tbuf):
            buf[c, : rows[c]] = 0.0
            buf[c, reach[c]:] = 0.0
    want_f, want_t = fbuf[0] + fbuf[1] + fbuf[2], tbuf[0] + tbuf[1] + tbuf[2]
    mass, inertia = 1.0 + rng.random(n), 1.0 + rng.random(n)
    v, omega = rng.random((n, 3)), rng.random((n, 3))
    v0, omega0 = v.copy(), omega.copy()
    # The last evaluation's force and torque: v and omega hold the predictor made with them.
    force, torque = rng.random((n, 3)), rng.random((n, 3))
    old_f, old_t = force.copy(), torque.copy()
    g, h = np.array([0.0, 0.0, -9.81]), 5e-4
    kick = add_chunks_and_kick_parallel if parallel else add_chunks_and_kick
    kick(fbuf, tbuf, rows, reach, force, torque, v, omega, mass, inertia, h, g)
    assert np.array_equal(force, want_f) and np.array_equal(torque, want_t)
    np.testing.assert_array_equal(v, v0 + (h / mass)[:, None] * (want_f - old_f))
    np.testing.assert_array_equal(omega, omega0 + (h / inertia)[:, None] * (want_t - old_t))
    owner = np.searchsorted(rows, np.arange(n), side="right") - 1
    for c in range(3):
        mine = owner == c
        np.testing.assert_array_equal(fbuf[c, mine, 2], -9.81 * mass[mine])
        assert not fbuf[c, ~mine].any() and not fbuf[c, :, :2].any() and not tbuf[c].any()


def test_chunks_split_the_rows_by_their_listed_work():
    """Pairs crowded into the first rows: two chunks split those rows between them, not the
    row count; with nothing listed the rows split evenly."""
    from lubdem.forces import ENTRY_WORK, ROW_WORK, chunk_bounds, chunk_rows

    n = 1000
    low = np.repeat(np.arange(100), 30)  # 30 pairs for each of rows 0-99
    pairs = np.stack([low, low + 1], axis=1)
    walls = np.zeros((0, 2), dtype=np.int64)
    rows = chunk_rows(pairs, len(pairs), walls, 0, n, 2)
    below = (ENTRY_WORK * 30 * np.minimum(np.arange(n + 1), 100)
             + ROW_WORK * np.arange(n + 1))
    e = rows[1]  # the rows below it hold half the work, to within one row's
    assert rows[0] == 0 and rows[2] == n and below[e] <= below[n] / 2 < below[e + 1]
    bounds = chunk_bounds(pairs, len(pairs), rows)
    np.testing.assert_array_equal(bounds, [0, 30 * e, len(pairs)])  # the pairs of each
    np.testing.assert_array_equal(chunk_rows(pairs, 0, walls, 0, n, 2), [0, n // 2, n])


class NoForce:
    """A provider that adds nothing: listed first, it moves gravity off the first place."""

    def add(self, state, v, omega, t, force, torque):
        pass


def test_gravity_left_in_the_buffer_equals_adding_it_each_step():
    """The sum pass leaves m g in the first buffer for a gravity provider listed first (the
    gravity pass is skipped); with gravity listed second it is added each step instead. Both
    give the same numbers, across a spatial sort, a particle removal, and a mass and a g
    changed in place between steps. b's provider list changes after its first evaluation had
    left m g in the buffer: that must not count twice."""
    a, b = sliding_group(), sliding_group()
    b.system.providers.insert(0, NoForce())
    for sim in (a, b):
        sim.system.sort_interval = 50
        sim.run_steps(60)
        sim.rebuild_neighbors()  # sorts (due since step 50) between the preload and its use
        sim.run_steps(40)
        sim.remove_particles(sim.state.particles.id == 2)
        sim.run_steps(40)
        sim.state.particles.mass[0] *= 1.5  # between a preload and its use
        sim.run_steps(20)
        next(g for g in sim.system.providers if isinstance(g, Gravity)).g[-1] = -4.0
        sim.run_steps(20)
    assert a._preloaded is a.system.providers[0] and b._preloaded is None
    assert not np.array_equal(a.state.particles.id, np.arange(4))  # the rows were sorted
    np.testing.assert_array_equal(a._fbuf[0, :, 2], a.state.particles.mass * -4.0)
    for key in ("x", "v", "omega", "force", "torque"):
        assert np.array_equal(getattr(a.state.particles, key), getattr(b.state.particles, key))


def test_forced_rebuilds_leave_a_two_thread_trajectory_bitwise_unchanged():
    """Plain rebuilds keep the chunks' rows (balanced at the start), so extra rebuilds change
    no sum; without re-sorting, whose time rebuilds would shift."""
    a, b = pile_on(2), pile_on(2)
    for sim in (a, b):
        sim.system.sort_interval = 0
    rows = a.state.chunk_rows.copy()
    assert not np.array_equal(rows, [0, 20, 40])  # balanced by work, not by row count
    step_with_forced_rebuilds(a, b)
    assert np.array_equal(b.state.chunk_rows, rows)
    for key in ("x", "v", "omega"):
        assert np.array_equal(getattr(a.state.particles, key), getattr(b.state.particles, key))

