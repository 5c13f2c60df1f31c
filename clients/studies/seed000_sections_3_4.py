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

import argparse
import copy
import csv
import itertools
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(REPO / "clients" / "python"), str(REPO / "build" / "python")]
from orbitlab_client import JobState, OrbitlabClient  # noqa: E402

EXAMPLES = REPO / "clients" / "examples"
PRINTED_SEARCH = {"gamma": 0.06, "delta": 1.34, "beta": -0.07, "omega1": -1.35e-5, "omega2": 0.0655, "omega3": 8.68e-6}
PRINTED_A0 = {"gamma": -0.002, "delta": 0.801, "beta": -0.005}
EPOCHS = {"UTC+3": "2007-09-21T09:10:34Z", "UTC+4": "2007-09-21T08:10:34Z"}
CD_A_M = [0.905e-3, 1.81e-3, 3.62e-3]
OMEGA0 = {"mean motion": None, "printed 1.125e-3": 1.125e-3}
PARTIALS = {"motion without aero": "SEARCH_PARTIALS_MOTION_WITHOUT_AERO",
            "full motion, aero terms dropped": "SEARCH_PARTIALS_FULL_MOTION_WITHOUT_AERO_TERMS",
            "exact": "SEARCH_PARTIALS_EXACT"}
WITHIN = 0.10


def preset(name: str) -> dict:
    spec = json.loads((EXAMPLES / f"{name}.json").read_text())
    spec.pop("description", None)
    return spec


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


def judged(values: dict, printed: dict) -> dict:
    """Per printed cell the relative difference; the cells within 10 % and the largest."""
    differences = {k: abs(values[k] - p) / abs(p) for k, p in printed.items()}
    return {"differences": differences, "within": sum(d <= WITHIN for d in differences.values()),
            "largest": max(differences.values())}


def run_all(client: OrbitlabClient, specs: list[dict]) -> list[dict]:
    """Submits every spec, waits for each, returns its summary as name -> value."""
    jobs = [client.submit(spec).id for spec in specs]
    summaries = []
    for k, job_id in enumerate(jobs):
        final = client.wait(job_id)
        if final.state != JobState.SUCCEEDED:
            raise RuntimeError(f"{specs[k]['name']}: {final.state} {final.error}")
        summaries.append({name: value for name, (value, _) in client.result(job_id).summary_dict().items()})
        print(f"  {k + 1}/{len(jobs)} {specs[k]['name']}", file=sys.stderr)
    return summaries


def write_table(path: Path, rows: list[dict], printed: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(printed)
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["variant", "epoch", "cd_area_over_mass_m2_kg", "omega0", "partials", "start", *keys,
                      *[f"rel_diff_{k}" for k in keys], "cells_within_10pct", "largest_rel_diff"])
        out.writerow(["printed", "", "", "", "", "", *[printed[k] for k in keys], *[""] * len(keys), "", ""])
        for r in rows:
            out.writerow([r["variant"], r["epoch"], r["cd_a_m"], r["omega0"], r["partials"], r.get("start", ""),
                          *[repr(r["values"][k]) for k in keys], *[f"{r['judged']['differences'][k]:.4g}" for k in keys],
                          r["judged"]["within"], f"{r['judged']['largest']:.4g}"])


def best(rows: list[dict]) -> dict:
    return max(rows, key=lambda r: (r["judged"]["within"], -r["judged"]["largest"]))


