"""Seed 001 Table 3.3 (Shcherbakov, section 3.1.2): five single impulses at each theta_0* on
Molniya with J2 and the Moon; which unprinted or ambiguous choices bring orbitlab's corrections
onto the printed ones (issue 20).

Every variant is one job of the preset s1-table-3-3 (four cases, one per theta_0*) with one
combination of:

  moon       the Moon's phase, which the thesis does not print for this table: the flight's
             epoch at S1's Moon epoch (2023-01-30, the preset) and a quarter, a half and three
             quarters of a sidereal month (27.32 days) later
  energy     the osculating trajectory of (3.1) matches the energies in the central field, as
             (2.8) prints it (the preset), or in the whole field (`match_field_energy`)
  labels     which point each column is (no run: the same four cases read four ways): the
             header's angles, or mirrored about the apogee (theta -> 180 - theta: before and
             after it swapped), about the line of apsides' normal (theta -> theta + 180), or both
             (theta -> 360 - theta); the thesis measures theta_0 on an eccentric orbit without
             saying from where or which way

Judged on every printed cell: per point rho*max (km) and t* (days) after each of the five
corrections, their sum of t* and of Delta V (48 cells; a correction that did not happen counts
as 0). Writes table-3-3.csv under --out and prints the table the docs quote:

  /usr/bin/python3 clients/studies/shcherbakov_table_3_3.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch3
"""

from __future__ import annotations

import datetime
import itertools
import sys
from pathlib import Path

from study_support import campaign_variant, preset, report, run_all, study_arguments, study_client, variant_row

POINTS = ["40.2", "139.8", "220.2", "319.8"]  # the preset's cases theta<angle>
# Table 3.3 by its header's angles: rho*max [km] and t* [days] after corrections 1..5, sum t*, sum dV [m/s].
PRINTED = {
    "40.2": ([20.5, 22.1, 25.3, 30, 38.2], [70, 70, 70, 70, 70], 350, 1.7),
    "139.8": ([20, 41.1, 13.4, 30, 12], [29.5, 69, 2, 2.1, 2.5], 105.1, 10.2),
    "319.8": ([20, 20.1, 20.2, 20.3, 20.4], [25.6, 29.1, 30, 31, 34.2], 149.9, 0.26),
    "220.2": ([20.1, 45, 92, 186, 403], [70, 32, 2, 1.9, 2.1], 108, 51.4),
}
LABELS = {
    "header angles": {"40.2": "40.2", "139.8": "139.8", "220.2": "220.2", "319.8": "319.8"},
    "180 - theta": {"40.2": "139.8", "139.8": "40.2", "220.2": "319.8", "319.8": "220.2"},
    "theta + 180": {"40.2": "220.2", "139.8": "319.8", "220.2": "40.2", "319.8": "139.8"},
    "360 - theta": {"40.2": "319.8", "139.8": "220.2", "220.2": "139.8", "319.8": "40.2"},
}
MOON_EPOCH = datetime.datetime(2023, 1, 30, tzinfo=datetime.timezone.utc)
MOON_PHASES = {f"+{q}/4 month": q * 27.32 / 4 for q in range(4)}
ENERGY = {"central field (2.8)": False, "whole field": True}


def printed_cells() -> dict:
    cells = {}
    for p, (sizes, stretches, sum_t, sum_dv) in PRINTED.items():
        for j in range(5):
            cells[f"rho_max_{j + 1}_{p}"] = sizes[j]
            cells[f"t_star_{j + 1}_{p}"] = stretches[j]
        cells[f"sum_t_star_{p}"] = sum_t
        cells[f"sum_dv_{p}"] = sum_dv
    return cells


def variant_spec(base: dict, days_after: float, field_energy: bool, name: str) -> dict:
    spec, _ = campaign_variant(base, name, match_field_energy=field_energy)
    epoch = MOON_EPOCH + datetime.timedelta(days=days_after)
    spec["inspection"]["flight"]["epoch_utc"] = epoch.strftime("%Y-%m-%dT%H:%M:%SZ")
    return spec


def cells_of(summary: dict, labels: dict) -> dict:
    """Every printed cell of a run, each column read as the point `labels` says it is."""
    values = {}
    for column, point in labels.items():
        label = f"theta{point}"
        for j in range(1, 6):
            values[f"rho_max_{j}_{column}"] = summary.get(f"impulse{j}_rho_max_after_{label}", 0.0) / 1000
            values[f"t_star_{j}_{column}"] = summary.get(f"impulse{j}_t_star_{label}", 0.0)
        values[f"sum_t_star_{column}"] = summary[f"t_star_total_{label}"]
        values[f"sum_dv_{column}"] = summary[f"delta_v_total_{label}"]
    return values


def main() -> int:
    args = study_arguments(__doc__, "shcherbakov-ch3", "the preset's choices only, 30 days (a quick check)")
    phases, energies = list(MOON_PHASES), list(ENERGY)
    base = preset("s1-table-3-3")
    if args.smoke:
        phases, energies = phases[:1], energies[:1]
        base["duration_s"] = 30 * 86400
    grid = list(itertools.product(phases, energies))
    printed = printed_cells()
    with study_client(args.target, args.server) as client:
        print(f"Table 3.3: {len(grid)} campaigns of four cases", file=sys.stderr)
        summaries = run_all(client, [variant_spec(base, MOON_PHASES[m], ENERGY[e], f"s1-study-table-3-3 {m}/{e}") for m, e in grid])
    rows = []
    for (m, e), summary in zip(grid, summaries):
        for reading, labels in LABELS.items():
            rows.append(variant_row({"moon": m, "energy": e, "labels": reading}, cells_of(summary, labels), printed))
    report(Path(args.out) / "table-3-3.csv", "Table 3.3", rows, printed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
