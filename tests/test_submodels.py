"""The registry of contact sub-models: every row names an analytic test that exists; the
contact model keeps the records of earlier versions; history layout and checkpoints."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dem
from dem.kernels import ids, registry
from dem.models import COHESION, REGISTRY
from tests.dem_cases import R, e_star, mass, materials, sphere_on_floor

ROOT = Path(__file__).resolve().parents[1]


def test_every_submodel_names_an_analytic_test_that_is_collected():
    """Walks the registry: each row's ``test`` must be a test pytest collects (a
    parametrised test by its full id, e.g. ``...[thornton]``, or by its function)."""
    rows = list(REGISTRY.values())
    assert rows and all(r.test.startswith("tests/") and "::" in r.test for r in rows), [
        f"{r.slot}/{r.keyword}: {r.test!r}" for r in rows if "::" not in r.test
    ]
    files = sorted({r.test.split("::")[0] for r in rows})
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *files],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    collected = {line.strip() for line in out.stdout.splitlines() if "::" in line}
    missing = [
        f"{r.slot}/{r.keyword}: {r.test}"
        for r in rows
        if r.test not in collected and not any(c.startswith(r.test + "[") for c in collected)
    ]
    assert not missing, f"sub-models without a collected analytic test: {missing}"


def test_every_slot_has_rows_with_ids_that_fit_the_code():
    for slot in registry.SLOTS:
        rows = registry.ROWS[slot]
        assert rows and [r.id for r in rows] == list(range(len(rows)))
        assert len(rows) <= ids.SLOT_MASK + 1
        assert all(r.keyword != "none" or r.id == ids.NONE for r in rows)
    # every combination has its own code, and the code decodes to its rows
    seen = set()
    for m in _all_models():
        code = ids.encode(*m.ids, ids.WALL_PLANE | ids.WALL_REVOLVED)
        assert code not in seen
        seen.add(code)
        assert [registry.row_of(s, code).keyword for s in registry.SLOTS] == [
            getattr(m, s) for s in registry.SLOTS
        ]


def _all_models():
    import itertools

    keys = [[k for s, k in REGISTRY if s == slot] for slot in registry.SLOTS]
    out = set()
    for combo in itertools.product(*keys):
        m = dem.ContactModel(**dict(zip(registry.SLOTS, combo)))
        out.add(m)
    return sorted(out, key=repr)


# the records of format dem-inputs-1 (dem.scenes.inputs), written by ContactModel.to_dict
# before the registry: {"normal": "hertz", ..., "cohesion": ...}
LEGACY = [
    dict(
        normal="hertz",
        damping="tsuji",
        tangential="mindlin",
        cohesion="jkr-thornton",
        rolling="cdt",
    ),
    dict(normal="hertz", damping="tsuji", tangential="mindlin", cohesion="jkr", rolling="epsd"),
    dict(
        normal="hertz",
        damping="none",
        tangential="none",
        cohesion="jkr-overlap",
        rolling="relative",
    ),
    dict(normal="hertz", damping="tsuji", tangential="mindlin", cohesion="none", rolling="none"),
]


@pytest.mark.parametrize("record", LEGACY)
def test_earlier_records_are_read_and_written_unchanged(record):
    m = dem.ContactModel(**record)
    assert m.to_dict() == record and list(m.to_dict()) == list(record)
    assert dem.ContactModel(**{k: v for k, v in record.items() if k != "normal"}) == m
    assert m.cohesion == record["cohesion"]


def test_default_model_and_scene_keywords_map_onto_the_slots():
    m = dem.ContactModel()
    assert (m.normal, m.damping, m.tangential, m.friction_load, m.rolling) == (
        "jkr",
        "tsuji",
        "mindlin",
        "thornton",
        "cdt",
    )
    assert m.to_dict() == LEGACY[0]
    for key, (normal, load) in COHESION.items():
        c = dem.ContactModel(cohesion=key, rolling="epsd")
        assert c.normal == normal and (load is None or c.friction_load == load)
    assert dem.ContactModel(cohesion="jkr") == dem.ContactModel(normal="jkr", friction_load="net")
    # positional form of earlier versions: normal, damping, tangential, cohesion, rolling
    assert dem.ContactModel("hertz", "none", "none", "none", "none") == dem.ContactModel(
        normal="hertz", damping="none", tangential="none", rolling="none"
    )


def test_every_model_round_trips_through_its_record():
    for m in _all_models():
        assert dem.ContactModel(**m.to_dict()) == m
    # without adhesion every friction load is |F_n|: stored as "net"
    assert dem.ContactModel(normal="hertz", friction_load="overlap").friction_load == "net"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(cohesion="glue"), r"cohesion model 'glue' is unknown; allowed: \['jkr', "),
        (
            dict(normal="dmt"),
            r"normal model 'dmt' is unknown; allowed: \['hertz', 'jkr', 'jkr-fmin'\]",
        ),
        (dict(friction_load="half"), r"friction_load model 'half' is unknown"),
        (dict(cohesion="none", normal="jkr"), r"cohesion='none' sets normal='hertz'; got normal"),
        (
            dict(cohesion="jkr", friction_load="thornton"),
            r"cohesion='jkr' sets friction_load='net'; got friction_load='thornton'",
        ),
    ],
)
def test_bad_model_keywords_name_the_slot(kwargs, message):
    with pytest.raises(dem.DemInputError, match=message):
        dem.ContactModel(**kwargs)


def test_reduction_follows_each_rows_inactive_rule():
    full = dem.ContactModel(rolling="epsd", friction_load="overlap")
    i = dem.Interaction(mu_s=0.3, mu_r=0.1, c_res=0.5, w_jkr=1e-3)
    assert full.reduced_to([i]) == full
    assert full.reduced_to([dem.Interaction(mu_s=0.3, mu_r=0.1, c_res=0.5)]) == dem.ContactModel(
        normal="hertz", rolling="epsd"
    )
    assert full.reduced_to([dem.Interaction()]) == dem.ContactModel(
        "hertz", "none", "none", "none", "none"
    )
    # one pair that uses a model keeps it for all
    assert full.reduced_to([dem.Interaction(), i]) == full


def test_history_layout_keeps_the_checkpoint_columns():
    """Mindlin's spring 0:3, then the JKR warm start, then EPSD's rolling angle (the layout
    of dem-checkpoint-1); the twist angle of a later slot after them all."""
    m = dem.ContactModel(rolling="epsd")
    assert m.history_size == 7
    assert m.history_offsets() == dict(
        tangential=0, normal=3, rolling=4, damping=7, friction_load=7, twisting=7
    )
    assert dem.ContactModel(rolling="epsd", twisting="marshall").history_size == 8
    assert dem.ContactModel(tangential="none", rolling="epsd").history_offsets()["rolling"] == 1


def test_checkpoint_without_the_jkr_column_loads(tmp_path):
    """A checkpoint from before the JKR warm start (no column for it) gets the column
    inserted, empty, and runs on."""
    ms = materials(mu_s=0.3, mu_r=0.05, c_res=0.5, w_jkr=1e-3)
    sim = sphere_on_floor(ms, v=(0.01, 0, 0), model=dem.ContactModel(rolling="epsd"))
    sim.run(200)
    sim.save(tmp_path / "new.npz")
    z = dict(np.load(tmp_path / "new.npz"))
    at = sim.model.history_offsets()["normal"]
    assert z["whist"].shape[-1] == 7 and z["whist"][0, 0, at] > 0
    z["whist"] = np.delete(z["whist"], at, axis=-1)
    z["nl_hist"] = np.delete(z["nl_hist"], at, axis=-1)
    np.savez(tmp_path / "old.npz", **z)
    old = dem.Simulation.load(tmp_path / "old.npz")
    assert old._whist.shape[-1] == 7 and old._whist[0, 0, at] == 0.0
    assert np.array_equal(np.delete(old._whist, at, axis=-1), z["whist"])
    old.run(200)
    assert old.wall_contacts() == 1 and old._whist[0, 0, at] > 0
    z["whist"] = z["whist"][..., :2]
    np.savez(tmp_path / "bad.npz", **z)
    with pytest.raises(dem.DemInputError, match="history columns"):
        dem.Simulation.load(tmp_path / "bad.npz")


def _viscoelastic_rebound(eta0, v0):
    """Rebound ratio of a Hertz sphere-wall impact with F_d = -eta0 a m* v_n, a = sqrt(r*
    delta): m delta'' = -4/3 E* sqrt(r*) delta^(3/2) - eta0 sqrt(r* delta) m delta', from
    delta = 0, delta' = v0 to the separation, by scipy (DOP853, rtol 1e-11)."""
    from scipy.integrate import solve_ivp

    k, m = 4 / 3 * e_star() * np.sqrt(R), mass()

    def rhs(t, y):
        d = max(y[0], 0.0)
        return [y[1], -(k * d**1.5 + eta0 * np.sqrt(R * d) * m * y[1]) / m]

    def apart(t, y):
        return y[0]

    apart.terminal, apart.direction = True, -1
    tc = dem.hertz_contact_time(R, m, e_star(), v0)
    sol = solve_ivp(
        rhs,
        (0, 5 * tc),
        [0.0, v0],
        method="DOP853",
        rtol=1e-11,
        atol=1e-16,
        events=apart,
        first_step=1e-6 * tc,
    )
    return -sol.y_events[0][0][1] / v0


@pytest.mark.parametrize("eta0, v0", [(3e10, 0.05), (3e10, 2.0), (1e11, 0.5)])
def test_viscoelastic_restitution_matches_the_ode(eta0, v0):
    """LAMMPS's viscoelastic damping on a normal Hertz impact: the engine's rebound ratio at
    dt = T_c/2000 against the ODE (independent of the engine), measured within 7e-5; unlike
    Tsuji's it falls with the impact speed (e = 0.80, 0.62 at eta0 = 3e10 1/(m s), 0.05 and
    2 m/s)."""
    ms = materials(eta_n0=eta0)
    tc = dem.hertz_contact_time(R, mass(), e_star(), v0)
    sim = sphere_on_floor(
        ms,
        z=R + 1e-9,
        v=(0, 0, -v0),
        dt=tc / 2000,
        gravity=(0, 0, 0),
        model=dem.ContactModel(normal="hertz", damping="viscoelastic"),
    )
    assert sim.model.damping == "viscoelastic"
    sim.run(6000, chunk=6000)
    assert sim.p.v[0, 2] / v0 == pytest.approx(_viscoelastic_rebound(eta0, v0), abs=2e-4)
