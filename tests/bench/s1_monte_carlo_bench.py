"""Benchmark of issues 5 and 17: a 1000-trial Monte Carlo of 30-day J2 passive flights about a
500 km circular target (the preset s1-mc-circular-a10km: Adams-Bashforth-Moulton 8 at 40 s),
through a real server with two workers (both cores busy), every trial propagated the full 30
days (run_to_cap); then a few trials re-run as single-trial jobs of the same seed (first_run = j)
must give identical rows. Not a test: run by hand and report; compare with
--integrator INTEGRATOR_RK4 in the same session.
    PYTHONPATH=build/python:clients/python ORBITLAB_SERVER=build/orbitlab-server \\
        /usr/bin/python3 tests/bench/s1_monte_carlo_bench.py [--runs N] [--step S] [--integrator I]
(--integrator INTEGRATOR_RK4 runs the seeds' RK4 whatever the preset names.)
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--step", type=float, default=None, help="RK4 step [s] (default the engine's 10 s)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--integrator", default=None, help="inspection.flight.integrator (default the preset's)")
    args = parser.parse_args()

    spec = example("s1-mc-circular-a10km")
    spec.update(name="bench", duration_s=30 * 86400)
    trials = spec["inspection"]["monte_carlo"]
    trials.update(runs=args.runs, run_to_cap=True, cycles=[trials["cycles"][0]])
    flight = spec["inspection"].setdefault("flight", {})
    if args.integrator:
        flight["integrator"] = args.integrator
    if args.step:
        flight["step_s"] = args.step
    integrator = flight.get("integrator", "INTEGRATOR_RK4").removeprefix("INTEGRATOR_")
    step = flight.get("step_s", 40 if integrator == "ADAMS8" else 10)
    server = OrbitlabServer("--workers", str(args.workers)).start()
    try:
        start = time.monotonic()
        job = server.submit(spec)
        final = server.wait(job["id"], timeout_s=3600)
        wall = time.monotonic() - start
        assert final["state"] == "JOB_STATE_SUCCEEDED", final
        _, _, result = server.request("GET", f"/v1/jobs/{job['id']}/result")
        rows = {int(float(s["t_s"])): s["values"] for s in result["samples"]}
        assert len(rows) == args.runs
        summary = {m["name"]: m["value"] for m in result["summary"]}
        with open(f"/proc/{server.process.pid}/status") as status:
            peak_kib = next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))
        print(f"server peak RSS (VmHWM) {peak_kib / 1024:.1f} MiB")
        cores = os.cpu_count() or 1
        print(f"{args.runs} trials x 30 days (J2, {integrator} {step} s), {args.workers} workers on {cores} cores: "
              f"{wall:.2f} s wall, {args.runs / wall:.1f} trials/s, {args.runs / wall / min(cores, args.workers):.1f} trials/s per core")
        print(f"t* median {summary['t_star_median_position']:.4f} d, p95 {summary['t_star_p95_position']:.4f} d")
        checked = 0
        for j in sorted({0, args.runs // 3, args.runs - 1}):
            single = json.loads(json.dumps(spec))
            single["inspection"]["monte_carlo"].update(runs=1, first_run=j)
            one = server.submit(single)
            assert server.wait(one["id"], timeout_s=600)["state"] == "JOB_STATE_SUCCEEDED"
            _, _, r = server.request("GET", f"/v1/jobs/{one['id']}/result")
            assert int(float(r["samples"][0]["t_s"])) == j
            assert r["samples"][0]["values"] == rows[j], (j, r["samples"][0]["values"], rows[j])
            checked += 1
        print(f"{checked} trials re-run as single-trial jobs of the same seed: identical")
    finally:
        server.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
