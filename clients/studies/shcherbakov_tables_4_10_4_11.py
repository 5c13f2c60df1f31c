"""Seed 001 Tables 4.10 and 4.11 (Shcherbakov, section 4.3): LQR against SDRE with navigation
errors, the means of V_x and |Delta E(t_k)| over the flights; which error model brings orbitlab's
means onto the printed ones (issue 20).

Every variant is one job of the two presets' cases together (s1-table-4-10's N = 6, 5, 4 at
x0 = 5 km and s1-table-4-11's x0 = 2 and 10 km at N = 5, LQR and SDRE each; Table 4.11's 5 km
column is Table 4.10's N = 5 one), all with one combination of:

  errors    where the errors enter: the start and the estimate of Delta X at every re-solve
            (the presets: the thesis's "at the start and when the law is formed"), the start
            only, or the estimates only (`navigation_errors`)
  nominal   the nominal begins at the flown start, so a start error only moves it (the
            presets), or at the designed one, so the law must remove it (`nominal_from_design`)
  sigma     how Tables 2.5/2.6's sigma (10 m, 0.033 m/s) is read: per axis (the presets), per
            vector (sigma / sqrt 2 per in-plane axis), or as a 2 sigma or 3 sigma bound
            (sigma / 2, sigma / 3 per axis)
  predict   SDRE's prediction A(Delta X*) from the true state (the presets) or from the
            estimate, what the spacecraft knows (`predict_from_estimate`; LQR has none)
  feedback  u computed at each re-solve from the estimate and held until the next (the presets,
            what reproduces Tables 4.2 and 4.7 without errors) or recomputed from Delta X every
            step with the re-solve's gain (`continuous_feedback`; the flight then by RK4 at 1 s)

One combination per table (not per row), judged on its twelve printed means.
--runs flights per case (the thesis ran 1000; 200 keep a mean's sampling error near 5 %, the
study's resolution). Writes table-4-10.csv and table-4-11.csv under --out:

  /usr/bin/python3 clients/studies/shcherbakov_tables_4_10_4_11.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch4
"""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

from study_support import control_variant, preset, report, run_all, study_arguments, study_client, variant_row

# (V_x mean [m/s], |Delta E| mean [m^2/s^2]) per case label
TABLE_4_10 = {"lqr_n6": (2.29, 2930), "sdre_n6": (0.51, 1600), "lqr_n5": (5.36, 5810), "sdre_n5": (0.41, 1320),
              "lqr_n4": (6.8, 8410), "sdre_n4": (0.27, 830)}
TABLE_4_11 = {"lqr_x2km": (5.37, 5800), "sdre_x2km": (0.4, 1310), "lqr_x5km": (5.36, 5810), "sdre_x5km": (0.41, 1320),
              "lqr_x10km": (5.25, 5610), "sdre_x10km": (0.42, 1350)}
ERRORS = {"start and estimates": "NAVIGATION_ERRORS_START_AND_ESTIMATES", "start only": "NAVIGATION_ERRORS_START_ONLY",
          "estimates only": "NAVIGATION_ERRORS_ESTIMATES_ONLY"}
NOMINAL = {"from the flown start": False, "from the designed start": True}
SIGMA = {"per axis": 1.0, "per vector": 1 / math.sqrt(2), "2 sigma": 1 / 2, "3 sigma": 1 / 3}
FEEDBACK = {"held": False, "continuous": True}
PREDICT = {"true state": False, "estimate": True}
SIGMA_POSITION_M, SIGMA_VELOCITY_M_S = 10.0, 0.033  # Tables 2.5/2.6


def printed_cells(table: dict) -> dict:
    cells = {}
    for label, (dv, de) in table.items():
        cells[f"delta_v_mean_{label}"], cells[f"energy_mean_{label}"] = dv, de
    return cells


def variant_spec(runs: int, errors: str, from_design: bool, scale: float, predict: bool, continuous: bool, name: str) -> dict:
    spec, campaign = control_variant(preset("s1-table-4-10"), name, navigation_runs=runs, navigation_errors=errors,
                                     nominal_from_design=from_design, predict_from_estimate=predict,
                                     sigma_position_m=SIGMA_POSITION_M * scale, sigma_velocity_m_s=SIGMA_VELOCITY_M_S * scale)
    extra = [c for c in preset("s1-table-4-11")["inspection"]["continuous_control"]["cases"] if "x5km" not in c["label"]]
    for case in extra:
        case["control"]["resolve_count"] = 5
    campaign["cases"] += extra
    if continuous:  # u changes every step: the dense flight between re-solves does not apply
        campaign["control"]["continuous_feedback"] = True
        del campaign["control"]["flight_rel_tolerance"]
    return spec


def cells_of(summary: dict, table: dict) -> dict:
    values = {}
    for label in table:
        source = "n5" if label.endswith("x5km") else label.split("_")[1]  # Table 4.11's 5 km is 4.10's N = 5
        case = f"{label.split('_')[0]}_{source}"
        values[f"delta_v_mean_{label}"] = summary[f"delta_v_mean_{case}"]
        values[f"energy_mean_{label}"] = summary[f"energy_difference_proxy_mean_{case}"]
    return values


def main() -> int:
    args = study_arguments(__doc__, "shcherbakov-ch4", "two variants, 10 flights per case, a quarter orbit (a quick check)")
    errors, nominals, sigmas, predicts, feedbacks = list(ERRORS), list(NOMINAL), list(SIGMA), list(PREDICT), list(FEEDBACK)
    runs = 200
    if args.smoke:
        errors, nominals, sigmas, predicts, feedbacks, runs = errors[:2], nominals[:1], sigmas[:1], predicts[:1], feedbacks[:1], 10
    grid = list(itertools.product(errors, nominals, sigmas, predicts, feedbacks))
    specs = [variant_spec(runs, ERRORS[e], NOMINAL[n], SIGMA[s], PREDICT[p], FEEDBACK[f],
                          f"s1-study-tables-4-10-11 {e}/{n}/{s}/{p}/{f}") for e, n, s, p, f in grid]
    if args.smoke:
        for spec in specs:
            spec["inspection"]["continuous_control"]["control"]["horizon_s"] = 1360
    with study_client(args.target, args.server) as client:
        print(f"Tables 4.10/4.11: {len(grid)} campaigns of ten cases, {runs} flights each", file=sys.stderr)
        summaries = run_all(client, specs)
    for title, table, file in (("Table 4.10", TABLE_4_10, "table-4-10.csv"), ("Table 4.11", TABLE_4_11, "table-4-11.csv")):
        printed = printed_cells(table)
        rows = [variant_row({"errors": e, "nominal": n, "sigma": s, "predict": p, "feedback": f}, cells_of(summary, table), printed)
                for (e, n, s, p, f), summary in zip(grid, summaries)]
        report(Path(args.out) / file, title, rows, printed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