def start_server(binary: str) -> tuple[subprocess.Popen, str]:
    data = Path(tempfile.mkdtemp(prefix="orbitlab-study-"))
    process = subprocess.Popen([binary, "--http-listen", "127.0.0.1:0", "--grpc-listen", "127.0.0.1:0",
                                "--data-dir", str(data), "--workers", "2"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ports = data / "ports.json"
    deadline = time.monotonic() + 30
    while not ports.exists():
        if process.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError("the server did not start")
        time.sleep(0.05)
    return process, f"127.0.0.1:{json.loads(ports.read_text())['grpc']}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--target", help="host:port of a running server's gRPC")
    parser.add_argument("--server", default=str(REPO / "build" / "orbitlab-server"), help="binary to start on loopback")
    parser.add_argument("--out", default=str(REPO / "docs" / "data" / "seed000-sections-3-4"))
    parser.add_argument("--smoke", action="store_true",
                        help="the reference epoch, C_D A/m and omega_0 with two readings of the partials only (a quick check)")
    args = parser.parse_args()
    epochs, cds, omegas, partials = list(EPOCHS), CD_A_M, list(OMEGA0), list(PARTIALS)
    if args.smoke:
        epochs, cds, omegas, partials = ["UTC+3"], [1.81e-3], ["mean motion"], partials[:2]
    process = None
    target = args.target
    if not target:
        process, target = start_server(args.server)
    try:
        with OrbitlabClient(target, timeout_s=120) as client:
            grid = list(itertools.product(epochs, cds, omegas, partials))
            search_base = preset("s0-passive-search")
            names = [f"{e}/cd{c:g}/{w}/{p}" for e, c, w, p in grid]
            print(f"section 3: {len(grid)} searches", file=sys.stderr)
            searches = run_all(client, [variant_spec(search_base, e, c, OMEGA0[w], "s0-study-search " + n, p)
                                        for (e, c, w, p), n in zip(grid, names)])
            search_rows = [{"variant": n, "epoch": e, "cd_a_m": c, "omega0": w, "partials": p, "values": s,
                            "judged": judged(s, PRINTED_SEARCH)} for (e, c, w, p), n, s in zip(grid, names, searches)]

            # Section 4: omega_0 does not enter the passive motion, only the search's T.
            averaging_base = preset("s0-a0-averaging")
            a0_grid, a0_specs = [], []
            for row in search_rows:
                if row["omega0"] != "mean motion":
                    continue
                for start in ("printed", "own search"):
                    if start == "printed" and row["partials"] != "motion without aero":
                        continue  # the same averaging as the first partials' row
                    label = f"{row['epoch']}/cd{row['cd_a_m']:g}/" + ("printed" if start == "printed" else f"search with {row['partials']}")
                    spec = variant_spec(averaging_base, row["epoch"], row["cd_a_m"], None, "s0-study-a0 " + label)
                    if start == "own search":
                        s = row["values"]
                        spec["attitude_analysis"]["initial_angles_deg"] = [s["gamma"], s["delta"], s["beta"]]
                        spec["attitude_analysis"]["initial_rates_deg_s"] = [s["omega1"], s["omega2"], s["omega3"]]
                    a0_grid.append((label, row["epoch"], row["cd_a_m"], "" if start == "printed" else row["partials"], start))
                    a0_specs.append(spec)
            print(f"section 4: {len(a0_specs)} averagings", file=sys.stderr)
            averages = run_all(client, a0_specs)
            a0_rows = [{"variant": n, "epoch": e, "cd_a_m": c, "omega0": "", "partials": p, "start": st, "values": a,
                        "judged": judged(a, PRINTED_A0)} for (n, e, c, p, st), a in zip(a0_grid, averages)]
    finally:
        if process:
            process.terminate()
            process.wait(timeout=30)

    out = Path(args.out)
    write_table(out / "passive-search.csv", search_rows, PRINTED_SEARCH)
    write_table(out / "a0-averaging.csv", a0_rows, PRINTED_A0)
    for title, rows, printed in (("section 3", search_rows, PRINTED_SEARCH), ("section 4", a0_rows, PRINTED_A0)):
        default = next(r for r in rows if r["epoch"] == "UTC+3" and r["cd_a_m"] == 1.81e-3
                       and r["omega0"] in ("mean motion", "") and r.get("start", "printed") == "printed"
                       and r["partials"] in ("motion without aero", ""))
        top = best(rows)
        print(f"\n{title}: best variant {top['variant']} ({top['judged']['within']} of {len(printed)} cells within 10 %)")
        print("| cell | paper | reference: UTC+3, 1.81e-3, mean motion, motion without aero, printed start | best variant |")
        print("|---|---|---|---|")
        for k, p in printed.items():
            print(f"| {k} | {p:g} | {default['values'][k]:.4g} | {top['values'][k]:.4g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
