"""Triangle-mesh walls: one contact per touching region, so that a sphere on a finely
triangulated flat square moves as on a plane; edges and vertices push along the true normal;
no tunnelling; STL files read through numpy-stl; the binned wall list against brute force."""

import math

import numpy as np
import pytest

from lubdem.testing import floor, kv_spec, make_sim
from lubdem.walls import Walls
from lubdem.walls.mesh import Mesh, read_stl

R = 1e-3
G = 9.81


def grid_square(n: int, half: float, z: float = 0.0, jitter: float = 0.0, seed: int = 0) -> Mesh:
    """A flat square [-half, half]^2 at height z cut into 2 n^2 triangles (diagonals
    alternating); ``jitter`` moves the inner vertices in the plane (a fraction of a cell)."""
    s = np.linspace(-half, half, n + 1)
    xx, yy = np.meshgrid(s, s, indexing="ij")
    v = np.column_stack([xx.ravel(), yy.ravel(), np.full(xx.size, z)])
    if jitter:
        inner = (np.abs(v[:, 0]) < half) & (np.abs(v[:, 1]) < half)
        v[inner, :2] += jitter * (2 * half / n) * (
            np.random.default_rng(seed).random((inner.sum(), 2)) - 0.5)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    faces = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1]
            faces += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    return Mesh(v, np.array(faces))


