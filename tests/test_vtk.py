"""VTK output (dem.vtk): files read back with a small independent parser of VTK XML PolyData
with raw appended data (header UInt64), so the format itself is checked, not just pyevtk."""

import os
import struct
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import dem
from dem import vtk as dvtk

_DTYPES = {
    "Float64": "f8",
    "Float32": "f4",
    "Int64": "i8",
    "Int32": "i4",
    "UInt8": "u1",
    "UInt64": "u8",
}


def read_vtp(path):
    """(root element, {section/name: array}) of a VTK XML file with raw appended data."""
    raw = open(path, "rb").read()
    tag = b'<AppendedData encoding="raw">'
    head, _, tail = raw.partition(tag)
    root = ET.fromstring(head + b"</VTKFile>")
    assert root.get("header_type") == "UInt64"
    order = "<" if root.get("byte_order") == "LittleEndian" else ">"
    blob = tail[tail.index(b"_") + 1 :]
    assert raw.rstrip().endswith(b"</AppendedData>\n</VTKFile>")
    arrays = {}
    for parent in root.iter():
        for da in parent.findall("DataArray"):
            assert da.get("format") == "appended"
            off = int(da.get("offset"))
            (nbytes,) = struct.unpack(order + "Q", blob[off : off + 8])
            a = np.frombuffer(
                blob[off + 8 : off + 8 + nbytes], dtype=order + _DTYPES[da.get("type")]
            )
            ncomp = int(da.get("NumberOfComponents", 1))
            arrays[f"{parent.tag}/{da.get('Name')}"] = a.reshape(-1, ncomp) if ncomp > 1 else a
    return root, arrays


def _materials():
    return dem.MaterialSet(
        [dem.Material("glass", 1e8, 0.3, 2500.0), dem.Material("steel", 2e8, 0.3, 7800.0)]
    )


def _particles(n=7, seed=1):
    rng = np.random.default_rng(seed)
    ms = _materials()
    p = dem.Particles.spheres(
        rng.uniform(-1e-3, 1e-3, (n, 3)),
        rng.uniform(1e-5, 1e-4, n),
        rng.integers(0, 2, n),
        ms,
        v=rng.normal(size=(n, 3)),
        w=rng.normal(size=(n, 3)),
        ids=np.arange(n) * 3 + 5,
    )
    return p, ms


def test_particles_round_trip(tmp_path):
    p, ms = _particles()
    path = dvtk.write_particles(tmp_path / "snap", p, time=0.25, materials=ms)
    assert path == str(tmp_path / "snap.vtp") and os.listdir(tmp_path) == ["snap.vtp"]
    root, a = read_vtp(path)
    assert root.get("type") == "PolyData"
    piece = root.find("PolyData/Piece")
    assert piece.get("NumberOfPoints") == piece.get("NumberOfVerts") == str(p.n)
    np.testing.assert_array_equal(a["Points/Points"], p.x)  # float64, exact
    np.testing.assert_array_equal(a["Verts/connectivity"], np.arange(p.n))
    np.testing.assert_array_equal(a["Verts/offsets"], np.arange(1, p.n + 1))
    pd = {k.split("/")[1]: v for k, v in a.items() if k.startswith("PointData/")}
    assert a["PointData/radius"].dtype == np.float64
    np.testing.assert_array_equal(pd["radius"], p.r)
    np.testing.assert_array_equal(pd["diameter"], 2 * p.r)
    np.testing.assert_array_equal(pd["velocity"], p.v)
    np.testing.assert_array_equal(pd["angular_velocity"], p.w)
    np.testing.assert_allclose(pd["speed"], np.linalg.norm(p.v, axis=1), rtol=1e-15)
    np.testing.assert_array_equal(pd["mass"], p.m)
    np.testing.assert_array_equal(pd["material"], p.mat)
    np.testing.assert_array_equal(pd["id"], p.ids)
    np.testing.assert_array_equal(pd["density"], np.where(p.mat == 0, 2500.0, 7800.0))
    assert a["FieldData/TimeValue"].tolist() == [0.25]
    assert {k for k in a if k.startswith("FieldData")} == {"FieldData/TimeValue"}


def test_empty_particles_and_no_materials(tmp_path):
    p, _ = _particles()
    root, a = read_vtp(dvtk.write_particles(tmp_path / "e.vtp", p.take(np.zeros(p.n, bool))))
    assert root.find("PolyData/Piece").get("NumberOfPoints") == "0"
    assert a["Points/Points"].shape == (0, 3) and a["PointData/radius"].size == 0
    assert "PointData/density" not in a and "FieldData/TimeValue" not in a
    with pytest.raises(dem.DemInputError):
        bad = p.take(np.arange(p.n))
        bad.mat[0] = 5
        dvtk.write_particles(tmp_path / "bad", bad, materials=_materials())
    assert sorted(os.listdir(tmp_path)) == ["e.vtp"]  # no temporary left behind


