"""VTK output for ParaView: particles, wall surfaces and time series.

Files written (VTK XML, float64 and int64 data kept exactly, raw appended binary):

* :func:`write_particles` -- the spheres as a PolyData of vertices (``.vtp``) with point data
  ``radius`` [m], ``diameter`` [m], ``velocity`` [m/s], ``angular_velocity`` [rad/s],
  ``speed`` [m/s], ``mass`` [kg], ``material`` (id into ``MaterialSet.materials``), ``id``
  (persistent particle id), and ``density`` [kg/m^3] when the materials are given.
* :func:`write_walls` -- the walls as a PolyData of polygons (``.vtp``): revolved walls (disc,
  cylinder, cone) meshed around their axis, planes as a finite square patch; cell data
  ``wall`` (index in the wall list) and ``material`` (id).
* :class:`VTKSeries` / :func:`write_series` -- numbered particle snapshots plus a ParaView
  collection ``<prefix>_particles.pvd`` that lists them with their simulated times, and the
  (static) walls once as ``<prefix>_walls.vtp``. The ``.pvd`` is rewritten atomically (temp
  file + :func:`os.replace`) after each snapshot, and so is every data file, so a crash or a
  reader polling the directory never sees a broken or half-written file.

Open in ParaView: *File > Open* ``<prefix>_particles.pvd`` (or a single ``.vtp``), *Apply*;
then *Filters > Glyph* with *Glyph Type* = Sphere, *Scale Array* = ``diameter``, *Scale
Factor* = 1 (the unit sphere source has diameter 1, so the glyphs are the particles' true
size) and *Glyph Mode* = All Points; colour by ``speed`` or ``material``. Open
``<prefix>_walls.vtp`` too (lower its opacity to see inside a cup). The time slider steps
through the snapshots at their simulated times.

Library: `pyevtk <https://github.com/pyscience-projects/pyevtk>`_ (pure Python, ~20 kB
wheel, depends on numpy only, released 2026). It writes the VTK XML formats, PolyData
(``.vtp``) included, with raw appended binary data in the arrays' own dtype, and ``.pvd``
collections (``VtkGroup``). Its high-level helpers only write ``.vtu`` and cannot write an
empty piece, so its low-level :class:`pyevtk.vtk.VtkFile` is used here. Rejected: ``vtk``
(the official bindings; a ~140 MB wheel, far too heavy for an output format), ``meshio``
(writes ``.vtu`` but no ``.vtp`` or ``.pvd``, pulls in ``rich``, no release since 2024-01,
and its reader fails on an empty mesh).
"""

import os
import re

import numpy as np
from pyevtk.vtk import VtkFile, VtkGroup, VtkPolyData

from .errors import DemInputError
from .walls import Plane

#: file names made from a series prefix may hold only these characters (they go into the XML
#: of the ``.pvd`` unescaped)
_SAFE_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")


# ------------------------------------------------------------------------------ writing
def _with_ext(path, ext):
    path = os.fspath(path)
    return path if path.endswith(ext) else path + ext


def _temp_base(final):
    """A temporary path in ``final``'s directory, without the extension that pyevtk appends
    (``base + ext`` is the temporary file)."""
    d, name = os.path.split(final)
    return os.path.join(d, f".{name}.{os.getpid()}.tmp")


def _atomic(final, ext, write):
    """Run ``write(base)`` (which creates ``base + ext``) on a temporary base, then move the
    file onto ``final``; the temporary file is removed if writing fails."""
    base = _temp_base(final)
    try:
        write(base)
        os.replace(base + ext, final)
    except BaseException:
        if os.path.exists(base + ext):
            os.remove(base + ext)
        raise
    return final


def _array(a, dtype, ncomp=1):
    a = np.ascontiguousarray(a, dtype=dtype)
    return a.reshape(-1, ncomp) if ncomp > 1 else a.reshape(-1)


