"""One campaign's units spread over replicas sharing one PostgreSQL store (#16): real
orbitlab-server processes on 127.0.0.1, a real PostgreSQL 15 started by the test, and one
process on the embedded SQLite store as the reference (it runs the same units, one process).

Leases are short (--lease-s 3, --heartbeat-s 1), as in test_cluster.py."""

from __future__ import annotations

import re
import sys
import threading
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from orbitlab_server import OrbitlabServer, example  # noqa: E402
from postgres import PostgresServer  # noqa: E402
from test_cluster import Cluster, state  # noqa: E402


def campaign(name: str, trials: int, days: float, to_cap: bool = False) -> dict:
    """A Monte Carlo campaign in units of 8 trials; `to_cap`: every trial flies all `days`
    (about 2 ms per trial-day here), else it ends at its t*."""
    spec = example("s1-mc-circular-a10km")
    spec.update(name=name, duration_s=days * 86400)
    spec["inspection"]["monte_carlo"].update(runs=trials, run_to_cap=to_cap)
    # The seeds' RK4 (the preset flies Adams, ~6x faster): units of the length these were sized by.
    spec["inspection"]["flight"] = {"integrator": "INTEGRATOR_RK4"}
    return spec


def result_of(server: OrbitlabServer, job_id: str, fmt: str) -> bytes:
    status, _, body = server.request("GET", f"/v1/jobs/{job_id}/result?format={fmt}", raw=True)
    assert status == 200, (status, body[:200])
    return body


def metric(server: OrbitlabServer, name: str, labels: str = "") -> float:
    """The sum of a metric's samples whose labels contain `labels` (e.g. 'outcome="committed"')."""
    status, _, text = server.request("GET", "/metrics", raw=True)
    assert status == 200, status
    total = 0.0
    for line in text.decode().splitlines():
        match = re.match(rf"^{name}(\{{[^}}]*\}})? (\S+)$", line)
        if match and labels in (match.group(1) or ""):
            total += float(match.group(2))
    return total


def without_job_id(result: bytes, job_id: str) -> bytes:
    """The protobuf Result with its job id (field 1, the only place it occurs) blanked."""
    return result.replace(job_id.encode(), b"")


class ClusterUnitsTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.pg = PostgresServer().start()
        cls.reference = OrbitlabServer("--workers", "2").start()
        cls.references: dict[str, str] = {}

    @classmethod
    def tearDownClass(cls):
        cls.reference.cleanup()
        cls.pg.cleanup()

    def reference_of(self, spec: dict, fmt: str) -> bytes:
        if spec["name"] not in self.references:
            job = self.reference.submit(spec)
            done = self.reference.wait(job["id"], timeout_s=300)
            self.assertEqual(state(done), "SUCCEEDED", done)
            self.references[spec["name"]] = job["id"]
        job_id = self.references[spec["name"]]
        body = result_of(self.reference, job_id, fmt)
        return without_job_id(body, job_id) if fmt == "protobuf" else body

    def assert_same_result(self, server: OrbitlabServer, job_id: str, spec: dict) -> None:
        self.assertEqual(result_of(server, job_id, "csv"), self.reference_of(spec, "csv"))
        self.assertEqual(without_job_id(result_of(server, job_id, "protobuf"), job_id),
                         self.reference_of(spec, "protobuf"))

    def test_a_campaign_over_one_two_and_three_replicas_is_byte_identical(self):
        spec = campaign("spread", 96, 10)
        for count in (1, 2, 3):
            cluster = Cluster(self.pg.create_database(f"units{count}"), count).start()
            try:
                job = cluster.replicas[0].submit(spec)
                self.assertEqual(job.get("units_total"), 12, job)
                final = cluster.wait_all([job["id"]], timeout_s=300)[job["id"]]
                self.assertEqual(state(final), "SUCCEEDED", final)
                self.assertEqual(final.get("units_done"), 12, final)
                committed = [metric(r, "orbitlab_units_finished_total", 'outcome="committed"') for r in cluster.replicas]
                print(f"\n  {count} replica(s): units committed per replica {committed}")
                self.assertEqual(sum(committed), 12)
                if count > 1:
                    self.assertGreater(sum(1 for n in committed if n > 0), 1, committed)
                reader = cluster.replicas[-1]  # any replica serves the result
                self.assert_same_result(reader, job["id"], spec)
            finally:
                cluster.cleanup()

    def test_units_killed_midway_are_run_again_alone_and_the_result_is_unchanged(self):
        spec = campaign("killed", 48, 30, to_cap=True)  # 6 units of about half a second
        cluster = Cluster(self.pg.create_database("units_killed"), 3).start()
        try:
            job_id = cluster.replicas[0].submit(spec)["id"]
            victim = cluster.replicas[1]
            deadline = time.monotonic() + 60
            while metric(victim, "orbitlab_workers_busy") < 1 and time.monotonic() < deadline:
                time.sleep(0.02)
            self.assertEqual(metric(victim, "orbitlab_workers_busy"), 1, "the victim never ran a unit")
            victim.kill()  # kill -9 while it holds a unit
            victim.start(timeout_s=60)
            final = cluster.wait_all([job_id], timeout_s=300)[job_id]
            self.assertEqual(state(final), "SUCCEEDED", final)
            requeued = sum(r.log().count("was interrupted (its lease expired), queued again") for r in cluster.replicas)
            self.assertGreaterEqual(requeued, 1, "no unit of the killed replica was run again")
            self.assert_same_result(cluster.replicas[2], job_id, spec)
        finally:
            cluster.cleanup()

    def test_a_watcher_on_another_replica_sees_each_unit_as_it_commits(self):
        spec = campaign("watched", 48, 30, to_cap=True)  # 6 units of about a second
        cluster = Cluster(self.pg.create_database("units_watch"), 3).start()
        first, second, watcher = cluster.replicas
        try:
            job_id = first.submit(spec)["id"]
            # Beside the watcher, a poller notes when each commit becomes visible in the store.
            visible: dict[int, float] = {}
            stop = threading.Event()

            def poll():
                while not stop.is_set():
                    status, _, job = second.request("GET", f"/v1/jobs/{job_id}")
                    if status == 200:
                        visible.setdefault(job.get("units_done", 0), time.monotonic())
                    time.sleep(0.02)

            poller = threading.Thread(target=poll)
            poller.start()
            try:
                events = watcher.sse_events(job_id, timeout_s=120, timed=True)
            finally:
                stop.set()
                poller.join()
            units = [(data["unit_rows"], at) for kind, data, at in events if kind == "unit_rows"]
            self.assertEqual(state(events[-1][1]["status"]), "SUCCEEDED")
            self.assertEqual(len(units), 6, "every unit, the last ones (merged at once) included")
            self.assertEqual(len({u["unit"] for u, _ in units}), len(units))
            self.assertIn("columns", units[0][0])
            kinds = [kind for kind, _, _ in events]
            self.assertIn("samples", kinds)  # then the merged result, after every unit
            self.assertGreater(kinds.index("samples"), max(i for i, k in enumerate(kinds) if k == "unit_rows"))
            # The k-th unit event against the moment the k-th commit was visible to the poller.
            delays = [at - visible[k + 1] for k, (_, at) in enumerate(units) if k + 1 in visible]
            print(f"\n  unit events after their commits were visible: {', '.join(f'{d:.2f}' for d in delays)} s")
            self.assertTrue(delays)
            self.assertLess(max(delays), 1.0)
        finally:
            cluster.cleanup()

    def test_progress_shows_on_every_replica_and_a_cancel_sent_to_any_stops_every_unit_within_2_s(self):
        spec = campaign("cancelled", 1000, 30, to_cap=True)  # 125 units of half a second
        cluster = Cluster(self.pg.create_database("units_cancel"), 3).start()
        first, watcher, canceller = cluster.replicas
        try:
            job_id = first.submit(spec)["id"]
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                busy = [metric(r, "orbitlab_workers_busy") for r in cluster.replicas]
                _, _, seen = watcher.request("GET", f"/v1/jobs/{job_id}")
                if all(b == 1 for b in busy) and seen.get("units_done", 0) >= 3:
                    break
                time.sleep(0.05)
            self.assertEqual(busy, [1, 1, 1], "every replica runs a unit")
            # Committed units count on a replica that merely watches.
            self.assertEqual(state(seen), "RUNNING")
            self.assertGreater(seen["progress"], 0)
            self.assertLess(seen["units_done"], 125)
            status, _, cancelled = canceller.request("POST", f"/v1/jobs/{job_id}:cancel")
            sent = time.monotonic()
            self.assertEqual(status, 200, cancelled)
            self.assertEqual(state(cancelled), "CANCELLED")
            while time.monotonic() - sent < 5 and any(metric(r, "orbitlab_workers_busy") > 0 for r in cluster.replicas):
                time.sleep(0.02)
            stopped_after = time.monotonic() - sent
            print(f"\n  every unit stopped {stopped_after:.2f} s after the cancel")
            self.assertLess(stopped_after, 2.0)
            # Nothing of it runs again, and it stays cancelled.
            time.sleep(1.5)
            self.assertEqual([metric(r, "orbitlab_workers_busy") for r in cluster.replicas], [0, 0, 0])
            self.assertEqual(state(first.request("GET", f"/v1/jobs/{job_id}")[2]), "CANCELLED")
        finally:
            cluster.cleanup()


if __name__ == "__main__":
    unittest.main()
