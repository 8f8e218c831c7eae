"""Round-trip tests for lubdem.io (VTK PolyData/PVD and the HDF5 run file)."""

import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from lubdem.io import (
    PvdIndex,
    RunFile,
    frame_count,
    read_config_text,
    read_frame,
    read_series,
    write_particles_vtp,
)

_VTK_NP = {"Float64": "f8", "Float32": "f4", "Int64": "i8", "Int32": "i4", "UInt8": "u1"}


def _read_vtp(path):
    """Minimal reader for the raw-appended .vtp we write: (piece attrs, {name: array})."""
    raw = path.read_bytes()
    assert raw.startswith(b'<?xml version="1.0"?>')
    cut = raw.index(b"<AppendedData")
    head = ET.fromstring(raw[:cut] + b"</VTKFile>")
    assert head.tag == "VTKFile" and head.get("type") == "PolyData"
    assert head.get("byte_order") == "LittleEndian" and head.get("header_type") == "UInt64"
    start = raw.index(b"_", cut) + 1
    arrays = {}
    for da in head.iter("DataArray"):
        off = start + int(da.get("offset"))
        size = int(np.frombuffer(raw, "<u8", 1, off)[0])
        a = np.frombuffer(raw[off + 8 : off + 8 + size], "<" + _VTK_NP[da.get("type")])
        ncomp = int(da.get("NumberOfComponents"))
        arrays[da.get("Name")] = a.reshape(-1, ncomp) if ncomp > 1 else a
    assert raw.rstrip().endswith(b"</AppendedData>\n</VTKFile>")
    return head.find("PolyData/Piece").attrib, arrays


def test_vtp_3d_roundtrip(tmp_path):
    rng = np.random.default_rng(0)
    pos = rng.random((5, 3))
    vel = np.asfortranarray(rng.random((5, 3)))  # non C-contiguous input
    ids = np.arange(10, 15, dtype=np.int64)
    rad = rng.random(5)
    out = write_particles_vtp(tmp_path / "p_000001.vtp", pos, {"id": ids, "v": vel, "r": rad})
    assert out == tmp_path / "p_000001.vtp" and out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p_000001.vtp"]  # no temp leftovers
    piece, arr = _read_vtp(out)
    assert piece["NumberOfPoints"] == "5" and piece["NumberOfVerts"] == "5"
    np.testing.assert_array_equal(arr["points"], pos)
    np.testing.assert_array_equal(arr["v"], vel)
    np.testing.assert_array_equal(arr["r"], rad)
    np.testing.assert_array_equal(arr["id"], ids)
    assert arr["id"].dtype == np.int64
    np.testing.assert_array_equal(arr["connectivity"], np.arange(5))
    np.testing.assert_array_equal(arr["offsets"], np.arange(1, 6))


def test_vtp_2d_padded(tmp_path):
    pos = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 5.0]])
    vel = np.array([[1.0, -1.0], [0.5, 0.5], [0.0, 2.0]])
    piece, arr = _read_vtp(write_particles_vtp(tmp_path / "a.vtp", pos, {"velocity": vel}))
    assert piece["NumberOfPoints"] == "3"
    assert arr["points"].shape == (3, 3) and arr["velocity"].shape == (3, 3)
    np.testing.assert_array_equal(arr["points"][:, :2], pos)
    np.testing.assert_array_equal(arr["points"][:, 2], 0.0)
    np.testing.assert_array_equal(arr["velocity"][:, :2], vel)
    np.testing.assert_array_equal(arr["velocity"][:, 2], 0.0)


def test_vtp_empty(tmp_path):
    pos = np.zeros((0, 2))
    data = {"id": np.zeros(0, dtype=np.int64), "v": np.zeros((0, 2))}
    piece, arr = _read_vtp(write_particles_vtp(tmp_path / "e.vtp", pos, data))
    assert piece["NumberOfPoints"] == "0" and piece["NumberOfVerts"] == "0"
    assert arr["points"].size == 0 and arr["id"].size == 0


def test_vtp_bad_shape(tmp_path):
    with pytest.raises(ValueError):
        write_particles_vtp(tmp_path / "b.vtp", np.zeros((3, 3)), {"x": np.zeros(4)})
    with pytest.raises(ValueError):
        write_particles_vtp(tmp_path / "b.vtu", np.zeros((3, 3)), {})


