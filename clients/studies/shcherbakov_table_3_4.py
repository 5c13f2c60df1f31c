"""Seed 001 Table 3.4 (Shcherbakov, section 3.1.3): SamSat-M's fixed zenith impulses of 0.2, 0.3
and 0.4 m/s at point D; which start and which osculating trajectory bring orbitlab's missions
onto the printed ones (issue 20).

Every variant is one job of the preset s1-table-3-4's three printed cases (`dv0.2`, `dv0.3`,
`dv0.4`: 50 m/s, a 1 km keep-out sphere, 70 days), all with one combination of:

  drift      the start's along-track velocity offset from (2.8)'s y_0' (m/s), a parameter the
             thesis does not print: 0 (the printed start, which fig 2.14 says needs no
             correction for a month), and -0.008 ... -0.064 m/s, centre drifts of 150 m ...
             1.2 km a revolution (the preset's drift cases use -0.0318 m/s, what 0.3 m/s holds)
  offset     the target 0.2 deg past theta_0* = 227.5 deg (the preset) or 0.2 deg before
  energy     the osculating trajectory in the central field as (2.8) prints it (the preset), or
             in the whole field (`match_field_energy`)

One drift for the whole table (not per row). Judged on the nine printed cells: per impulse size
the number of impulses, the sum of t* and of Delta V. Writes table-3-4.csv under --out:

  /usr/bin/python3 clients/studies/shcherbakov_table_3_4.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch3
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

from study_support import campaign_variant, preset, report, run_all, study_arguments, study_client, variant_row

SIZES = ["0.2", "0.3", "0.4"]
PRINTED = {"0.2": (40, 2.8, 8), "0.3": (160, 13.7, 48), "0.4": (143, 13.8, 50)}  # N, sum t* [d], sum dV [m/s]
DRIFTS = [0.0, -0.008, -0.016, -0.0318, -0.048, -0.064]
OFFSETS = {"0.2 deg past": 0.2, "0.2 deg before": -0.2}
ENERGY = {"central field (2.8)": False, "whole field": True}


def printed_cells() -> dict:
    cells = {}
    for size, (n, t, dv) in PRINTED.items():
        cells[f"impulses_{size}"], cells[f"sum_t_star_{size}"], cells[f"sum_dv_{size}"] = n, t, dv
    return cells


def variant_spec(base: dict, drift: float, offset: float, field_energy: bool, name: str) -> dict:
    spec, campaign = campaign_variant(base, name, match_field_energy=field_energy)
    printed = [c for c in campaign["cases"] if c["label"] in {f"dv{s}" for s in SIZES}]
    for case in printed:
        case["arg_latitude_offset_deg"] = offset
        case["along_track_velocity_offset_m_s"] = drift
    campaign["cases"] = printed
    return spec


def cells_of(summary: dict) -> dict:
    values = {}
    for size in SIZES:
        values[f"impulses_{size}"] = summary[f"impulses_dv{size}"]
        values[f"sum_t_star_{size}"] = summary[f"t_star_total_dv{size}"]
        values[f"sum_dv_{size}"] = summary[f"delta_v_total_dv{size}"]
    return values


def main() -> int:
    args = study_arguments(__doc__, "shcherbakov-ch3", "the printed start and the preset's drift only, 10 days (a quick check)")
    drifts, offsets, energies = DRIFTS, list(OFFSETS), list(ENERGY)
    base = preset("s1-table-3-4")
    if args.smoke:
        drifts, offsets, energies = [0.0, -0.0318], offsets[:1], energies[:1]
        base["duration_s"] = 10 * 86400
    grid = list(itertools.product(drifts, offsets, energies))
    printed = printed_cells()
    with study_client(args.target, args.server) as client:
        print(f"Table 3.4: {len(grid)} campaigns of three cases", file=sys.stderr)
        summaries = run_all(client, [variant_spec(base, d, OFFSETS[o], ENERGY[e], f"s1-study-table-3-4 {d:g}/{o}/{e}")
                                     for d, o, e in grid])
    rows = [variant_row({"drift_m_s": d, "offset": o, "energy": e}, cells_of(summary), printed)
            for (d, o, e), summary in zip(grid, summaries)]
    report(Path(args.out) / "table-3-4.csv", "Table 3.4", rows, printed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
