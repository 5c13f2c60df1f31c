"""Seed 001 Tables 4.1-4.9 (Shcherbakov, sections 4.1-4.3): LQR and SDRE without navigation
errors, every printed cell (issue 20). The presets reproduce the tables' maxima, V_x and the
larger |Delta E|; this study judges all twelve printed quantities of every column.

Every variant is one job per preset s1-table-4-1 ... s1-table-4-9 (each with its own cases), all
with one combination of:

  feedback  u computed at each re-solve and held until the next (the presets) or recomputed
            from Delta X every step with the re-solve's gain (`continuous_feedback`)
  density   the presets' (one per altitude, fitted to these tables: 3.5e-11, 6.0e-12, 1.5e-12
            kg/m^3 at 300, 400, 500 km; the thesis prints none) or the engine's static
            exponential atmosphere (Vallado Table 8-4) at the altitude
  energy    |Delta E(t_k)| read as 2 (mu/r^2)|Delta x(t_k)|, what the printed columns hold
            where they are large (the presets' `energy_difference_proxy`), or as the true
            |E_inspector - E_target| (`energy_difference`) (no run)

One combination per table (not per row), judged on every printed cell: per column the maxima
of |Delta x|, |Delta y|, |Delta x'|, |Delta y'|, |u_x|, |u_y|, their values at t_k, V_x and
|Delta E(t_k)|. Writes table-4-<k>.csv (k = 1 ... 9) under --out:

  /usr/bin/python3 clients/studies/shcherbakov_tables_4_1_4_9.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch4
"""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

from study_support import control_variant, preset, report, run_all, study_arguments, study_client, variant_row

# The printed rows, in the thesis's order and units (velocities 1e-2 m/s but Table 4.1's final
# ones, 1e-5 m/s; accelerations 1e-5 m/s^2).
QUANTITIES = ["dx_max", "dy_max", "dx_dot_max", "dy_dot_max", "u_x_max", "u_y_max",
              "dx_final", "dy_final", "dx_dot_final", "dy_dot_final", "delta_v", "energy"]
UNITS = [1, 1, 1e-2, 1e-2, 1e-5, 1e-5, 1, 1, 1e-2, 1e-2, 1, 1]
TABLES = {
    "4-1": (["tk1", "tk2", "tk3"], [
        [4.5, 31.2, 59.4], [6.6, 169.4, 360.2], [0.3, 2, 3.1], [0.6, 6.6, 11.7], [6.8, 6, 9.3], [2.8, 9.6, 16.1],
        [5, 3.3, 4.6], [3.8, 7.5, 10.6], [8.5e-3, 6.3e-3, 9.2e-3], [4.3e-3, 11.5e-3, 19.5e-3], [0.06, 0.12, 0.18],
        [0.03, 0.23, 0.24]]),
    "4-2": (["n6", "n5", "n4"], [
        [7.7, 111.1, 561.2], [16, 34.9, 273.4], [1.3, 27, 103], [1.6, 19, 105], [1.7, 27.4, 86.8], [1.9, 5.5, 22.9],
        [3.2, 111.1, 561.2], [0.1, 34.4, 273.4], [1.3, 27, 103], [0.07, 19, 105], [0.07, 0.41, 1.4], [56, 1900, 9700]]),
    "4-3": (["h300", "h400", "h500"], [
        [697.3, 111.1, 24.6], [230, 34.9, 7.2], [169, 27, 6], [129, 19, 4], [170, 27.4, 6], [34.3, 5.5, 1.2],
        [697.3, 111.1, 24.6], [230, 34.4, 7.2], [169, 27, 6], [129, 19, 4], [2.57, 0.41, 0.09], [12000, 1900, 400]]),
    "4-4": (["x2km", "x5km", "x10km"], [
        [107.8, 111.1, 110.4], [33.2, 34.9, 34.3], [26, 27, 27], [19, 19, 19], [26.6, 27.4, 27.4], [5.3, 5.5, 5.3],
        [107.8, 111.1, 110.4], [33.2, 34.4, 34.3], [26, 27, 27], [19, 19, 19], [0.4, 0.41, 0.41], [1800, 1900, 1900]]),
    "4-5": (["k1e-4", "k1e-5", "k1e-6", "k1e-7", "k1e-8"], [
        [4.6, 4.7, 4.8, 6.1, 9.3], [7.4, 7.5, 8.3, 12.7, 25.5], [0.46, 0.43, 0.45, 0.58, 1.5], [0.7, 0.7, 0.78, 1, 2],
        [23, 8.8, 1.6, 1, 0.9], [4.4, 2.2, 2.1, 1.8, 0.9], [0.1, 0.2, 0.3, 0.7, 2], [0.04, 0.07, 0.2, 0.6, 1.57],
        [0.05, 0.1, 0.2, 0.1, 1.5], [0.01, 0.01, 0.07, 0.08, 0.5], [0.067, 0.063, 0.06, 0.058, 0.05],
        [1.2, 3.5, 6.6, 12.7, 36.2]]),
    "4-6": (["k1e-4", "k1e-5", "k1e-6", "k1e-7", "k1e-8"], [
        [28.9, 29, 29.8, 36.4, 50.3], [57.3, 57.6, 60.9, 87.2, 138.2], [3.1, 3.2, 3.3, 5.1, 9.1], [6.3, 6.3, 6.7, 10.7, 16.5],
        [12, 12.1, 12.3, 14.8, 17.3], [13.1, 12.9, 12.1, 7.2, 10], [0.005, 0.01, 0.06, 0.6, 1.9], [0.005, 0.01, 0.08, 1.85, 25.1],
        [0.008, 0.09, 0.85, 5.1, 9.1], [0.01, 0.1, 1.2, 7.2, 14.1], [0.28, 0.28, 0.27, 0.25, 0.25], [0.05, 0.21, 1, 10, 34]]),
    "4-7": (["lqr_n6", "sdre_n6", "lqr_n5", "sdre_n5", "lqr_n4", "sdre_n4"], [
        [7.7, 36.2, 109, 38.6, 556, 38.3], [16.2, 86.2, 33.7, 108, 270, 145], [13.4, 4.8, 26.7, 6.5, 102, 9.2],
        [16.8, 15.2, 19.5, 30.8, 104, 37.1], [1.7, 17.2, 26.8, 31.9, 86.4, 36], [1.9, 5.4, 5.4, 17.2, 22.8, 17.2],
        [3.1, 1.1, 109, 19.7, 556, 33.4], [0.04, 49.1, 33.7, 108, 270, 144], [1.3, 4.8, 26.6, 4.5, 102, 4.9],
        [0.05, 14.9, 19.5, 30.8, 104, 37], [0.07, 0.37, 0.41, 0.54, 1.39, 0.62], [54, 19, 1890, 340, 9660, 580]]),
    "4-8": (["lqr_h300", "sdre_h300", "lqr_h400", "sdre_h400", "lqr_h500", "sdre_h500"], [
        [684, 226, 109, 38.5, 24.2, 8.6], [225, 668, 33.7, 108, 7, 22.9], [166, 40.1, 2.6, 6.5, 5.9, 1.3],
        [126, 189, 19.5, 30.8, 4.2, 6.4], [170, 200, 26.8, 31.9, 5.9, 6.6], [33.5, 110, 5.3, 17.2, 1.1, 3.5],
        [684, 122, 109, 19.7, 24.2, 3.9], [225, 668, 33.7, 108, 7.1, 22.9], [166, 304, 26.6, 4.5, 5.9, 0.9],
        [126, 189, 19.5, 30.8, 4.2, 6.4], [2.52, 3.29, 0.41, 0.54, 0.09, 0.1], [12240, 2190, 1890, 340, 410, 70]]),
    "4-9": (["lqr_x2km", "sdre_x2km", "lqr_x5km", "sdre_x5km", "lqr_x10km", "sdre_x10km"], [
        [105, 8.7, 109, 38.5, 108, 8.23], [32.5, 23.4, 33.7, 108, 33.5, 21.8], [25.9, 1.4, 26.6, 6.5, 26.4, 1.2],
        [18.9, 6.7, 19.5, 30.8, 19.6, 6.2], [26, 6.9, 26.8, 31.9, 26.8, 6.1], [5.23, 3.69, 5.38, 17.2, 5.23, 3.2],
        [105, 4.3, 109, 19.7, 108, 3.7], [32.5, 23.4, 33.7, 108, 33.5, 21.8], [25.9, 0.8, 26.6, 4.5, 26.4, 0.9],
        [18.9, 6.7, 19.5, 30, 19.5, 6], [0.39, 0.11, 0.4, 0.53, 0.41, 0.1], [1840, 70, 1890, 340, 1900, 60]]),
}
FEEDBACK = {"held": False, "continuous": True}
DENSITY = {"presets'": True, "exponential atmosphere": False}
ENERGY = {"2 (mu/r^2) |dx(t_k)|": "energy_difference_proxy", "true |dE|": "energy_difference"}


