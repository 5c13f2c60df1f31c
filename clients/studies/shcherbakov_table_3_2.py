"""Seed 001 Table 3.2 (Shcherbakov, section 3.1.1): 30 days of maintenance at fig 3.5's points
A-D on the 500 km circular orbit, with navigation errors in the start and theta_0; which choices
bring orbitlab's ranges onto the printed ones (issue 20).

Every variant is one job of the preset s1-table-3-2 (four cases, one per point, --runs missions
each; the thesis ran 1000, the study 500: a 5 or 95 % point then moves by about 3 %) with one
combination of:

  trajectory the osculating trajectory of (3.1): (2.8) in the central field (the preset), in the
             whole field (`match_field_energy`), with the target's nominal circular state
             (`nominal_target_state`), or HCW's drift-free condition (`hill_drift_free`)
  trigger    a correction when (1.5) breaks (the preset) or also on leaving (1.6)
             (`region_trigger`)
  labels     which of orbitlab's points each row is (no run): fig 3.5 is illegible in the source;
             orbitlab reads A, B as entering and leaving the nominal and C, D as the zenith and
             nadir crossings of the local vertical; the other readings swap A with B, C with D, or
             both

Judged on the 26 printed numbers: per point the range of t* between impulses (h), of the single
impulse and of the total Delta V (m/s), read as the missions' 5-95 % points, and the semi-minor
axis C and D shrink the trajectory to (3.69 and 4.26 km, against the missions' median). Writes
table-3-2.csv under --out:

  /usr/bin/python3 clients/studies/shcherbakov_table_3_2.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch3
"""

from __future__ import annotations

import copy
import itertools
import sys
from pathlib import Path

from study_support import campaign_variant, preset, report, run_all, study_arguments, study_client, variant_row

# Per point: t* between impulses [h], single dV [m/s], total dV [m/s] as (low, high); final rho*min [km]
PRINTED = {"a": ((4.5, 6.45), (0.28, 0.39), (30.9, 46.1), None), "b": ((5.4, 6.6), (0.37, 0.46), (34.1, 46.5), None),
           "c": ((3.75, 9.45), (0.33, 0.38), (21.8, 53), 3.69), "d": ((7.05, 8.1), (0.29, 0.3), (22.9, 29.5), 4.26)}
TRAJECTORY = {"central field (2.8)": {}, "whole field": {"match_field_energy": True},
              "(2.8), nominal target": {"nominal_target_state": True}, "Hill drift-free": {"hill_drift_free": True}}
TRIGGER = {"(1.5) breaks": False, "(1.5) or leaving (1.6)": True}
LABELS = {"orbitlab's fig 3.5": {"a": "a", "b": "b", "c": "c", "d": "d"}, "A <-> B": {"a": "b", "b": "a", "c": "c", "d": "d"},
          "C <-> D": {"a": "a", "b": "b", "c": "d", "d": "c"}, "both swapped": {"a": "b", "b": "a", "c": "d", "d": "c"}}
STATISTICS = [("t_star", "mean_t_star"), ("delta_v", "mean_delta_v"), ("total_delta_v", "total_delta_v")]


def printed_cells() -> dict:
    cells = {}
    for p, (*ranges, rho_min) in PRINTED.items():
        for (name, _), (low, high) in zip(STATISTICS, ranges):
            cells[f"{name}_low_{p}"], cells[f"{name}_high_{p}"] = low, high
        if rho_min:
            cells[f"final_rho_min_{p}"] = rho_min
    return cells


def variant_spec(base: dict, runs: int, trajectory: dict, region: bool, name: str) -> dict:
    spec, campaign = campaign_variant(copy.deepcopy(base), name, runs=runs, region_trigger=region, **trajectory)
    return spec


def cells_of(summary: dict, labels: dict) -> dict:
    """The printed cells of a run, each row read as the point `labels` says it is."""
    values = {}
    for row, point in labels.items():
        for name, metric in STATISTICS:
            values[f"{name}_low_{row}"] = summary[f"runs_{metric}_p05_{point}"]
            values[f"{name}_high_{row}"] = summary[f"runs_{metric}_p95_{point}"]
        if PRINTED[row][3]:
            values[f"final_rho_min_{row}"] = summary[f"runs_final_rho_min_median_{point}"] / 1000
    return values


def main() -> int:
    args = study_arguments(__doc__, "shcherbakov-ch3", "the preset's choices, 20 missions a point, 5 days (a quick check)")
    trajectories, triggers, runs = list(TRAJECTORY), list(TRIGGER), 500
    base = preset("s1-table-3-2")
    if args.smoke:
        trajectories, triggers, runs = trajectories[:1], triggers[:1], 20
        base["duration_s"] = 5 * 86400
    grid = list(itertools.product(trajectories, triggers))
    printed = printed_cells()
    with study_client(args.target, args.server) as client:
        print(f"Table 3.2: {len(grid)} campaigns of four cases, {runs} missions each", file=sys.stderr)
        summaries = run_all(client, [variant_spec(base, runs, TRAJECTORY[e], TRIGGER[t], f"s1-study-table-3-2 {e}/{t}")
                                     for e, t in grid])
    rows = [variant_row({"trajectory": e, "trigger": t, "labels": reading}, cells_of(summary, labels), printed)
            for (e, t), summary in zip(grid, summaries) for reading, labels in LABELS.items()]
    report(Path(args.out) / "table-3-2.csv", "Table 3.2", rows, printed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