def _cells(a, root):
    conn, offs = a["Polys/connectivity"], a["Polys/offsets"]
    assert root.find("PolyData/Piece").get("NumberOfPolys") == str(len(offs))
    return np.split(conn, offs[:-1])


def _wall_points(a, root, index):
    cells = _cells(a, root)
    used = np.unique(np.concatenate([c for c, w in zip(cells, a["CellData/wall"]) if w == index]))
    return a["Points/Points"][used]


def _axial_radial(x, centre, axis):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    d = x - np.asarray(centre, float)
    s = d @ axis
    return s, np.linalg.norm(d - s[:, None] * axis, axis=1)


def test_wall_meshes(tmp_path):
    res = 24
    tilted = (1.0, -2.0, 0.5)
    walls = [
        dem.Cylinder((0.1, 0.2, -0.3), 0.01, 0.02, "glass", axis=tilted),
        dem.Disc((0.0, 0.0, 0.004), 0.015, "steel"),
        dem.Cone((0.0, 0.0, 0.03), 0.002, 0.01, 0.012, "steel"),
        dem.Cone((0.0, 0.0, 0.1), 0.0, 0.005, 0.01, "glass", axis=(0, 1, 0)),
        dem.Plane((0.0, 0.0, -0.01), (0.0, 1.0, 1.0), "steel"),
    ]
    root, a = read_vtp(
        dvtk.write_walls(
            tmp_path / "walls", walls, resolution=res, plane_size=0.05, materials=_materials()
        )
    )
    cells = _cells(a, root)
    wall, mat = a["CellData/wall"], a["CellData/material"]
    np.testing.assert_array_equal(np.bincount(wall), [res] * 4 + [1])
    np.testing.assert_array_equal(mat, np.array([0, 1, 1, 0, 1]).repeat([res] * 4 + [1]))
    sizes = np.array([len(c) for c in cells])
    assert set(sizes[wall == 0]) == {4} and set(sizes[wall == 1]) == {3}

    # cylinder: every vertex on the radius, axially within [0, height], both rims present
    s, r = _axial_radial(_wall_points(a, root, 0), walls[0].centre, tilted)
    np.testing.assert_allclose(r, 0.01, rtol=1e-12)
    assert s.min() == pytest.approx(0.0, abs=1e-15) and s.max() == pytest.approx(0.02)
    assert len(s) == 2 * res
    # disc: in the plane z = centre, radius <= R, the rim at R and the centre included
    x = _wall_points(a, root, 1)
    np.testing.assert_allclose(x[:, 2], 0.004, rtol=0, atol=1e-15)
    rho = np.hypot(x[:, 0], x[:, 1])
    assert rho.max() == pytest.approx(0.015) and rho.min() == 0.0
    assert np.all(rho <= 0.015 * (1 + 1e-12))
    # cones: radius linear in the axial coordinate, from bottom_radius to top_radius
    for i, (r0, r1, h) in ((2, (0.002, 0.01, 0.012)), (3, (0.0, 0.005, 0.01))):
        s, r = _axial_radial(_wall_points(a, root, i), walls[i].centre, walls[i].axis)
        assert s.min() == pytest.approx(0.0, abs=1e-15) and s.max() == pytest.approx(h)
        np.testing.assert_allclose(r, r0 + (r1 - r0) * s / h, rtol=1e-12, atol=1e-15)
    # a funnel with a zero bottom radius ends in one apex: triangles
    assert set(sizes[wall == 3]) == {3}
    # plane: a square of side plane_size in the plane, centred at its point
    (quad,) = [c for c, w in zip(cells, wall) if w == 4]
    q = a["Points/Points"][quad]
    n = np.array([0.0, 1.0, 1.0]) / np.sqrt(2.0)
    np.testing.assert_allclose((q - walls[4].point) @ n, 0.0, atol=1e-15)
    np.testing.assert_allclose(q.mean(axis=0), walls[4].point, atol=1e-15)
    edges = np.linalg.norm(np.roll(q, -1, axis=0) - q, axis=1)
    np.testing.assert_allclose(edges, 0.05, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(q[2] - q[0]), 0.05 * np.sqrt(2), rtol=1e-12)
    np.testing.assert_allclose(np.cross(q[1] - q[0], q[2] - q[1]) @ n, 0.05**2, rtol=1e-12)