def printed_cells(table: str) -> dict:
    labels, rows = TABLES[table]
    return {f"{q}_{label}": rows[i][k] * UNITS[i] for i, q in enumerate(QUANTITIES) for k, label in enumerate(labels)}


def variant_spec(table: str, continuous: bool, fitted_density: bool, name: str, smoke: bool) -> dict:
    spec, campaign = control_variant(preset(f"s1-table-{table}"), name, continuous_feedback=continuous)
    if not fitted_density:
        campaign["control"].pop("density_kg_m3", None)
        for case in campaign["cases"]:
            case.get("control", {}).pop("density_kg_m3", None)
    if smoke:  # a twentieth of the horizon, the re-solves as many
        for case in campaign["cases"]:
            control = case.setdefault("control", {})
            control["horizon_s"] = control.get("horizon_s", campaign["control"].get("horizon_s", 5440)) / 20
    return spec


def cells_of(summary: dict, table: str, energy: str) -> dict:
    values = {}
    for label in TABLES[table][0]:
        for q in QUANTITIES:
            values[f"{q}_{label}"] = abs(summary[f"{energy}_{label}"]) if q == "energy" else summary[f"{q}_{label}"]
    return values


def main() -> int:
    args = study_arguments(__doc__, "shcherbakov-ch4", "Tables 4.2 and 4.7 on a twentieth of the horizon, the presets' choices (a quick check)")
    tables, feedbacks, densities = list(TABLES), list(FEEDBACK), list(DENSITY)
    if args.smoke:
        tables, feedbacks, densities = ["4-2", "4-7"], feedbacks[:1], densities[:1]
    grid = list(itertools.product(tables, feedbacks, densities))
    with study_client(args.target, args.server) as client:
        print(f"Tables 4.1-4.9: {len(grid)} campaigns", file=sys.stderr)
        summaries = run_all(client, [variant_spec(t, FEEDBACK[f], DENSITY[d], f"s1-study-table-{t} {f}/{d}", args.smoke)
                                     for t, f, d in grid])
    for table in tables:
        printed = printed_cells(table)
        rows = [variant_row({"feedback": f, "density": d, "energy": e}, cells_of(summary, table, ENERGY[e]), printed)
                for (t, f, d), summary in zip(grid, summaries) if t == table for e in ENERGY]
        report(Path(args.out) / f"table-{table}.csv", f"Table {table.replace('-', '.')}", rows, printed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
