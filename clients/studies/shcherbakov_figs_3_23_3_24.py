"""Seed 001 figs 3.23 and 3.24 (Shcherbakov, section 3.2): the maintenance methodology on Molniya
and on the GTO for 70 days, its mean impulse 0.2 and 0.6 m/s; which choices bring orbitlab's
mean impulse onto the printed ones (issue 20).

Every variant is one job per orbit (presets s1-fig-3-23, s1-fig-3-24) with one combination of:

  point     which theta_0* the figures' "theta_0*3" is, where the target starts and every
            correction is made: 1, 2, 3 (the presets) or 4 of (2.12) (the thesis numbers the
            points differently in its text and its tables)
  energy    the osculating trajectory of (3.1) in the central field as (2.8) prints it (the
            presets) or in the whole field (`match_field_energy`)
  trigger   a correction when (1.5) breaks or the allowed region (1.6) is left (the presets,
            section 3.2's methodology) or when (1.5) breaks only
  moon      the Moon's phase, not printed: the flight's epoch at S1's Moon epoch (2023-01-30,
            the presets) and a quarter, a half and three quarters of a sidereal month later

One combination for both figures (they are one methodology on two orbits), judged on the two
printed numbers: the mean impulse (sum of Delta V / number of impulses; none counts as 0).
The other choices are the presets' (J2 and S1's two-body Moon, rho_0 = (5 km, 0, 0)).
Writes figs-3-23-3-24.csv under --out:

  /usr/bin/python3 clients/studies/shcherbakov_figs_3_23_3_24.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch3
"""

from __future__ import annotations

import copy
import datetime
import itertools
import sys
from pathlib import Path

from study_support import preset, report, run_all, study_arguments, study_client, variant_row

PRINTED = {"mean_impulse_molniya": 0.2, "mean_impulse_gto": 0.6}  # m/s
ORBITS = {"molniya": "s1-fig-3-23", "gto": "s1-fig-3-24"}
POINTS = [1, 2, 3, 4]
ENERGY = {"central field (2.8)": False, "whole field": True}
TRIGGER = {"(1.5) or region (1.6)": True, "(1.5) only": False}
MOON_EPOCH = datetime.datetime(2023, 1, 30, tzinfo=datetime.timezone.utc)
MOON_PHASES = {f"+{q}/4 month": q * 27.32 / 4 for q in range(4)}


def variant_spec(orbit: str, field_energy: bool, region: bool, days_after: float, points: list[int], days: float | None) -> dict:
    """One orbit's job: a case per point, all with this energy, trigger and Moon phase."""
    spec = copy.deepcopy(preset(ORBITS[orbit]))
    spec["name"] = f"s1-study-figs-3-23-24 {orbit}/{field_energy}/{region}/{days_after:g}"
    epoch = MOON_EPOCH + datetime.timedelta(days=days_after)
    spec["inspection"]["flight"]["epoch_utc"] = epoch.strftime("%Y-%m-%dT%H:%M:%SZ")
    if days:
        spec["duration_s"] = days * 86400
    campaign = spec["inspection"]["impulse_maintenance"]
    campaign["maintenance"].update(match_field_energy=field_energy, region_trigger=region)
    campaign["maintenance"].pop("point", None)
    campaign["cases"] = [{"label": f"point{p}", "critical_argument": p, "maintenance": {"point": p}} for p in points]
    return spec


def mean_impulse(summary: dict, point: int) -> float:
    impulses = summary[f"impulses_point{point}"]
    return summary[f"delta_v_total_point{point}"] / impulses if impulses else 0.0


def main() -> int:
    args = study_arguments(__doc__, "shcherbakov-ch3", "points 1 and 3 with the presets' other choices (a quick check)")
    points, energies, triggers, phases, days = POINTS, list(ENERGY), list(TRIGGER), list(MOON_PHASES), None
    if args.smoke:
        points, energies, triggers, phases = [1, 3], energies[:1], triggers[:1], phases[:1]
    jobs = list(itertools.product(energies, triggers, phases))
    specs = [variant_spec(orbit, ENERGY[e], TRIGGER[t], MOON_PHASES[m], points, days) for e, t, m in jobs for orbit in ORBITS]
    with study_client(args.target, args.server) as client:
        print(f"Figs 3.23/3.24: {len(specs)} campaigns of {len(points)} points", file=sys.stderr)
        summaries = run_all(client, specs)
    rows = []
    for k, (e, t, m) in enumerate(jobs):
        molniya, gto = summaries[2 * k], summaries[2 * k + 1]
        for p in points:
            values = {"mean_impulse_molniya": mean_impulse(molniya, p), "mean_impulse_gto": mean_impulse(gto, p),
                      "impulses_molniya": molniya[f"impulses_point{p}"], "impulses_gto": gto[f"impulses_point{p}"]}
            rows.append(variant_row({"point": p, "energy": e, "trigger": t, "moon": m}, values, PRINTED))
    # the presets' own choices first: the reference of the verdict
    rows.sort(key=lambda r: (r["choices"]["point"] != 3, r["choices"]["energy"] != energies[0], r["choices"]["trigger"] != triggers[0],
                             r["choices"]["moon"] != phases[0]))
    report(Path(args.out) / "figs-3-23-3-24.csv", "Figs 3.23/3.24", rows, PRINTED)
    return 0


if __name__ == "__main__":
    sys.exit(main())
