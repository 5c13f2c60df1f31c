"""Seed 001 Table 4.12 (Shcherbakov, section 4.4): a single-channel law, u_x alone against u_y
alone, re-solved every t_k/N for N = 6, 5, 4; which law brings orbitlab's flights onto the
printed ones (issue 20).

Every variant is one job of the preset s1-table-4-12's six cases, all with one combination of:

  law       SDRE (the preset: section 4.4 builds on 4.2.2's SDRE method) or LQR
  feedback  u computed at each re-solve and held until the next (the preset, what reproduces
            Tables 4.2 and 4.7) or recomputed from Delta X every step (`continuous_feedback`)
  gain      the Riccati equation with the one input (the preset) or the two-channel law's gain
            with the other input dropped (`single_channel_gain`)
  sign      Delta sigma = +0.0242 m^2/kg (the preset: the target's ballistic coefficient the
            larger) or -0.0242

One combination for the table (not per row), judged on its 66 non-zero printed cells: per case
the maxima and final values of |Delta x|, |Delta y|, |Delta x'|, |Delta y'|, the largest u of the
channel used, V_x and |Delta E(t_k)| (the six printed zeros are the unused channel's u, zero by
construction). Writes table-4-12.csv under --out:

  /usr/bin/python3 clients/studies/shcherbakov_table_4_12.py --server build/orbitlab-server \\
      --out docs/data/shcherbakov-ch4
"""

from __future__ import annotations

import sys

from study_support import control_variant, grid_study, preset

# Per case: |dx|max, |dy|max [m], |dx'|max, |dy'|max [1e-2 m/s], |u|max of its channel [1e-5 m/s^2],
# |dx(tk)|, |dy(tk)| [m], |dx'(tk)|, |dy'(tk)| [1e-2 m/s], V_x [m/s], |dE(tk)| [m^2/s^2]
PRINTED = {
    "ux_n6": (34.2, 20.7, 8.35, 8.57, 13.1, 34.2, 20.7, 8.35, 8.57, 0.14, 600),
    "uy_n6": (98.3, 270.6, 81.1, 95, 150, 98.3, 270.6, 81.1, 95, 1.69, 1700),
    "ux_n5": (5.8, 11.1, 0.7, 0.9, 1.4, 5.8, 3.6, 0.6, 0.5, 0.03, 100),
    "uy_n5": (719.4, 662.6, 193.4, 73, 160, 719.4, 662.6, 193.4, 8, 1.77, 12500),
    "ux_n4": (12.6, 13.5, 2.6, 2, 1.5, 12.6, 7.1, 2.6, 2, 0.04, 220),
    "uy_n4": (776.5, 563.2, 185.1, 65.5, 110, 776.5, 548.5, 185.1, 29.2, 1.58, 13490),
}
QUANTITIES = [("dx_max", 1), ("dy_max", 1), ("dx_dot_max", 1e-2), ("dy_dot_max", 1e-2), ("u_max", 1e-5), ("dx_final", 1),
              ("dy_final", 1), ("dx_dot_final", 1e-2), ("dy_dot_final", 1e-2), ("delta_v", 1), ("energy_difference_proxy", 1)]
LAW = {"SDRE": "LAW_SDRE", "LQR": "LAW_LQR"}
FEEDBACK = {"held": False, "continuous": True}
GAIN = {"own Riccati": "SINGLE_CHANNEL_GAIN_OWN_RICCATI", "two-channel, other dropped": "SINGLE_CHANNEL_GAIN_TWO_CHANNEL"}
SIGN = {"+": 1.0, "-": -1.0}


def printed_cells() -> dict:
    return {f"{name}_{label}": value * unit for label, row in PRINTED.items() for (name, unit), value in zip(QUANTITIES, row)}


def variant_spec(base: dict, choice: dict, name: str) -> dict:
    spec, _ = control_variant(base, name, law=LAW[choice["law"]], continuous_feedback=FEEDBACK[choice["feedback"]],
                              single_channel_gain=GAIN[choice["gain"]], ballistic_difference_m2_kg=0.0242 * SIGN[choice["sign"]])
    return spec


def cells_of(summary: dict) -> dict:
    values = {}
    for label in PRINTED:
        for name, _ in QUANTITIES:
            source = ("u_x_max" if label.startswith("ux") else "u_y_max") if name == "u_max" else name
            values[f"{name}_{label}"] = summary[f"{source}_{label}"]
    return values


def main() -> int:
    base = preset("s1-table-4-12")
    return grid_study(__doc__, "shcherbakov-ch4", "the preset and the two-channel gain only (a quick check)", "Table 4.12",
                      {"law": LAW, "feedback": FEEDBACK, "gain": GAIN, "sign": SIGN}, {"law": 1, "feedback": 1, "sign": 1},
                      lambda choice, name: variant_spec(base, choice, name), cells_of, printed_cells(), "table-4-12.csv")


if __name__ == "__main__":
    sys.exit(main())
