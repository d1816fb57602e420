"""Scenes on several MPI ranks (``--np N``, ``ranks``; :mod:`dem_lammps.scene_ranks`).

The refusals need neither LAMMPS nor MPI; the runs are skipped where the ``lammps`` module
does not load or no ``mpiexec`` is found. The runs use the tiny cup of
``tests/test_lammps_scenes.py`` at scale 0.15 (about 100 particles, a few seconds serial).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from dem.cli import main, scene_options
from dem.scenes import QUICK, BulkDensity, BulkDensityConfig, Interrupted
from dem.scenes.inputs import input_record


def _lammps_loads() -> bool:
    try:
        from dem_lammps.mpi import load_lammps

        load_lammps()
    except (ImportError, OSError):
        return False
    return True


def _mpiexec() -> str | None:
    from dem_lammps.errors import MpiNotFoundError
    from dem_lammps.mpi import find_mpiexec

    try:
        return find_mpiexec()
    except MpiNotFoundError:
        return None


needs_lammps = pytest.mark.skipif(not _lammps_loads(), reason="lammps does not load")
needs_mpi = pytest.mark.skipif(
    not (_lammps_loads() and _mpiexec()), reason="lammps or mpiexec missing"
)

LIKE_LAMMPS = dict(cohesion="jkr-fmin-thornton", damping="viscoelastic", rolling="epsd")
CUP = dict(QUICK["bulk-density"], scale=0.15, mu_r=0.15, w_jkr=2.5e-4, seed=1, **LIKE_LAMMPS)
ROOT = Path(__file__).resolve().parents[1]


def cup(**kw) -> BulkDensity:
    return BulkDensity(BulkDensityConfig(**dict(CUP, backend="lammps", **kw)))


def test_np_without_backend_lammps_names_both_flags(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["run", "bulk-density", "--quick", "--np", "2", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "--np 2" in err and "--backend lammps" in err
    assert not out.exists()  # refused before anything is written


@pytest.mark.parametrize("n", ["0", "-3"])
def test_np_below_one_is_refused(tmp_path, capsys, n):
    out = tmp_path / "run"
    argv = ["run", "bulk-density", "--quick", "--backend", "lammps", "--np", n, "--out", str(out)]
    assert main(argv) == 2
    assert f"--np {n}" in capsys.readouterr().err and not out.exists()


def test_ranks_are_recorded_only_when_not_one():
    one, two = cup(), cup(ranks=2)
    assert "ranks" not in input_record(one.name, one.config)
    assert input_record(two.name, two.config)["ranks"] == "2.0"  # canonical: repr(float)
    assert one.key() != two.key()  # a run on 2 ranks is another run
    # the flag --np is the setting ranks: --set ranks=2 gives the same
    assert scene_options("bulk-density", True, {}, ["ranks=2"])["ranks"] == 2


@needs_lammps
def test_missing_mpiexec_is_refused_before_anything_is_written(tmp_path, monkeypatch, capsys):
    import dem_lammps.mpi as mpi

    monkeypatch.delenv("PIDIM_MPIEXEC", raising=False)
    monkeypatch.delenv("PIDIM_SCENE_RANKS", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # no mpiexec on it
    monkeypatch.setattr(mpi, "_env_prefixes", lambda: [tmp_path])
    out = tmp_path / "run"
    argv = ["run", "bulk-density", "--quick", "--backend", "lammps", "--np", "2"]
    argv += ["--cohesion", "jkr-fmin-thornton", "--damping", "viscoelastic", "--out", str(out)]
    assert main(argv + ["--rolling", "epsd"]) == 4
    err = capsys.readouterr().err
    assert "no mpiexec found" in err and "PIDIM_MPIEXEC" in err
    assert not out.exists()


#: run on 2 ranks by the next test: the ctypes MPI calls, the backend's agreement, and a
#: launch on 2 ranks of a scene that asks for 1
ON_TWO_RANKS = """
import sys
from dem_lammps import mpi
mpi.mpi_init()
r = mpi.world_rank()
from dem.scenes import QUICK, BulkDensity, BulkDensityConfig
from dem_lammps.errors import LammpsRunError
from dem_lammps.scene_backend import LammpsBackend
be = LammpsBackend()
be.size = 2
agreed = be.agree(r == 0, "SIGTERM" if r == 1 else None)
scene = BulkDensity(BulkDensityConfig(**CUP, backend="lammps"))
try:
    LammpsBackend().attach(scene, scene.build())
    refused = "attached"
