"""Benchmark (not a test): one campaign's units spread over replicas (#16, README "Running a
cluster"). A 1000-trial Monte Carlo (every trial flown its full 30 days, 125 units of 8 trials)
runs on 1, 2 and 3 replicas of --workers 1 sharing one PostgreSQL; then a campaign of units that
do almost nothing (trials of 10 minutes, well under a millisecond a unit) on 3 replicas of 2
workers: the rate at which the store hands out and takes back units, its ceiling. Prints wall time, speed-up over one replica, the units' share of
store time (claim + commit, from the replicas' /metrics) in ms per unit, and the tiny units'
rate. The reference at the top is one process on the embedded SQLite store with 1 worker.
  PYTHONPATH=build/python:clients/python /usr/bin/python3 tests/bench/cluster_units_bench.py [TRIALS] [--ceiling-only]"""

import re
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example  # noqa: E402
from postgres import PostgresServer  # noqa: E402


def campaign(name: str, trials: int, days: float, to_cap: bool) -> dict:
    spec = example("s1-mc-circular-a10km")
    spec.update(name=name, duration_s=days * 86400)
    spec["inspection"]["monte_carlo"].update(runs=trials, run_to_cap=to_cap)
    # The seeds' RK4 (the preset flies Adams, ~6x faster): units of the length these were sized by.
    spec["inspection"]["flight"] = {"integrator": "INTEGRATOR_RK4"}
    return spec


def metric(server: OrbitlabServer, name: str) -> float:
    _, _, text = server.request("GET", "/metrics", raw=True)
    total = 0.0
    for line in text.decode().splitlines():
        match = re.match(rf"^{name}(\{{[^}}]*\}})? (\S+)$", line)
        if match:
            total += float(match.group(2))
    return total


def run(replicas: list[OrbitlabServer], spec: dict) -> dict:
    t0 = time.monotonic()
    job = replicas[0].submit(spec)
    done = replicas[0].wait(job["id"], timeout_s=3600)
    wall = time.monotonic() - t0
    assert done["state"].endswith("SUCCEEDED"), done
    units = done.get("units_total", 0)
    store_s = sum(metric(r, "orbitlab_unit_store_seconds_sum") for r in replicas)
    unit_s = sum(metric(r, "orbitlab_unit_run_seconds_sum") for r in replicas)
    per_replica = [metric(r, "orbitlab_units_finished_total") for r in replicas]
    return {"wall": wall, "units": units, "store_ms": 1e3 * store_s / max(units, 1),
            "unit_ms": 1e3 * unit_s / max(units, 1), "per_replica": per_replica}


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    ceiling_only = "--ceiling-only" in sys.argv
    trials = int(args[0]) if args else 1000
    lease = ["--lease-s", "30", "--heartbeat-s", "10", "--queue-poll-s", "0.5"]
    spec = campaign("bench-mc", trials, 30, to_cap=True)
    if not ceiling_only:
        with_sqlite = OrbitlabServer("--workers", "1").start()
        try:
            single = run([with_sqlite], spec)
        finally:
            with_sqlite.cleanup()
        print(f"SQLite, 1 process x 1 worker: {single['wall']:.1f} s, {single['units']} units, "
              f"{single['unit_ms']:.0f} ms per unit, store {single['store_ms']:.2f} ms per unit")

    pg = PostgresServer().start()
    try:
        results = {}
        for count in () if ceiling_only else (1, 2, 3):
            url = pg.create_database(f"bench{count}")
            replicas = [OrbitlabServer("--store", url, "--workers", "1", "--replica-name", f"r{k}", *lease)
                        for k in range(count)]
            try:
                for r in replicas:
                    r.start(timeout_s=60)
                results[count] = run(replicas, spec)
            finally:
                for r in replicas:
                    r.cleanup()
            r = results[count]
            print(f"PostgreSQL, {count} replica(s) x 1 worker: {r['wall']:.1f} s, speed-up "
                  f"{results[1]['wall'] / r['wall']:.2f}x, {r['unit_ms']:.0f} ms per unit, "
                  f"store {r['store_ms']:.2f} ms per unit, units per replica {r['per_replica']}")

        # Units so small that the store is the work: the rate one database sustains.
        url = pg.create_database("bench_tiny")
        replicas = [OrbitlabServer("--store", url, "--workers", "2", "--replica-name", f"t{k}", *lease)
                    for k in range(3)]
        try:
            for r in replicas:
                r.start(timeout_s=60)
            tiny = run(replicas, campaign("bench-tiny", 8 * 2000, 600 / 86400, to_cap=True))
        finally:
            for r in replicas:
                r.cleanup()
        print(f"PostgreSQL, near-empty units, 3 replicas x 2 workers: {tiny['units']} units in {tiny['wall']:.1f} s = "
              f"{tiny['units'] / tiny['wall']:.0f} units/s, {tiny['unit_ms']:.1f} ms per unit, "
              f"store {tiny['store_ms']:.2f} ms per unit")
    finally:
        pg.cleanup()


if __name__ == "__main__":
    main()