def _polydata(
    base, points, verts=None, polys=None, point_data=None, cell_data=None, field_data=None
):
    """Write ``base.vtp``: ``points`` (n, 3); ``verts`` a flat index array (one vertex cell
    each); ``polys`` a pair (connectivity, offsets) with offsets the end of each polygon in
    the connectivity; data dicts map names to arrays of (n,) or (n, 3)."""
    points = _array(points, np.float64, 3)
    n = points.shape[0]
    nverts = 0 if verts is None else len(verts)
    npolys = 0 if polys is None else len(polys[1])
    w = VtkFile(base, VtkPolyData)
    blocks = []  # the appended arrays, in the order of their headers (offsets are sequential)

    def header(name, a, ntuples=None):
        ncomp = 1 if a.ndim == 1 else a.shape[1]
        if ntuples is None:
            w.addHeader(name, a.dtype.name, a.shape[0], ncomp)
        else:  # field data: VTK readers need NumberOfTuples
            w.xml.openElement("DataArray").addAttributes(
                Name=name,
                NumberOfComponents=ncomp,
                NumberOfTuples=ntuples,
                type=_VTK_TYPE[a.dtype.name],
                format="appended",
                offset=w.offset,
            )
            w.xml.closeElement()
            w.offset += a.size * a.itemsize + 8
        blocks.append(a.reshape(-1))

    def data(kind, arrays):
        if not arrays:
            return
        scal = next((k for k, a in arrays.items() if a.ndim == 1), None)
        vec = next((k for k, a in arrays.items() if a.ndim == 2), None)
        w.openData(kind, scalars=scal, vectors=vec)
        for k, a in arrays.items():
            header(k, a)
        w.closeData(kind)

    w.openGrid()
    if field_data:
        w.openData("Field")
        for k, a in field_data.items():
            header(k, a, ntuples=a.shape[0])
        w.closeData("Field")
    # strings: pyevtk's openPiece refuses all-zero counts given as integers (empty piece)
    w.openPiece(npoints=str(n), nverts=str(nverts), nlines="0", nstrips="0", npolys=str(npolys))
    data("Point", point_data)
    data("Cell", cell_data)
    w.openElement("Points")
    header("Points", points)
    w.closeElement("Points")
    for tag, cells in (
        ("Verts", None if verts is None else (verts, np.arange(1, nverts + 1))),
        ("Polys", polys),
    ):
        if cells is None:
            continue
        w.openElement(tag)
        header("connectivity", _array(cells[0], np.int64))
        header("offsets", _array(cells[1], np.int64))
        w.closeElement(tag)
    w.closePiece()
    w.closeGrid()
    for a in blocks:
        w.appendData(a)
    w.save()


_VTK_TYPE = {
    "float64": "Float64",
    "float32": "Float32",
    "int64": "Int64",
    "int32": "Int32",
    "uint8": "UInt8",
}


# ---------------------------------------------------------------------------- particles
def write_particles(path, particles, time=None, materials=None):
    """Write ``particles`` (:class:`~dem.particles.Particles`) to ``path`` (``.vtp``,
    appended if missing) as VTK PolyData vertices; returns the path written.

    Point data: ``radius`` and ``diameter`` [m], ``velocity`` [m/s] and
    ``angular_velocity`` [rad/s] (3-vectors), ``speed`` [m/s], ``mass`` [kg], ``material``
    (integer id into ``materials.materials``), ``id`` (persistent particle id); with
    ``materials`` (a :class:`~dem.materials.MaterialSet`) also ``density`` [kg/m^3]. With
    ``time`` [s] the file carries it as field data ``TimeValue`` (ParaView's time of a
    lone file); a time series is better opened through :class:`VTKSeries`' ``.pvd``.

    In ParaView: open the file, *Apply*, then *Filters > Glyph*, Glyph Type = Sphere,
    Scale Array = ``diameter``, Scale Factor = 1, Glyph Mode = All Points: each particle
    shows as a sphere of its true size. Colour by ``speed``, ``material``, ...
    """
    final = _with_ext(path, ".vtp")
    p = particles
    n = p.n
    r = _array(p.r, np.float64)
    v = _array(p.v, np.float64, 3)
    mat = _array(p.mat, np.int64)
    point_data = {
        "radius": r,
        "diameter": 2.0 * r,
        "velocity": v,
        "angular_velocity": _array(p.w, np.float64, 3),
        "speed": np.sqrt(np.einsum("ij,ij->i", v, v)),
        "mass": _array(p.m, np.float64),
        "material": mat,
        "id": _array(p.ids, np.int64),
    }
    if materials is not None:
        rho = np.array([m.density for m in materials.materials], dtype=np.float64)
        if n and (mat.min() < 0 or mat.max() >= rho.size):
            raise DemInputError(
                f"particle material ids {mat.min()}..{mat.max()} are not all "
                f"in the {rho.size} materials given"
            )
        point_data["density"] = rho[mat] if n else np.zeros(0)
    field = None if time is None else {"TimeValue": np.array([float(time)])}
    return _atomic(
        final,
        ".vtp",
        lambda base: _polydata(
            base, p.x, verts=np.arange(n), point_data=point_data, field_data=field
        ),
    )


# -------------------------------------------------------------------------------- walls
def _basis(a):
    """Unit vectors e1, e2 with (e1, e2, a) right-handed and orthonormal."""
    a = np.asarray(a, dtype=float)
    norm = np.linalg.norm(a)
    if a.shape != (3,) or not np.isfinite(norm) or norm == 0.0:
        raise DemInputError(f"wall axis/normal must be a non-zero 3-vector, got {a!r}")
    a = a / norm
    helper = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = np.cross(helper, a)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(a, e1), a