def test_pvd_index(tmp_path):
    (tmp_path / "vtk").mkdir()
    pvd = PvdIndex(tmp_path / "particles.pvd")
    for k, t in enumerate([0.0, 0.5, 1.25]):
        f = write_particles_vtp(tmp_path / "vtk" / f"p_{k:06d}.vtp", np.zeros((2, 3)), {})
        pvd.add(t, f)
        root = ET.parse(tmp_path / "particles.pvd").getroot()  # valid after each add
        assert root.get("type") == "Collection"
        assert len(root.findall("Collection/DataSet")) == k + 1
    ds = root.findall("Collection/DataSet")
    assert [float(d.get("timestep")) for d in ds] == [0.0, 0.5, 1.25]
    assert [d.get("file") for d in ds] == [f"vtk/p_{k:06d}.vtp" for k in range(3)]
    assert all((tmp_path / d.get("file")).exists() for d in ds)


def test_h5_roundtrip(tmp_path):
    path = tmp_path / "run.h5"
    cfg = "[run]\nname = 'ü-test'\ndt = 1e-5\n"
    with RunFile.create(path, config_text=cfg, version="0.1.0", seed=42, attrs={"dim": 2, "note": "x"}) as rf:
        for i in range(3):
            rf.append_series(time=0.1 * i, kinetic_energy=float(i**2))
        n = 4
        fields = {
            "id": np.arange(n, dtype=np.int64),
            "position": np.random.default_rng(1).random((n, 2)),
            "radius": np.full(n, 1e-3),
        }
        assert rf.write_frame(0.0, fields) == 0
        empty = {"id": np.zeros(0, np.int64), "position": np.zeros((0, 2))}
        assert rf.write_frame(0.2, empty) == 1
        rf.write_summary({"final_time": 0.2, "steps": 100, "converged": True, "status": "ok"})

    with h5py.File(path, "r") as f:
        assert f.attrs["lubdem_version"] == "0.1.0" and f.attrs["seed"] == 42
        assert f.attrs["dim"] == 2 and f.attrs["note"] == "x" and "created" in f.attrs
        assert "000000" in f["frames"] and "000001" in f["frames"]
        s = dict(f["summary"].attrs)
    assert s == {"final_time": 0.2, "steps": 100, "converged": True, "status": "ok"}
    assert read_config_text(path) == cfg
    series = read_series(path)
    np.testing.assert_allclose(series["time"], [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(series["kinetic_energy"], [0.0, 1.0, 4.0])
    assert series["time"].dtype == np.float64
    assert frame_count(path) == 2
    t, got = read_frame(path, 0)
    assert t == 0.0 and set(got) == set(fields)
    for k in fields:
        np.testing.assert_array_equal(got[k], fields[k])
    assert got["id"].dtype == np.int64
    t, got = read_frame(path, -1)
    assert t == 0.2 and got["id"].shape == (0,) and got["position"].shape == (0, 2)
    with pytest.raises(IndexError):
        read_frame(path, 2)


def test_h5_series_key_mismatch(tmp_path):
    with RunFile.create(tmp_path / "run.h5", config_text="", version="0", seed=0) as rf:
        rf.append_series(time=0.0, energy=1.0)
        with pytest.raises(ValueError, match="energy"):
            rf.append_series(time=1.0)
        with pytest.raises(ValueError, match="extra"):
            rf.append_series(time=1.0, energy=2.0, other=3.0)
        rf.append_series(time=1.0, energy=2.0)
    assert len(read_series(tmp_path / "run.h5")["time"]) == 2


def test_h5_reopen_and_empty(tmp_path):
    path = tmp_path / "run.h5"
    RunFile.create(path, config_text="a", version="0", seed=1).close()
    assert frame_count(path) == 0 and read_series(path) == {}
    with RunFile(path) as rf:  # append to an existing file
        rf.append_series(time=0.0)
        assert rf.write_frame(1.0, {"id": np.arange(2)}) == 0
    with RunFile(path) as rf:
        with pytest.raises(ValueError):
            rf.append_series(t=0.0)
        assert rf.write_frame(2.0, {"id": np.arange(3)}) == 1
    assert frame_count(path) == 2 and read_frame(path, 1)[0] == 2.0
