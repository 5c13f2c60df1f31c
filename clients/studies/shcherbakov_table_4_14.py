"""Seed 001 Table 4.14 (Shcherbakov, section 4.4): SamSat-M with one electric thruster of Table
4.13 firing to nadir only, on 300, 400 and 500 km targets, against no control; which thruster
model brings orbitlab's V_x and |Delta E(t_k)| onto the printed ones (issue 20).

Every variant is one job of the preset s1-table-4-14's fifteen cases (four thrusters and none
per altitude), all with one combination of:

  thrust    how the thruster gives the law's u: throttled, clipped at its limit (the preset), or
            on/off at the limit whenever the law asks for any thrust, or when it asks for at
            least half of it (`thrust_model`)
  level     the limit as Table 4.13 prints it in mm/s^2 (the preset) or as its thrust / 4.5 kg
            (they differ for BET-1mN: 0.02 printed, 0.16 from 0.7 mN)
  law       SDRE (the preset: "the rest as in the study above", section 4.4's SDRE) or LQR
  feedback  u held between the N = 5 re-solves (the preset) or recomputed every step
  sign      Delta sigma = +0.0242 m^2/kg (the preset) or -0.0242: with the other sign the law
            asks for zenith thrust, which a nadir thruster cannot give
  density   the presets' (one per altitude, fitted to Tables 4.2-4.9; the uncontrolled column
            comes out 8483 / 1456 / 364 against 8410 / 1440 / 330) or scaled to make that column
            the printed one (the drift is linear in the density: x 0.991 / 0.989 / 0.907)

One combination for the table,
judged on its 27 printed cells (V_x of each thruster, |Delta E| of each thruster and of none, by
altitude). Writes table-4-14.csv under --out:

  /usr/bin/python3 clients/studies/shcherbakov_table_4_14.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch4
"""

from __future__ import annotations

import sys

from study_support import control_variant, grid_study, preset

THRUSTERS = {"rit10evo": ("RIT 10 EVO", 5e-3), "cht": ("CHT", 1e-3), "um1": ("U-M1", 0.78e-3), "bet1mn": ("BET-1mN", 0.7e-3)}
MASS_KG = 4.5  # SamSat-M (Table 4.13's accelerations are thrust / this, except BET-1mN's)
# Per altitude: V_x [m/s] per thruster (Table 4.14's order), then |dE| [m^2/s^2] per thruster and none
PRINTED = {300: ((1.7, 0.7, 0.6, 0.1), (1700, 3140, 4360, 7900, 8410)),
           400: ((0.44, 0.32, 0.27, 0.06), (1640, 720, 270, 940, 1440)),
           500: ((0.07, 0.07, 0.07, 0.04), (190, 190, 190, 60, 330))}
THRUST = {"throttled": "THRUST_MODEL_THROTTLED", "on/off": "THRUST_MODEL_ON_OFF", "on/off nearest": "THRUST_MODEL_ON_OFF_NEAREST"}
LEVEL = {"printed mm/s^2": False, "thrust / 4.5 kg": True}
SIGN = {"+": 1.0, "-": -1.0}
UNCONTROLLED = {300: 8483.251967313508, 400: 1455.7485711033798, 500: 363.96400594506827}  # the presets' density
DENSITY = {"presets'": {h: 1.0 for h in PRINTED}, "fitted to u_x = 0": {h: PRINTED[h][1][4] / UNCONTROLLED[h] for h in PRINTED}}
LAW = {"SDRE": "LAW_SDRE", "LQR": "LAW_LQR"}
FEEDBACK = {"held": False, "continuous": True}


def printed_cells() -> dict:
    cells = {}
    for h, (dv, de) in PRINTED.items():
        for k, thruster in enumerate(THRUSTERS):
            cells[f"delta_v_{thruster}_h{h}"] = dv[k]
        for k, thruster in enumerate([*THRUSTERS, "none"]):
            cells[f"energy_{thruster}_h{h}"] = de[k]
    return cells


def variant_spec(base: dict, choice: dict, name: str) -> dict:
    spec, campaign = control_variant(base, name, law=LAW[choice["law"]], continuous_feedback=FEEDBACK[choice["feedback"]],
                                     thrust_model=THRUST[choice["thrust"]], ballistic_difference_m2_kg=0.0242 * SIGN[choice["sign"]])
    for case in campaign["cases"]:
        case["control"]["density_kg_m3"] *= DENSITY[choice["density"]][case["perigee_altitude_km"]]
        thruster = case["label"].split("_")[0]
        if LEVEL[choice["level"]] and thruster in THRUSTERS:
            del case["control"]["thruster"]
            case["control"]["max_accel_m_s2"] = THRUSTERS[thruster][1] / MASS_KG
    return spec


def cells_of(summary: dict) -> dict:
    values = {}
    for h in PRINTED:
        for thruster in THRUSTERS:
            values[f"delta_v_{thruster}_h{h}"] = summary[f"delta_v_{thruster}_h{h}"]
        for thruster in [*THRUSTERS, "none"]:
            values[f"energy_{thruster}_h{h}"] = summary[f"energy_difference_proxy_{thruster}_h{h}"]
    return values


def main() -> int:
    base = preset("s1-table-4-14")
    return grid_study(__doc__, "shcherbakov-ch4", "the three thrust models of the preset's law only (a quick check)", "Table 4.14",
                      {"thrust": THRUST, "level": LEVEL, "law": LAW, "feedback": FEEDBACK, "sign": SIGN, "density": DENSITY},
                      {"level": 1, "law": 1, "feedback": 1, "sign": 1, "density": 1},
                      lambda choice, name: variant_spec(base, choice, name), cells_of, printed_cells(), "table-4-14.csv")


if __name__ == "__main__":
    sys.exit(main())