def cube(lo, hi) -> Mesh:
    """The surface of the box [lo, hi], 12 triangles, normals outward."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    v = np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]]
                  for i in range(8)])
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    faces = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return Mesh(v, np.array(faces))


def _sphere(walls, x0, v0=None, omega0=None, friction=0.3, gravity=None, dt=2e-6):
    g = gravity if gravity is not None else [0.0, 0.0, -G]
    return make_sim(np.array([x0], float), None if v0 is None else np.array([v0], float),
                    spec=kv_spec(0.5, friction=friction, collision_time=1e-4), dt=dt,
                    gravity=g, walls=walls,
                    omega=None if omega0 is None else np.array([omega0], float))


@pytest.mark.parametrize("jitter", [0.0, 0.4])
def test_a_sphere_rolling_across_a_fine_mesh_moves_as_on_a_plane(jitter):
    """A sphere dropped with spin and speed onto a 40 x 40 x 2 triangulated square (cells of
    0.6 r; vertices jittered or not) and onto the plane it lies in: after it bounces, slides
    and rolls over some 25 triangles, its position, velocity and spin agree within 1e-9 (they
    are bitwise equal: a face gives the plane's arithmetic, and the history passes on)."""
    mesh = Walls()
    mesh.add_mesh(grid_square(40, 0.012, jitter=jitter, seed=1), name="floor")
    a = _sphere(floor(3), [-0.006, -0.002, 1.2 * R], [0.15, 0.05, -0.05], [3.0, -20.0, 5.0])
    b = _sphere(mesh, [-0.006, -0.002, 1.2 * R], [0.15, 0.05, -0.05], [3.0, -20.0, 5.0])
    for _ in range(8):
        a.run_steps(5000)
        b.run_steps(5000)
        pa, pb = a.state.particles, b.state.particles
        scale = max(np.abs(pa.x).max(), 1e-3)
        assert np.abs(pb.x - pa.x).max() < 1e-9 * scale
        assert np.abs(pb.v - pa.v).max() < 1e-9 * np.abs(pa.v).max()
        assert np.abs(pb.omega - pa.omega).max() < 1e-9 * np.abs(pa.omega).max()
    assert pa.x[0, 0] > 0.0  # it has travelled well over the mesh
    assert b.wall_load[0, 2] == pytest.approx(a.wall_load[0, 2], rel=1e-9)


@pytest.mark.parametrize("where, normal", [
    ("edge", (0.0, -1.0, 1.0)),      # over the top-front edge, from 45 degrees
    ("vertex", (1.0, -1.0, 1.0)),    # over the top-front-right corner
    ("face", (0.0, 0.0, 1.0)),
])
def test_edges_and_vertices_push_along_the_true_normal_once(where, normal):
    """A sphere (no gravity) pressed onto a cube's edge, corner or face, along the normal
    there: one contact, its force along that normal, of the plane's magnitude for the same
    overlap."""
    n = np.asarray(normal) / np.linalg.norm(normal)
    corner = {"edge": np.array([0.0, 0.0, 0.01]), "vertex": np.array([0.01, 0.0, 0.01]),
              "face": np.array([0.0, 0.005, 0.01])}[where]
    w = Walls()
    w.add_mesh(cube([-0.01, 0.0, 0.0], [0.01, 0.02, 0.01]), name="cube")
    overlap = 1e-6
    sim = _sphere(w, corner + (R - overlap) * n, gravity=[0, 0, 0])
    ref = _sphere(floor(3), [0, 0, R - overlap], gravity=[0, 0, 0])
    f = sim.state.particles.force[0]
    fref = ref.state.particles.force[0, 2]
    assert np.linalg.norm(f) == pytest.approx(fref, rel=1e-9)  # one contact, not two or three
    assert f / np.linalg.norm(f) == pytest.approx(n, abs=1e-9)


def test_a_sphere_in_a_concave_corner_touches_both_faces():
    """Inside a box mesh, a sphere in the corner of floor and side wall feels both."""
    w = Walls()
    w.add_mesh(cube([0.0, 0.0, 0.0], [0.01, 0.01, 0.01]), name="box")
    overlap = 1e-6
    sim = _sphere(w, [R - overlap, 0.005, R - overlap], gravity=[0, 0, 0])
    ref = _sphere(floor(3), [0, 0, R - overlap], gravity=[0, 0, 0])
    f, fref = sim.state.particles.force[0], ref.state.particles.force[0, 2]
    assert f == pytest.approx([fref, 0.0, fref], rel=1e-9, abs=1e-12 * fref)


def test_a_fast_sphere_does_not_tunnel_through_a_mesh():
    """A sphere thrown at a thin (two-sided) triangulated plate at the speed that brings its
    overlap to half its radius rebounds: it never reaches the other side."""
    w = Walls()
    w.add_mesh(grid_square(8, 0.01), name="plate")
    m = 2650.0 * 4 / 3 * math.pi * R ** 3
    k = m * (math.pi ** 2 + math.log(0.5) ** 2) / 1e-4 ** 2
    v = 0.5 * R * math.sqrt(k / m)  # undamped peak overlap v sqrt(m / k) = r / 2
    sim = _sphere(w, [0.001, 0.002, 3 * R], [0.0, 0.0, -v], gravity=[0, 0, 0], dt=2e-6)
    lowest = math.inf
    for _ in range(4000):
        sim.step()
        lowest = min(lowest, sim.state.particles.x[0, 2])
    assert 0.4 * R < lowest < R and sim.state.particles.v[0, 2] > 0


def test_stl_files_ascii_and_binary_give_the_same_mesh(tmp_path):
    from stl import Mode
    from stl import mesh as stl_mesh
    cubes = cube([0, 0, 0], [1, 2, 3])
    data = np.zeros(12, dtype=stl_mesh.Mesh.dtype)
    data["vectors"] = cubes.vertices[cubes.faces]
    m = stl_mesh.Mesh(data)
    m.save(str(tmp_path / "a.stl"), mode=Mode.ASCII)
    m.save(str(tmp_path / "b.stl"), mode=Mode.BINARY)
    a = read_stl(tmp_path / "a.stl", scale=1e-3, offset=[0.0, 0.0, 0.01])
    b = read_stl(tmp_path / "b.stl", scale=1e-3, offset=[0.0, 0.0, 0.01])
    assert a.vertices.shape == (8, 3) and a.faces.shape == (12, 3)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
    assert a.vertices.max(axis=0) == pytest.approx([1e-3, 2e-3, 0.013])
    with pytest.raises(ValueError, match="holds no triangles"):
        (tmp_path / "c.stl").write_text("solid x\n garbage\n")
        read_stl(tmp_path / "c.stl")


def test_binned_wall_list_equals_brute_force():
    """The wall candidates from the cell bins equal those of testing every element."""
    from lubdem.neighbors import PairList
    rng = np.random.default_rng(4)
    w = Walls()
    w.add_mesh(grid_square(30, 0.02, jitter=0.3), name="floor")
    w.add_plane([0, 0, -0.001], [0, 0, 1], name="under")
    w.add_revolution([0, 0, 0], [0, 0, 1], 0.02, length=0.03, name="tube")
    x = np.column_stack([rng.uniform(-0.02, 0.02, (3000, 2)), rng.uniform(-0.002, 0.01, 3000)])
    radius = rng.uniform(0.5e-3, 1e-3, 3000)
    ptype = np.zeros(3000, np.int32)
    w.type[:] = 1
    gap = np.zeros((2, 2))
    at = w.at(0.0)
    pl = PairList.empty(3, 3e-4)
    pl.build(x, radius, ptype, np.arange(3000), gap, np.zeros(3), np.zeros(3), at, w.type, 0.0)
    got = {tuple(r) for r in pl.wall_pairs[: pl.nwall]}
    dist = w.listing_distances(0.0, x)
    want = {(i, e) for i, e in zip(*np.nonzero(dist - radius[:, None] < 3e-4))}
    assert got == want and len(got) > 1000
    rows = pl.wall_pairs[: pl.nwall]
    assert np.all(np.diff(rows[:, 0] * w.count + rows[:, 1]) > 0)  # by row, then element
