"""Measured restitution of a normal sphere-wall impact against the input c_res.

Prints a table for a finely resolved contact (dt = T_c/2000) and for the coarse steps the
scenes use (dt = 0.4 T_r, AlSi10Mg at E scale 1e-3, smallest particle, 0.5 m/s), and the
largest error of each. Usage: python benchmarks/restitution.py
"""

import json

import numpy as np

import dem

C_RES = [0.05, 0.1, 0.2, 0.3, 0.4, 0.54, 0.7, 0.84, 0.9, 0.95, 0.99]


def rebound(c_res, material, r, v0, dt):
    ms = dem.MaterialSet([material], {(material.name,) * 2: dem.Interaction(c_res=c_res)})
    p = dem.Particles.spheres([[0, 0, r + 1e-12]], [r], 0, ms, v=[[0, 0, -v0]])
    sim = dem.Simulation(
        p,
        ms,
        dt,
        ((-1e-3,) * 3, (1e-3,) * 3),
        [dem.Plane((0, 0, 0), (0, 0, 1), material.name)],
        gravity=(0, 0, 0),
    )
    m = material.density * 4 / 3 * np.pi * r**3
    tc = dem.hertz_contact_time(r, m, dem.effective_modulus(material, material), v0)
    sim.run(int(3 * tc / dt) + 20)
    return sim.p.v[0, 2] / v0


def main():
    al = dem.Material("AlSi10Mg", 75e9 * 1e-3, 0.33, 2670.0)
    r, v0 = 10e-6, 0.5
    m = al.density * 4 / 3 * np.pi * r**3
    tc = dem.hertz_contact_time(r, m, dem.effective_modulus(al, al), v0)
    coarse = dem.time_step(0.4, r, al)
    rows = []
    print(
        f"contact time T_c = {tc:.3e} s; scene step 0.4 T_r = {coarse:.3e} s "
        f"({tc / coarse:.1f} steps per contact)"
    )
    print(f"{'c_res':>6} {'e (T_c/2000)':>13} {'error':>9} {'e (0.4 T_r)':>12} {'error':>9}")
    for c in C_RES:
        fine = rebound(c, al, r, v0, tc / 2000)
        crs = rebound(c, al, r, v0, coarse)
        rows.append(dict(c_res=c, fine=fine, coarse=crs))
        print(f"{c:6.2f} {fine:13.5f} {fine - c:9.2e} {crs:12.5f} {crs - c:9.2e}")
    worst_fine = max(abs(r["fine"] - r["c_res"]) for r in rows)
    worst_coarse = max(abs(r["coarse"] - r["c_res"]) for r in rows)
    print(
        json.dumps(
            dict(
                max_error_fine=worst_fine,
                max_error_coarse=worst_coarse,
                steps_per_contact_coarse=tc / coarse,
                rows=rows,
            )
        )
    )


if __name__ == "__main__":
    main()
