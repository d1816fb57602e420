"""Runs never hand back a wrong answer: a run folder is resumed only under the inputs that
made it, an interrupt checkpoints and resumes to the same result, broken files are refused
with one line, and a measurement that is not what its name says is flagged."""

import json
import math
import os
import signal
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from dem.cli import main, scene_options
from dem.errors import DemInputError
from dem.scenes import BulkDensity, BulkDensityConfig, Interrupted, Phases
from dem.scenes.inputs import input_key, input_record
from dem.scenes.measure import cup_status, heap_profile, heap_status
from dem.scenes.storage import load_checkpoint, save_checkpoint

# a tiny cup (~6 particles wide) that runs in seconds
TINY = dict(
    scale=0.2, coarse_graining=2.0, feed_rate=2e-3, max_time=0.3, chunk=1000, settle_speed=0.05
)
TINY_SET = [f"--set={k}={v}" for k, v in TINY.items()]


def cup(**kw):
    return BulkDensity(BulkDensityConfig(**{**dict(mu_r=0.05, w_jkr=5e-4, seed=3), **TINY, **kw}))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """One uninterrupted tiny run: the reference result."""
    out = tmp_path_factory.mktemp("full")
    return out, cup().run(out, progress=False)


# --------------------------------------------------------------------------- the key
def test_key_covers_every_input_and_only_inputs():
    base = cup()
    assert cup().key() == base.key()
    for change in (
        dict(mu_r=0.06),
        dict(w_jkr=6e-4),
        dict(seed=4),
        dict(cohesion="jkr"),
        dict(rolling="epsd"),
        dict(chunk=999),
        dict(overfill=1.4),
        dict(e_scale=2e-3),
    ):
        assert cup(**change).key() != base.key(), change
    # output-only settings do not change the result, so not the key either
    assert cup(checkpoint_every=5.0, vtk_every=0.01).key() == base.key()
    # the powder is part of the record, not just its name
    cfg = cup().config
    other = replace(cfg, powder=replace(cfg.powder, mu_s=0.3))
    assert input_key(input_record("bulk-density", other)) != base.key()


# --------------------------------------------------------------------------- resume
def test_mismatched_folder_is_refused_finished_or_half_done(tmp_path, finished):
    out, _ = finished
    with pytest.raises(DemInputError, match=r"mu_r 0.05 -> 0.06.*--fresh.*--out"):
        cup(mu_r=0.06).run(out, progress=False)
    half = tmp_path / "half"
    with pytest.raises(Interrupted):
        cup().run(half, progress=False, stop_after_chunks=2)
    with pytest.raises(DemInputError, match=r"w_jkr 0.0005 -> 0.0007"):
        cup(w_jkr=7e-4).run(half, progress=False)


def test_cli_refuses_a_folder_of_other_inputs_in_one_line(tmp_path, finished, capsys):
    out, _ = finished
    argv = [
        "run",
        "bulk-density",
        "--mu-r",
        "0.2",
        "--w-jkr",
        "5e-4",
        "--seed",
        "3",
        "--out",
        str(out),
        "--no-progress",
    ] + TINY_SET
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "mu_r 0.05 -> 0.2" in err and "--fresh" in err


def test_matching_inputs_resume_to_the_bitwise_identical_result(tmp_path, finished):
    _, full = finished
    with pytest.raises(Interrupted):
        cup().run(tmp_path, progress=False, stop_after_chunks=5)
    assert (tmp_path / "checkpoint.npz").exists()
    resumed = cup().run(tmp_path, progress=False)
    for key in ("steps", "particles_inserted", "particles_left", "key", "status"):
        assert resumed[key] == full[key]
    assert resumed["result"] == full["result"]
    # a finished folder hands back its record without running again
    again = cup().run(tmp_path, progress=False)
    assert again["result"] == full["result"] and again["wall_time_s"] == resumed["wall_time_s"]


def test_sigint_checkpoints_and_the_run_resumes_to_the_same_result(tmp_path, finished):
    _, full = finished
    scene = cup()
    pour = scene.phases["pour"]
    calls = []

    def pour_then_interrupt(sim, state, rng):
        calls.append(1)
        if len(calls) == 4:
            os.kill(os.getpid(), signal.SIGINT)  # as Ctrl-C would, mid-run
        pour.step(sim, state, rng)

    # the same phase list with the pour's step wrapped
    scene.phases = Phases([replace(pour, step=pour_then_interrupt), scene.phases["settle"]])
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN under `nohup ... &`, else Python's
    with pytest.raises(Interrupted, match="SIGINT.*checkpoint written.*resume") as info:
        scene.run(tmp_path, progress=False)
    assert info.value.signal == "SIGINT"
    assert signal.getsignal(signal.SIGINT) is before  # restored
    assert (tmp_path / "checkpoint.npz").exists() and not (tmp_path / "result.json").exists()
    resumed = cup().run(tmp_path, progress=False)
    assert resumed["result"] == full["result"] and resumed["steps"] == full["steps"]


