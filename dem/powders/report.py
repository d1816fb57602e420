"""The powders side by side as plain text (what ``python -m dem.powders`` prints)."""

from collections.abc import Mapping

from .records import Powder


def _rng(t: tuple, fmt: str = "{:g}") -> str:
    return f"{fmt.format(t[0])} - {fmt.format(t[1])}"


def format_table(powders: Mapping[str, Powder]) -> str:
    """The powders side by side as plain text."""
    names = list(powders)
    ps = [powders[n] for n in names]
    subs = list(dict.fromkeys(s for p in ps for s in p.wall_c_res))
    rows = [
        ("Solid (Table 5)", None),
        ("E_real [GPa]", [f"{p.E_real / 1e9:g}" for p in ps]),
        ("E_sim range [Pa]", [_rng(p.e_sim_range, "{:.3g}") for p in ps]),
        ("nu [-]", [f"{p.material.poisson_ratio:g}" for p in ps]),
        ("rho [kg/m^3]", [f"{p.material.density:g}" for p in ps]),
        ("PSD, number-based log-normal of diameters (Tables 1, 5)", None),
        ("median_N [um]", [f"{p.psd.median * 1e6:g}" for p in ps]),
        ("gsd_N [-]", [f"{p.psd.gsd:g}" for p in ps]),
        (
            "caps c_low - c_high [um]",
            [f"{p.psd.d_min * 1e6:g} - {p.psd.d_max * 1e6:g}" for p in ps],
        ),
        (
            "mass-based median_m [um] / gsd_m",
            [f"{p.median_mass * 1e6:g} / {p.gsd_mass:g}" for p in ps],
        ),
        ("Particle-particle contact (Table 5)", None),
        ("mu_s,sim [-]", [" and ".join(f"{v:g}" for v in p.mu_s_values) for p in ps]),
        ("c_res,sim [-]", [f"{p.c_res:g}" for p in ps]),
        ("mu_r,sim range [-]", [_rng(p.mu_r_range) for p in ps]),
        ("w_jkr,sim range [J/m^2]", [_rng(p.w_jkr_range) for p in ps]),
        ("Particle-wall contact (Tables 2, 3; Al2O3 mu_s / 2.37, c_res pair mean)", None),
    ]
    for s in subs:
        rows.append(
            (
                f"mu_s on {s} wall [-]",
                ["n/a" if p.wall_mu_s[s] is None else f"{p.wall_mu_s[s]:.3g}" for p in ps],
            )
        )
        rows.append((f"c_res on {s} wall [-]", [f"{p.wall_c_res[s]:.3g}" for p in ps]))
    rows += [
        ("Time step (Table 5 vs eq. 22 at r_min = c_low/2)", None),
        ("T_r table [s]", [f"{p.T_r:.3g}" for p in ps]),
        ("T_r eq. 22 [s]", [f"{p.rayleigh_time():.3g}" for p in ps]),
        ("Measured targets (Table 4, +- U95)", None),
        (
            "alpha_s,real [deg]",
            [
                f"{p.angle_of_repose.value:g} +- {p.angle_of_repose.u95:g} "
                f"(k={p.angle_of_repose.k:g})"
                for p in ps
            ],
        ),
        (
            "rho_s,real [g/cm^3]",
            [
                f"{p.bulk_density.value / 1e3:g} +- "
                f"{p.bulk_density.u95 / 1e3:g} (k={p.bulk_density.k:g})"
                for p in ps
            ],
        ),
        ("Reference particle surface", None),
    ]
    reps = [p.reference_surface_report() for p in ps]
    rows += [
        ("A_refN Table 5 [m^2]", [f"{r['table']:.3g}" for r in reps]),
        ("A_ref eq. 31, E[pi d^2] [m^2]", [f"{r['computed']:.3g}" for r in reps]),
        ("  relative difference", [f"{r['rel_diff']:+.1%}" for r in reps]),
        ("r_ref eq. 28 [um]", [f"{r['r_ref'] * 1e6:.3g}" for r in reps]),
        ("4 pi r_ref^2 [m^2]", [f"{r['surface_of_r_ref']:.3g}" for r in reps]),
        ("  relative difference", [f"{r['rel_diff_r_ref']:+.1%}" for r in reps]),
    ]
    w0 = max(len(r[0]) for r in rows if r[1] is not None)
    wc = max([len(n) for n in names] + [len(c) for _, v in rows if v for c in v])
    lines = [" " * w0 + "  " + "  ".join(n.ljust(wc) for n in names)]
    for label, vals in rows:
        if vals is None:
            lines.append("")
            lines.append(label)
        else:
            lines.append(label.ljust(w0) + "  " + "  ".join(v.ljust(wc) for v in vals))
    lines.append("")
    lines.append(
        "Note: the paper could not reach PEEK's rho_s,real = 0.29 g/cm^3 with "
        "mono-spheres (lowest simulated 0.44 g/cm^3 at w_jkr = 4 mJ/m^2, mu_r = mu_s)."
    )
    lines.append(f"source: {ps[0].source if ps else '?'}")
    return "\n".join(line.rstrip() for line in lines)
