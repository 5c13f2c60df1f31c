"""Writes the schema-3 store fixture (orbitlab.db + jobs.json) with an orbitlab-server built from
a commit before store schema 4 (0562b14 made the one committed here):

    ORBITLAB_SERVER=/path/to/old/build/orbitlab-server \\
        PYTHONPATH=tests/support /usr/bin/python3 tests/data/store-schema3/make_fixture.py OLD_PRESETS_DIR

OLD_PRESETS_DIR holds that commit's clients/examples (the flat inspection layout). The jobs are
shortened presets of every inspection mode family, an orbit job, a cancelled job and one left
running by kill -9; jobs.json records each job's id, the spec submitted and its final state.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
import sys
import time
from pathlib import Path

from orbitlab_server import OrbitlabServer

HERE = Path(__file__).resolve().parent


def shortened(presets: Path, name: str, **inspection) -> dict:
    spec = json.loads((presets / f"{name}.json").read_text())
    if spec.get("duration_s", 0) > 2 * 86400:
        spec["duration_s"] = 2 * 86400
    if 0 < spec.get("sample_interval_s", 0) < 300:  # a small file: a few hundred samples a job
        span = spec.get("duration_s") or 16320  # 0: a control job's longest horizon (Table 4.1's)
        spec["sample_interval_s"] = max(spec["sample_interval_s"], span / 100)
    spec.get("inspection", {}).update(inspection)
    return spec


def main() -> int:
    presets = Path(sys.argv[1])
    specs = {
        "design": shortened(presets, "s1-design-molniya"),
        "design_table": shortened(presets, "s1-table-2-1"),
        "design_family": shortened(presets, "s1-fig-2-1"),
        "size_scan": shortened(presets, "s1-fig-2-8", scan_step_deg=30),
        "passive": shortened(presets, "s1-passive-circular-theta-star"),
        "theta_scan": shortened(presets, "s1-fig-2-14", scan_start_deg=45, scan_end_deg=50, scan_step_deg=2.5),
        "monte_carlo": shortened(presets, "s1-mc-circular-a10km", runs=16),
        "error_sweep": shortened(presets, "s1-fig-2-17"),
        "perturbation_sweep": shortened(presets, "s1-fig-2-12-13", sweep_altitudes_km=[300, 500]),
        "continuous_control": shortened(presets, "s1-table-4-1"),
        "impulse_maintenance": shortened(presets, "s1-table-3-1"),
        "orbit": shortened(presets, "orbit-leo-two-body-1orbit"),
    }
    server = OrbitlabServer("--workers", "1").start()
    jobs = {}
    try:
        for name, spec in specs.items():
            jobs[name] = {"id": server.submit(spec)["id"], "spec": spec}
        for name, job in jobs.items():
            final = server.wait(job["id"], timeout_s=600)
            assert final["state"] == "JOB_STATE_SUCCEEDED", (name, final)
            job["state"] = final["state"]
        cancelled = shortened(presets, "orbit-s0-full-8day")
        jobs["cancelled"] = {"id": server.submit(cancelled)["id"], "spec": cancelled}
        server.request("POST", f"/v1/jobs/{jobs['cancelled']['id']}:cancel")
        jobs["cancelled"]["state"] = server.wait(jobs["cancelled"]["id"])["state"]
        # Left RUNNING by kill -9: a store migrated at its next start must run it again.
        running = shortened(presets, "s1-mc-circular-a10km", runs=400)
        running["duration_s"] = 10 * 86400
        jobs["interrupted"] = {"id": server.submit(running)["id"], "spec": running}
        deadline = time.monotonic() + 60
        while server.wait(jobs["interrupted"]["id"], states=("RUNNING",))["progress"] <= 0:
            assert time.monotonic() < deadline, "the interrupted job never made progress"
            time.sleep(0.05)
        jobs["interrupted"]["state"] = "JOB_STATE_RUNNING"
        server.kill()
        db = server.data_dir / "orbitlab.db"
        connection = sqlite3.connect(db)  # fold the WAL into the one file committed, compactly
        connection.execute("PRAGMA wal_checkpoint(TRUNCATE)")
        connection.execute("VACUUM")
        connection.close()
        shutil.copy(db, HERE / "orbitlab.db")
        (HERE / "jobs.json").write_text(json.dumps(jobs, indent=2) + "\n")
    finally:
        server.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