except LammpsRunError as exc:
    refused = str(exc)
line = f"{r} {mpi.world_size()} {mpi.agree_max([r, 7 - r])} {agreed} {refused}"
open(f"{sys.argv[1]}/rank{r}.txt", "w").write(line)  # the ranks' stdout interleaves
mpi.mpi_finalize()
"""


@needs_mpi
def test_two_ranks_agree_and_a_launch_of_another_count_is_refused(tmp_path):
    """On 2 ranks: rank, size and the element-wise max (MPICH's handles through ctypes);
    a checkpoint due on rank 0 and SIGTERM on rank 1 are both ranks' decision; LAMMPS on 2
    ranks for a scene of ranks = 1 (``mpiexec -n 2 dem run`` without ``--np``) is refused
    on every rank, naming --np."""
    from dem_lammps.mpi import mpi_environment

    code = f"CUP = {CUP!r}\n" + ON_TWO_RANKS
    env = dict(mpi_environment(), PYTHONPATH=str(ROOT), NUMBA_NUM_THREADS="1")
    env.pop("PIDIM_SCENE_RANKS", None)
    proc = subprocess.run(
        [_mpiexec(), "-n", "2", sys.executable, "-c", code, str(tmp_path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [(tmp_path / f"rank{r}.txt").read_text() for r in (0, 1)]
    assert [ln.split(" (True")[0] for ln in lines] == ["0 2 [1, 7]", "1 2 [1, 7]"], lines
    for ln in lines:
        assert "(True, 'SIGTERM')" in ln
        assert "runs on 2 MPI ranks but the scene asks for 1" in ln and "--np" in ln


@needs_mpi
def test_a_cup_on_two_ranks_is_the_serial_cup_to_chaos(tmp_path):
    """The tiny cup on 2 ranks: the record says 2 ranks and LAMMPS, only rank 0's files are
    in the folder, and rho_s is within 6 % of the serial run's (not bitwise: the ranks sum
    the forces in another order and the trajectories part after about 40 chunks, as a
    serial run without LAMMPS's atom sorting does; measured 1193 against 1207 kg/m^3,
    seed 1; 6 % is about twice the seed-to-seed spread at this size)."""
    serial = cup().run(tmp_path / "serial", progress=False)
    two = cup(ranks=2).run(tmp_path / "two", progress=False)
    for rec in (serial, two):
        assert rec["status"] == "ok", rec["status_reason"]
    assert two["ranks"] == two["backend_info"]["ranks"] == two["inputs"]["ranks"] == 2
    assert serial["ranks"] == serial["backend_info"]["ranks"] == 1
    assert two["backend"] == "lammps" and two["engine"].endswith(two["lammps_version"])
    assert two["particles_left"] == two["particles_inserted"] - two["particles_removed"]
    assert two["backend_info"]["cost"]["lost"] == 0
    assert sorted(os.listdir(tmp_path / "two")) == sorted(os.listdir(tmp_path / "serial"))
    rho = [rec["result"]["bulk_density_kg_m3"] for rec in (serial, two)]
    assert rho[1] == pytest.approx(rho[0], rel=0.06), rho


@needs_mpi
def test_a_run_on_two_ranks_stops_and_resumes_from_its_checkpoint(tmp_path):
    """Stopped after 40 chunks, the ranks checkpoint together (LAMMPS's restart file written
    collectively) and the caller gets rank 0's Interrupted; run again, the 2 ranks restore
    the restart file and finish."""
    out = tmp_path / "run"
    with pytest.raises(Interrupted, match="stopped after 40 chunks"):
        cup(ranks=2).run(out, progress=False, stop_after_chunks=40)
    assert (out / "checkpoint.npz.lammps").exists() and not (out / "ranks-error.json").exists()
    rec = cup(ranks=2).run(out, progress=False)
    assert rec["status"] == "ok" and rec["ranks"] == 2
    assert rec["backend_info"]["cost"]["restored"] == 1
    assert rec["result"]["bulk_density_kg_m3"] > 0