def revolved_mesh(wall, resolution=64):
    """Points (m, 3) and polygons (list of index lists) of a revolved wall: its meridian
    segment (s0, r0)-(s1, r1) (:meth:`~dem.walls._Revolved.segment`) turned about the axis
    through ``centre`` in ``resolution`` facets (quads; triangles where a radius is 0)."""
    if resolution < 3:
        raise DemInputError(f"resolution = {resolution!r} must be >= 3")
    s0, r0, s1, r1 = wall.segment()
    e1, e2, a = _basis(wall.axis)
    c = np.asarray(wall.centre, dtype=float)
    theta = 2.0 * np.pi * np.arange(resolution) / resolution
    ring_dir = np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2
    rings = []
    for s, r in ((s0, r0), (s1, r1)):
        rings.append((c + s * a)[None, :] if r == 0.0 else c + s * a + r * ring_dir)
    pts = np.concatenate(rings)
    n0 = len(rings[0])
    polys = []
    for k in range(resolution):
        k1 = (k + 1) % resolution
        bottom = [0, 0] if n0 == 1 else [k, k1]
        top = [n0, n0] if len(rings[1]) == 1 else [n0 + k, n0 + k1]
        quad = [bottom[0], bottom[1], top[1], top[0]]
        polys.append(list(dict.fromkeys(quad)))  # drop the repeated apex of a triangle
    return pts, polys