def test_walls_input_errors(tmp_path):
    with pytest.raises(dem.DemInputError, match="plane_size"):
        dvtk.write_walls(tmp_path / "w", [dem.Plane((0, 0, 0), (0, 0, 1), "steel")])
    with pytest.raises(dem.DemInputError, match="resolution"):
        dvtk.write_walls(tmp_path / "w", [dem.Disc((0, 0, 0), 1.0, "steel")], resolution=2)
    root, a = read_vtp(dvtk.write_walls(tmp_path / "w", [dem.Disc((0, 0, 0), 1.0, "m")]))
    assert set(a["CellData/material"]) == {-1}  # no MaterialSet given
    root, a = read_vtp(dvtk.write_walls(tmp_path / "none", []))
    assert root.find("PolyData/Piece").get("NumberOfPolys") == "0"


def _read_pvd(path):
    root = ET.parse(path).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


class _FakeSim:
    """The attributes of a Simulation that VTKSeries reads (no numba compilation here)."""

    def __init__(self):
        self.p, self.materials = _particles()
        self.walls = (
            dem.Plane((0, 0, 0), (0, 0, 1), "steel"),
            dem.Cylinder((0, 0, 0), 1e-3, 2e-3, "glass"),
        )
        self.lo, self.hi = np.full(3, -2e-3), np.full(3, 2e-3)
        self.time = 0.0


def test_series_pvd(tmp_path):
    sim = _FakeSim()
    series = dvtk.VTKSeries(tmp_path / "out", "cup", resolution=8, every=2)
    times = []
    for call in range(5):  # callback: writes at calls 0, 2, 4
        sim.time = 1e-4 * call + 1e-7
        assert sim.time == 1e-4 * call + 1e-7
        assert series(sim) is False
        if call % 2 == 0:
            times.append(sim.time)
            sim.p.x[:, 2] += 1e-5  # the particles move between snapshots
            listed = _read_pvd(series.pvd_path)  # valid after every snapshot
            assert [t for t, _ in listed] == times
    out = tmp_path / "out"
    assert sorted(os.listdir(out)) == [
        "cup_particles.pvd",
        "cup_particles_000000.vtp",
        "cup_particles_000001.vtp",
        "cup_particles_000002.vtp",
        "cup_walls.vtp",
    ]
    listed = _read_pvd(series.pvd_path)
    assert [f for _, f in listed] == [f"cup_particles_{k:06d}.vtp" for k in range(3)]
    assert [t for t, _ in listed] == times  # exact: written with repr precision
    for t, f in listed:
        _, a = read_vtp(out / f)
        assert a["FieldData/TimeValue"].tolist() == [t]
        np.testing.assert_array_equal(a["PointData/radius"], sim.p.r)
    # walls once; the plane drawn at the domain's diagonal
    root, a = read_vtp(series.walls_path)
    np.testing.assert_array_equal(np.bincount(a["CellData/wall"]), [1, 8])
    plane = a["Points/Points"][:4]
    np.testing.assert_allclose(np.linalg.norm(plane[1] - plane[0]), 4e-3 * np.sqrt(3))


def test_write_series_and_crash_keeps_collection(tmp_path, monkeypatch):
    p, ms = _particles()
    series = dvtk.write_series(tmp_path, "run", [(0.0, p), (0.5, p)], materials=ms)
    before = open(series.pvd_path, "rb").read()
    assert _read_pvd(series.pvd_path) == [
        (0.0, "run_particles_000000.vtp"),
        (0.5, "run_particles_000001.vtp"),
    ]

    def crash(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(dvtk.VtkGroup, "addFile", crash)
    with pytest.raises(OSError):
        series.write(p, time=1.0)
    assert open(series.pvd_path, "rb").read() == before  # old collection intact
    assert not [f for f in os.listdir(tmp_path) if f.startswith(".")]  # temp removed
    with pytest.raises(dem.DemInputError):
        dvtk.VTKSeries(tmp_path, 'bad"name')


def test_series_resumes_its_collection(tmp_path):
    from dem.vtk import VTKSeries

    ms = dem.MaterialSet([dem.Material("m", 1e8, 0.3, 2500.0)], {("m", "m"): dem.Interaction()})
    p = dem.Particles.spheres([[0, 0, 0]], [1e-4], 0, ms)
    first = VTKSeries(tmp_path, "run")
    first.write(p, time=0.1)
    first.write(p, time=0.2)
    again = VTKSeries(tmp_path, "run", resume=True)
    assert [t for t, _ in again.entries] == [0.1, 0.2]
    again.write(p, time=0.3)
    fresh = VTKSeries(tmp_path, "run")
    assert fresh.entries == []
    text = (tmp_path / "run_particles.pvd").read_text()
    assert text.count("<DataSet") == 3