def test_sigterm_to_the_cli_exits_with_a_one_line_message_and_a_checkpoint(tmp_path):
    """The real command in a subprocess: SIGTERM once the kernels are ready."""
    code = (
        "import sys, dem.simulation; dem.simulation.SPECIALISE = False; "
        "from dem.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    never_settles = [a for a in TINY_SET if "max_time" not in a and "settle_speed" not in a]
    argv = [
        sys.executable,
        "-c",
        code,
        "run",
        "bulk-density",
        "--out",
        str(tmp_path),
        "--mu-r",
        "0.05",
        "--w-jkr",
        "5e-4",
        "--seed",
        "3",
        *never_settles,
        "--set=max_time=5",
        "--set=settle_speed=1e-9",
    ]  # still running when signalled
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:
        if "kernels ready" in line:
            break
    proc.send_signal(signal.SIGTERM)
    err = proc.stderr.read()
    assert proc.wait(timeout=120) == 143
    last = err.strip().splitlines()[-1]
    assert last.startswith("dem: interrupted: SIGTERM") and "resume" in last
    assert "Traceback" not in err
    assert (tmp_path / "checkpoint.npz").exists()


# --------------------------------------------------------------------------- broken files
@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_a_broken_checkpoint_says_use_fresh(tmp_path, capsys, damage):
    argv = [
        "run",
        "bulk-density",
        "--out",
        str(tmp_path),
        "--no-progress",
        "--seed",
        "3",
        "--mu-r",
        "0.05",
        "--w-jkr",
        "5e-4",
    ] + TINY_SET
    with pytest.raises(Interrupted):
        cup().run(tmp_path, progress=False, stop_after_chunks=2)
    ck = tmp_path / "checkpoint.npz"
    data = ck.read_bytes()
    ck.write_bytes(data[: len(data) // 3] if damage == "truncate" else b"not a zip" * 100)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "unreadable checkpoint" in err and "--fresh" in err and err.count("\n") == 0
    assert main(argv + ["--fresh"]) == 0


def test_a_folder_without_input_record_is_not_resumed(tmp_path):
    with pytest.raises(Interrupted):
        cup().run(tmp_path, progress=False, stop_after_chunks=2)
    (tmp_path / "inputs.json").unlink()
    with pytest.raises(DemInputError, match="no input record"):
        cup().run(tmp_path, progress=False)


def test_an_unreadable_input_record_is_refused(tmp_path):
    (tmp_path / "inputs.json").write_text("{not json")
    with pytest.raises(DemInputError, match="unreadable input record.*--fresh"):
        cup().run(tmp_path, progress=False)


@pytest.mark.parametrize("where", ["file", "under_file"])
def test_out_that_is_not_a_writable_folder(tmp_path, capsys, where):
    f = tmp_path / "a_file"
    f.write_text("x")
    out = f if where == "file" else f / "sub"
    assert main(["run", "bulk-density", "--out", str(out), "--no-progress"] + TINY_SET) == 2
    err = capsys.readouterr().err.strip()
    assert "--out" in err and err.count("\n") == 0


def test_no_empty_folder_is_left_by_an_input_error(tmp_path):
    out = tmp_path / "new"
    assert main(["run", "repose", "--dt-fraction", "2", "--out", str(out), "--no-progress"]) == 2
    assert not out.exists()


# --------------------------------------------------------------------------- --quick, --set
def test_quick_sets_defaults_and_explicit_flags_win():
    opts = scene_options("bulk-density", quick=True, given=dict(scale=0.25, mu_r=None))
    assert opts["scale"] == 0.25 and opts["coarse_graining"] == 2.0
    opts = scene_options("repose", quick=True, settings=["coarse_graining=1.5"])
    assert opts["coarse_graining"] == 1.5 and opts["table_diameter"] == 1.4e-3
    with pytest.raises(DemInputError, match="give it once"):
        scene_options("repose", given=dict(mu_r=0.1), settings=["mu_r=0.2"])


def test_header_shows_the_values_the_run_uses(tmp_path, capsys):
    assert (
        main(
            [
                "run",
                "bulk-density",
                "--set",
                "mu_r=0.2",
                "--w-jkr",
                "5e-4",
                "--out",
                str(tmp_path),
                "--no-progress",
                "--seed",
                "3",
            ]
            + TINY_SET
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "mu_r = 0.2," in out
    rec = json.loads((tmp_path / "result.json").read_text())
    assert rec["inputs"]["mu_r"] == 0.2


@pytest.mark.parametrize("scene", ["repose", "bulk-density"])
def test_help_shows_defaults_with_units(capsys, scene):
    with pytest.raises(SystemExit):
        main(["run", scene, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "JKR surface energy [J/m^2] (default: 0.001)" in text
    assert "--quick sets these defaults (explicit flags win)" in text


def test_a_flag_and_set_make_the_same_run(finished, capsys):
    """``--overfill 1.3`` (a field's own flag) and ``--set overfill=1.3`` are one input: the
    finished folder is handed back, not refused."""
    out, full = finished
    argv = [
        "run",
        "bulk-density",
        "--mu-r",
        "0.05",
        "--w-jkr",
        "5e-4",
        "--seed",
        "3",
        "--out",
        str(out),
        "--no-progress",
        "--json",
        "--overfill",
        "1.3",
        "--scale",
        "0.2",
        "--coarse-graining",
        "2",
        "--feed-rate",
        "2e-3",
        "--max-time",
        "0.3",
        "--chunk",
        "1000",
        "--settle-speed",
        "0.05",
    ]
    assert main(argv) == 0
    rec = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rec["key"] == full["key"] and rec["result"] == full["result"]


def test_a_checkpoint_in_an_unknown_phase_is_refused(tmp_path):
    with pytest.raises(Interrupted):
        cup().run(tmp_path, progress=False, stop_after_chunks=2)
    ck = tmp_path / "checkpoint.npz"
    sim, state = load_checkpoint(ck)
    rng = np.random.default_rng()
    rng.bit_generator.state = state.pop("rng")
    save_checkpoint(ck, sim, dict(state, phase="sift"), rng, "bulk-density")
    with pytest.raises(DemInputError, match=r"phase 'sift'.*pour, settle.*--fresh"):
        cup().run(tmp_path, progress=False)


# --------------------------------------------------------------------------- validity
def _heap(shape, n=20000, seed=0):
    """Spheres of 10 um filling a built shape on a 1 mm table: ``cone`` (35 deg), ``mesa``
    (a flat slab), ``column`` (a narrow 2.5 mm tower on a thin layer)."""
    rng = np.random.default_rng(seed)
    R, r = 1e-3, 10e-6
    rho = np.sqrt(rng.uniform(0, 1, n)) * R
    phi = rng.uniform(0, 2 * np.pi, n)
    if shape == "cone":
        zmax = (R - rho) * math.tan(math.radians(35))
    elif shape == "mesa":
        zmax = np.full(n, 0.3e-3)
    else:
        zmax = np.where(rho < 0.15e-3, 2.5e-3, 0.04e-3)
    z = zmax * rng.uniform(0, 1, n) ** 0.05
    x = np.c_[rho * np.cos(phi), rho * np.sin(phi), z + r]
    return heap_profile(x, np.full(n, r), (0, 0), R, 0.0)


def test_a_true_cone_passes_and_a_column_and_a_mesa_are_flagged():
    assert heap_status(_heap("cone"), orifice_z=2e-3) == ("ok", "")
    status, reason = heap_status(_heap("column"), orifice_z=2e-3)
    assert status == "column" and "orifice" in reason
    status, reason = heap_status(_heap("mesa"), orifice_z=2e-3)
    assert status == "mesa" and "flat top" in reason
    # the cone's numbers would pass, but the powder stood in the orifice
    assert heap_status(_heap("cone"), orifice_z=2e-3, reached_orifice=True)[0] == "column"


def test_sectors_that_disagree_are_flagged():
    prof = _heap("cone")
    prof = dict(prof, angles_deg=[10, 60, 12, 58, 11, 61, 13, 59], mean_deg=35.5, std_deg=26.0)
    assert heap_status(prof, orifice_z=2e-3)[0] == "irregular"


def test_cup_checks():
    assert cup_status("cup full", 40) == ("ok", "")
    assert cup_status("pile reached the feeder", 40)[0] == "feeder_blocked"
    assert cup_status("fed mass reached", 0)[0] == "not_full"


def test_a_run_record_carries_its_status(finished):
    _, rec = finished
    assert rec["status"] in ("ok", "feeder_blocked", "not_full")
    assert rec["result"]["status"] == rec["status"]
    assert rec["key"] == cup().key()