def plane_mesh(wall, plane_size):
    """The four corners (4, 3) of a square of side ``plane_size`` [m] in ``wall``'s plane,
    centred at its point, counter-clockwise about its normal."""
    if not plane_size > 0:
        raise DemInputError(f"plane_size = {plane_size!r} must be > 0 [m]")
    e1, e2, _ = _basis(wall.normal)
    h = 0.5 * float(plane_size)
    c = np.asarray(wall.point, dtype=float)
    return np.array([c + h * (i * e1 + j * e2) for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def write_walls(path, walls, resolution=64, plane_size=None, materials=None):
    """Write the surfaces of ``walls`` to ``path`` (``.vtp``, appended if missing) as VTK
    PolyData polygons; returns the path written.

    Disc, cylinder and cone are meshed with ``resolution`` facets around their axis; a
    :class:`~dem.walls.Plane` (infinite) is drawn as a square of side ``plane_size`` [m]
    centred at its point (required when there is a plane). Cell data: ``wall`` (index of
    the wall in ``walls``) and ``material`` (the wall material's id in ``materials``, a
    :class:`~dem.materials.MaterialSet`; -1 without it).
    """
    final = _with_ext(path, ".vtp")
    pts, conn, offsets, wall_idx, mat = [], [], [], [], []
    npts = 0
    for i, wall in enumerate(walls):
        if isinstance(wall, Plane):
            if plane_size is None:
                raise DemInputError(
                    "write_walls: a Plane needs plane_size [m] (the side of "
                    "the square drawn for it)"
                )
            p, polys = plane_mesh(wall, plane_size), [[0, 1, 2, 3]]
        else:
            p, polys = revolved_mesh(wall, resolution)
        m = -1 if materials is None else materials.index(wall.material)
        for poly in polys:
            conn.extend(npts + q for q in poly)
            offsets.append(len(conn))
            wall_idx.append(i)
            mat.append(m)
        pts.append(p)
        npts += len(p)
    points = np.concatenate(pts) if pts else np.zeros((0, 3))
    cell_data = {
        "wall": np.array(wall_idx, dtype=np.int64),
        "material": np.array(mat, dtype=np.int64),
    }
    return _atomic(
        final,
        ".vtp",
        lambda base: _polydata(
            base,
            points,
            polys=(np.array(conn, dtype=np.int64), np.array(offsets, dtype=np.int64)),
            cell_data=cell_data,
        ),
    )


# ------------------------------------------------------------------------------- series
def write_pvd(path, entries):
    """Write the ParaView collection ``path`` (``.pvd``) listing ``entries``, pairs of
    (time [s], file name relative to the ``.pvd``'s directory), atomically (temp file +
    :func:`os.replace`); returns the path."""
    final = _with_ext(path, ".pvd")
    root = os.path.dirname(final)

    def write(base):
        group = VtkGroup(base)
        try:
            for t, name in entries:
                if not _SAFE_NAME.match(os.path.basename(name)):
                    raise DemInputError(f"file name {name!r}: use only [A-Za-z0-9_.+-]")
                group.addFile(os.path.join(root, name), float(t))
        finally:
            group.save()

    return _atomic(final, ".pvd", write)


class VTKSeries:
    """Numbered VTK snapshots of a run and their ParaView collection.

    Each :meth:`write` adds ``<directory>/<prefix>_particles_<k>.vtp`` (k = 0, 1, ... as
    six digits) and rewrites ``<prefix>_particles.pvd`` atomically, so the collection on
    disk always lists complete snapshots with their simulated times. The walls (static in
    this engine) go once into ``<prefix>_walls.vtp``, at the first snapshot that has them.
    A series starts afresh: an existing collection of the same name is replaced.

    Use as ``Simulation.run``'s callback to write one snapshot per chunk::

        series = VTKSeries("out", "pour")
        sim.run(200_000, chunk=2_000, callback=series)   # a snapshot every 2000 steps

    Parameters
    ----------
    directory : path, created if missing.
    prefix : str
        File name prefix (letters, digits, ``_ . + -``).
    resolution : int
        Facets around the axis of each revolved wall.
    plane_size : float, optional
        Side [m] of the square drawn for each plane; default: the diagonal of the
        simulation's domain (a particles-only :meth:`write` with planes needs it given).
    every : int
        As a callback, write only every ``every``-th call.
    """

    def __init__(
        self, directory, prefix="dem", resolution=64, plane_size=None, every=1, resume=False
    ):
        if not _SAFE_NAME.match(prefix):
            raise DemInputError(f"prefix {prefix!r}: use only letters, digits and _ . + -")
        self.directory = os.fspath(directory)
        self.prefix = prefix
        self.resolution = int(resolution)
        self.plane_size = plane_size
        self.every = max(1, int(every))
        self.entries = []  # (time, file name)
        self.walls_path = None
        self._calls = 0
        os.makedirs(self.directory, exist_ok=True)
        if resume:
            self._continue_collection()

    def _continue_collection(self):
        """Take up the snapshots an existing collection lists (a resumed run continues its
        series instead of replacing it)."""
        import xml.etree.ElementTree as ET

        if not os.path.exists(self.pvd_path):
            return
        try:
            root = ET.parse(self.pvd_path).getroot()
        except ET.ParseError as exc:
            raise DemInputError(f"{self.pvd_path}: not a readable collection ({exc})") from None
        for ds in root.iter("DataSet"):
            name = os.path.basename(ds.get("file", ""))
            if os.path.exists(os.path.join(self.directory, name)):
                self.entries.append((float(ds.get("timestep", 0.0)), name))
        walls = os.path.join(self.directory, f"{self.prefix}_walls.vtp")
        if os.path.exists(walls):
            self.walls_path = walls

    @property
    def pvd_path(self):
        return os.path.join(self.directory, f"{self.prefix}_particles.pvd")

    def write(self, state, time=None, walls=None, materials=None):
        """Add a snapshot of ``state``, a :class:`~dem.simulation.Simulation` (its
        particles, time, walls and materials) or a :class:`~dem.particles.Particles` (with
        ``time`` [s], default the snapshot number, and optional ``walls``, ``materials``).
        Returns the snapshot's path."""
        particles = getattr(state, "p", state)
        if time is None:
            time = getattr(state, "time", len(self.entries))
        walls = getattr(state, "walls", ()) if walls is None else walls
        materials = getattr(state, "materials", None) if materials is None else materials
        if walls and self.walls_path is None:
            size = self.plane_size
            if size is None and hasattr(state, "lo"):
                size = float(np.linalg.norm(np.asarray(state.hi) - np.asarray(state.lo)))
            self.walls_path = write_walls(
                os.path.join(self.directory, f"{self.prefix}_walls.vtp"),
                walls,
                self.resolution,
                size,
                materials,
            )
        name = f"{self.prefix}_particles_{len(self.entries):06d}.vtp"
        path = write_particles(os.path.join(self.directory, name), particles, time, materials)
        self.entries.append((float(time), name))
        write_pvd(self.pvd_path, self.entries)
        return path

    def __call__(self, sim):
        """``Simulation.run`` callback: a snapshot every ``every``-th call; never stops the
        run."""
        if self._calls % self.every == 0:
            self.write(sim)
        self._calls += 1
        return False


def write_series(directory, prefix, snapshots, walls=(), materials=None, **options):
    """Write ``snapshots``, an iterable of (time [s], Particles) pairs, as a
    :class:`VTKSeries` (``options`` go to it) with ``walls``; returns the series (its
    ``pvd_path`` is the collection to open in ParaView)."""
    series = VTKSeries(directory, prefix, **options)
    for t, particles in snapshots:
        series.write(particles, time=t, walls=walls, materials=materials)
    return series
