"""Seed 001 Table 3.1 (Shcherbakov, section 3.1): ten single impulses at each theta_0*, which
unprinted or ambiguous choices bring orbitlab's sums onto the printed ones (issue 20).

Every variant is one job of the preset s1-table-3-1 (its four cases, one per theta_0*) with one
combination of:

  offset     "the target's angular position is set with an error (0.2 deg)": the target starts
             0.2 deg past theta_0* (the preset) or 0.2 deg before it
  trajectory the osculating trajectory of (3.1): the energies matched in the central field as
             (2.8) prints it with the target's osculating state (the preset), in the whole field,
             J2 included (`match_field_energy`), (2.8) with the target's nominal circular state
             (`nominal_target_state`), or HCW's drift-free condition x' = n y / 2, y' = -2 n x
             instead of equal energies (`hill_drift_free`)
  trigger    a correction when (1.5) breaks (the preset), or also on leaving the allowed region
             (1.6) (`region_trigger`, section 3.2's methodology)
  labels     which column of the table is which point: by the angles its header prints
             (47.5, 132.5, 312.6, 227.5 deg) or by the text's numbering (theta_0*2 = 312.5,
             theta_0*3 = 132.5 deg), which swaps the middle two columns (no run: the same
             four cases read two ways)
  sum        the sum of Delta V: of the impulses' magnitudes, or of their components along the
             local vertical and the track, |dV cos alpha| + |dV sin alpha| (no run: from each
             impulse's size and its angle alpha to the vertical)
  t* counts  the sum of t*: the passive stretches after each correction, or also the first one,
             from the start to the first correction (no run)

Judged on the table's eight cells (sum of Delta V and of t* per point) and the text's four
final sizes (the semi-major axis rho*max after the tenth impulse: 6, 13, 6 and 23 km). Writes
table-3-1.csv under --out and prints the table the docs quote:

  /usr/bin/python3 clients/studies/shcherbakov_table_3_1.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch3
"""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

from study_support import campaign_variant, preset, report, run_all, study_arguments, study_client, variant_row

POINTS = ["47.5", "132.5", "227.5", "312.5"]  # the preset's cases theta<angle>
# Table 3.1 by its header's angles (312.6 read as 312.5); the text's final sizes by angle (km).
PRINTED_BY_HEADER = {"47.5": (3.2, 20.6), "132.5": (5.1, 20.0), "312.5": (7.7, 20.1), "227.5": (3.3, 24.4)}
SIZES_KM = {"47.5": 6, "227.5": 6, "312.5": 23, "132.5": 13}
LABELS = {"header angles": {p: p for p in POINTS}, "text numbering": {"47.5": "47.5", "132.5": "312.5", "312.5": "132.5", "227.5": "227.5"}}
OFFSETS = {"0.2 deg past": 0.2, "0.2 deg before": -0.2}
TRAJECTORY = {"central field (2.8)": {}, "whole field": {"match_field_energy": True},
              "(2.8), nominal target": {"nominal_target_state": True}, "Hill drift-free": {"hill_drift_free": True}}
TRIGGER = {"(1.5) breaks": False, "(1.5) or leaving (1.6)": True}
SUMS = ["magnitudes", "components"]
T_STAR = {"after corrections": False, "with the first stretch": True}


def printed_cells() -> dict:
    cells = {}
    for p in POINTS:
        cells[f"sum_dv_{p}"], cells[f"sum_t_star_{p}"] = PRINTED_BY_HEADER[p]
    for p in POINTS:
        cells[f"rho_max_final_{p}"] = SIZES_KM[p]
    return cells


def variant_spec(base: dict, offset: float, trajectory: dict, region: bool, name: str) -> dict:
    spec, campaign = campaign_variant(base, name, region_trigger=region, **trajectory)
    for case in campaign["cases"]:
        case["arg_latitude_offset_deg"] = offset
    return spec


def delta_v_sum(summary: dict, label: str, sum_of: str) -> float:
    if sum_of == "magnitudes":
        return summary[f"delta_v_total_{label}"]
    total = 0.0
    for j in range(1, int(summary[f"impulses_{label}"]) + 1):
        dv, alpha = summary[f"impulse{j}_delta_v_{label}"], math.radians(summary[f"impulse{j}_alpha_{label}"])
        total += dv * (abs(math.cos(alpha)) + abs(math.sin(alpha)))
    return total


def cells_of(summary: dict, labels: dict, sum_of: str, with_first: bool) -> dict:
    """The twelve cells of a run, each printed column read as the point `labels` says it is."""
    values = {}
    for column, point in labels.items():
        label = f"theta{point}"
        values[f"sum_dv_{column}"] = delta_v_sum(summary, label, sum_of)
        first = summary[f"t_star_initial_{label}"] if with_first else 0.0
        values[f"sum_t_star_{column}"] = summary[f"t_star_total_{label}"] + first
    for p in POINTS:
        label = f"theta{p}"
        last = int(summary[f"impulses_{label}"])
        values[f"rho_max_final_{p}"] = summary[f"impulse{last}_rho_max_after_{label}"] / 1000 if last else summary[f"rho_max_nominal_{label}"] / 1000
    return values


def main() -> int:
    args = study_arguments(__doc__, "shcherbakov-ch3", "the preset's choices only, 45 days (a quick check)")
    offsets, trajectories, triggers = list(OFFSETS), list(TRAJECTORY), list(TRIGGER)
    base = preset("s1-table-3-1")
    if args.smoke:
        offsets, trajectories, triggers = offsets[:1], trajectories[:1], triggers[:1]
        base["duration_s"] = 45 * 86400
    grid = list(itertools.product(offsets, trajectories, triggers))
    printed = printed_cells()
    with study_client(args.target, args.server) as client:
        print(f"Table 3.1: {len(grid)} campaigns of four cases", file=sys.stderr)
        summaries = run_all(client, [variant_spec(base, OFFSETS[o], TRAJECTORY[e], TRIGGER[t], f"s1-study-table-3-1 {o}/{e}/{t}")
                                     for o, e, t in grid])
    rows = []
    for (o, e, t), summary in zip(grid, summaries):
        for (reading, labels), sum_of, counted in itertools.product(LABELS.items(), SUMS, T_STAR):
            choices = {"offset": o, "trajectory": e, "trigger": t, "labels": reading, "sum": sum_of, "t_star": counted}
            rows.append(variant_row(choices, cells_of(summary, labels, sum_of, T_STAR[counted]), printed))
    report(Path(args.out) / "table-3-1.csv", "Table 3.1", rows, printed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
