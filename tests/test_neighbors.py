"""The cell-list pair list equals brute force (hypothesis), in 2D, 3D and periodic boxes."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lubdem.neighbors import PairList
from lubdem.walls import Walls


def brute_force(x, radius, skin, box_len):
    out = set()
    n = len(x)
    for i in range(n):
        for j in range(i + 1, n):
            dx = x[j] - x[i]
            for a in range(x.shape[1]):
                if box_len[a] > 0:
                    dx[a] -= box_len[a] * np.rint(dx[a] / box_len[a])
            if np.dot(dx, dx) < (radius[i] + radius[j] + skin) ** 2:
                out.add((i, j))
    return out


@settings(max_examples=60, deadline=None)
@given(dim=st.sampled_from([2, 3]), n=st.integers(0, 80), seed=st.integers(0, 2**31),
       periodic=st.lists(st.booleans(), min_size=3, max_size=3),
       spread=st.floats(0.5, 4.0))
def test_pair_list_matches_brute_force(dim, n, seed, periodic, spread):
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.2, 1.0, n)
    L = 12.0 * spread
    x = rng.uniform(0, L, (n, dim))
    box_len = np.array([L if (periodic[a] and a < dim) else 0.0 for a in range(3)])
    ids = rng.permutation(n).astype(np.int64) * 3  # ids unrelated to row order
    skin = 0.3
    wall_point = np.zeros((3, 3))
    wall_point[:, :dim] = rng.uniform(0, L, (3, dim))
    wall_normal = np.zeros((3, 3))
    wall_normal[:, :dim] = rng.normal(size=(3, dim))
    wall_normal /= np.linalg.norm(wall_normal, axis=1)[:, None]
    walls = Walls()
    for k in range(3):
        walls.add_plane(wall_point[k], wall_normal[k], name=f"w{k}")
    pl = PairList.empty(dim, skin)
    pl.build(x, radius, np.zeros(n, np.int32), ids, np.zeros((1, 1)), np.zeros(3), box_len,
             walls.at(0.0), walls.type, 0.0)
    found = pl.pairs[: pl.npairs]
    assert len({tuple(sorted(p)) for p in found}) == pl.npairs  # no duplicates
    assert {tuple(sorted(p)) for p in found} == brute_force(x, radius, skin, box_len)
    assert np.all(ids[found[:, 0]] < ids[found[:, 1]])  # lower id first
    low = found.min(axis=1) if pl.npairs else np.zeros(0)
    assert np.all(np.diff(low) >= 0)  # sorted by lower row index
    gaps = (x @ wall_normal[:, :dim].T - np.sum(wall_point * wall_normal, axis=1)) - radius[:, None]
    expect = {(i, w) for i in range(n) for w in range(3) if gaps[i, w] < skin}
    assert {tuple(p) for p in pl.wall_pairs[: pl.nwall]} == expect
    assert [tuple(p) for p in pl.wall_pairs[: pl.nwall]] == sorted(expect)


def test_overflow_reallocates():
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 3.0, (200, 3))
    pl = PairList.empty(3, 0.5)
    pl.build(x, np.full(200, 0.5), np.zeros(200, np.int32), np.arange(200), np.zeros((1, 1)),
             np.zeros(3), np.zeros(3), Walls().at(0.0), np.zeros(0, np.int32), 0.0)
    assert pl.npairs > 8 * 200  # more than the initial capacity
    assert pl.pairs.shape[0] >= pl.npairs
    assert {tuple(p) for p in pl.pairs[: pl.npairs]} == brute_force(x, np.full(200, 0.5), 0.5,
                                                                   np.zeros(3))
