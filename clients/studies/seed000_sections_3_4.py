"""Seed 000 sections 3 and 4 (Ignatov & Sazonov 2018): which unprinted choices move the passive
mode's searched initial conditions and the averaged A0 onto the printed values (issue 20).

Every variant is a job on an orbitlab server: the presets s0-passive-search and s0-a0-averaging
with one combination of the choices the paper leaves open or states ambiguously:

  epoch      "12:10:34 Moscow time" of 21.09.2007: decree time UTC+3 (the presets) or the
             summer time then in force, UTC+4 (the Sun, and with it GOST's density bulge, and
             the Earth's angle move by an hour)
  cd_a_m     the ballistic coefficient C_D A/m of the centre-of-mass drag, not printed:
             half, once and twice the presets' 1.81e-3 m^2/kg
  omega0     omega_0 of T = 4 pi / omega_0 in (8): the printed 1.125e-3 1/s or the mean
             motion of the initial orbit (the presets)
  partials   the search's Gauss-Newton partials: "the variational equations, in which the
             terms of the aerodynamic torque were dropped" read as the motion without the
             aerodynamic torque (the presets), as the full motion with those terms dropped,
             or exact (`search_partials`)
  start      (A0 only) the passive motion averaged: from the printed searched conditions (the
             preset) or from orbitlab's own search of the same variant

One variant per table: each is judged on every printed cell (six of section 3, three of
section 4) by its relative difference; the best is the variant with the most cells within
10 %, then the smallest largest difference. Writes one CSV per table under --out and prints the
tables the docs quote. Usage (the server on loopback, started here unless --target names one):

  /usr/bin/python3 clients/studies/seed000_sections_3_4.py --server build/orbitlab-server \
      --out docs/data/seed000-sections-3-4
"""

from __future__ import annotations

import copy
import itertools
import sys
from pathlib import Path

from study_support import judged, preset, print_verdict, run_all, study_arguments, study_client, write_table

PRINTED_SEARCH = {"gamma": 0.06, "delta": 1.34, "beta": -0.07, "omega1": -1.35e-5, "omega2": 0.0655, "omega3": 8.68e-6}
PRINTED_A0 = {"gamma": -0.002, "delta": 0.801, "beta": -0.005}
EPOCHS = {"UTC+3": "2007-09-21T09:10:34Z", "UTC+4": "2007-09-21T08:10:34Z"}
CD_A_M = [0.905e-3, 1.81e-3, 3.62e-3]
OMEGA0 = {"mean motion": None, "printed 1.125e-3": 1.125e-3}
PARTIALS = {"motion without aero": "SEARCH_PARTIALS_MOTION_WITHOUT_AERO",
            "full motion, aero terms dropped": "SEARCH_PARTIALS_FULL_MOTION_WITHOUT_AERO_TERMS",
            "exact": "SEARCH_PARTIALS_EXACT"}
CHOICES = ["epoch", "cd_area_over_mass_m2_kg", "omega0", "partials", "start"]


def variant_spec(base: dict, epoch: str, cd_a_m: float, omega0: float | None, name: str,
                 partials: str | None = None) -> dict:
    spec = copy.deepcopy(base)
    spec["name"] = name
    analysis = spec["attitude_analysis"]
    analysis["orbit"]["epoch_utc"] = EPOCHS[epoch]
    analysis["orbit"]["drag"]["cd_area_over_mass_m2_kg"] = cd_a_m
    if omega0 is not None:
        analysis["orbit_rate_rad_s"] = omega0
    if partials is not None:
        analysis["search_partials"] = PARTIALS[partials]
    return spec


def main() -> int:
    args = study_arguments(__doc__, "seed000-sections-3-4",
                           "the reference epoch, C_D A/m and omega_0 with two readings of the partials only (a quick check)")
    epochs, cds, omegas, partials = list(EPOCHS), CD_A_M, list(OMEGA0), list(PARTIALS)
    if args.smoke:
        epochs, cds, omegas, partials = ["UTC+3"], [1.81e-3], ["mean motion"], partials[:2]
    with study_client(args.target, args.server) as client:
        grid = list(itertools.product(epochs, cds, omegas, partials))
        search_base = preset("s0-passive-search")
        names = [f"{e}/cd{c:g}/{w}/{p}" for e, c, w, p in grid]
        print(f"section 3: {len(grid)} searches", file=sys.stderr)
        searches = run_all(client, [variant_spec(search_base, e, c, OMEGA0[w], "s0-study-search " + n, p)
                                    for (e, c, w, p), n in zip(grid, names)])
        search_rows = [{"variant": n, "choices": {"epoch": e, "cd_area_over_mass_m2_kg": c, "omega0": w, "partials": p, "start": ""},
                        "values": s, "judged": judged(s, PRINTED_SEARCH)} for (e, c, w, p), n, s in zip(grid, names, searches)]

        # Section 4: omega_0 does not enter the passive motion, only the search's T.
        averaging_base = preset("s0-a0-averaging")
        a0_choices, a0_names, a0_specs = [], [], []
        for row in search_rows:
            c = row["choices"]
            if c["omega0"] != "mean motion":
                continue
            for start in ("printed", "own search"):
                if start == "printed" and c["partials"] != "motion without aero":
                    continue  # the same averaging as the first partials' row
                label = f"{c['epoch']}/cd{c['cd_area_over_mass_m2_kg']:g}/" + ("printed" if start == "printed" else f"search with {c['partials']}")
                spec = variant_spec(averaging_base, c["epoch"], c["cd_area_over_mass_m2_kg"], None, "s0-study-a0 " + label)
                if start == "own search":
                    s = row["values"]
                    spec["attitude_analysis"]["initial_angles_deg"] = [s["gamma"], s["delta"], s["beta"]]
                    spec["attitude_analysis"]["initial_rates_deg_s"] = [s["omega1"], s["omega2"], s["omega3"]]
                a0_choices.append({**c, "omega0": "", "partials": "" if start == "printed" else c["partials"], "start": start})
                a0_names.append(label)
                a0_specs.append(spec)
        print(f"section 4: {len(a0_specs)} averagings", file=sys.stderr)
        averages = run_all(client, a0_specs)
        a0_rows = [{"variant": n, "choices": c, "values": a, "judged": judged(a, PRINTED_A0)}
                   for n, c, a in zip(a0_names, a0_choices, averages)]

    out = Path(args.out)
    write_table(out / "passive-search.csv", CHOICES, search_rows, PRINTED_SEARCH)
    write_table(out / "a0-averaging.csv", CHOICES, a0_rows, PRINTED_A0)
    for title, rows, printed in (("section 3", search_rows, PRINTED_SEARCH), ("section 4", a0_rows, PRINTED_A0)):
        reference = next(r for r in rows if r["choices"]["epoch"] == "UTC+3" and r["choices"]["cd_area_over_mass_m2_kg"] == 1.81e-3
                         and r["choices"]["omega0"] in ("mean motion", "") and r["choices"]["start"] in ("printed", "")
                         and r["choices"]["partials"] in ("motion without aero", ""))
        print_verdict(title, rows, printed, reference)
    return 0


if __name__ == "__main__":
    sys.exit(main())
