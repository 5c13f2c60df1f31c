"""Replicas sharing one PostgreSQL store (#15): real orbitlab-server processes on 127.0.0.1 and a
real PostgreSQL 15 started by the test (tests/support/postgres.py).

Leases are short here (--lease-s 3, --heartbeat-s 1) so that take-overs happen within seconds;
the mechanism is the one of the 30 s default."""

from __future__ import annotations

import hashlib
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example  # noqa: E402
from postgres import PostgresServer  # noqa: E402

LEASE = ["--lease-s", "3", "--heartbeat-s", "1", "--queue-poll-s", "0.2"]


def short_spec(k: int) -> dict:
    """Different small orbit jobs (a fraction of a second each), told apart by their name."""
    spec = example("orbit-leo-j2-1day")
    spec.update(name=f"short-{k}", duration_s=2 * 86400 + 600 * k, sample_interval_s=300)
    spec["orbit"]["step_s"] = 10
    return spec


def streaming_spec(name: str, days: float) -> dict:
    """A job of a few seconds that streams chunks of samples to the store all along."""
    spec = example("orbit-leo-j2-1day")
    spec.update(name=name, duration_s=days * 86400, sample_interval_s=600)
    spec["orbit"]["step_s"] = 1
    return spec


def csv_of(server: OrbitlabServer, job_id: str) -> bytes:
    status, _, body = server.request("GET", f"/v1/jobs/{job_id}/result?format=csv", raw=True)
    assert status == 200, (status, body[:200])
    return body


def state(job: dict) -> str:
    return job["state"].removeprefix("JOB_STATE_")


def ran_on(replica: OrbitlabServer, job_id: str) -> int:
    """How many runs of the job this replica started (from its log)."""
    return replica.log().count(f"job={job_id} tenant=- running")


class Cluster:
    def __init__(self, url: str, count: int, *extra: str):
        self.url = url
        self.extra = extra
        self.replicas = [self.make(k) for k in range(count)]

    def make(self, k: int) -> OrbitlabServer:
        return OrbitlabServer("--store", self.url, "--workers", "1", "--replica-name", f"r{k}", *LEASE, *self.extra)

    def start(self) -> "Cluster":
        for replica in self.replicas:
            replica.start(timeout_s=60)
        return self

    def cleanup(self) -> None:
        for replica in self.replicas:
            replica.cleanup()

    def wait_all(self, ids, timeout_s: float = 120, via: OrbitlabServer | None = None) -> dict:
        deadline = time.monotonic() + timeout_s
        pending, final = set(ids), {}
        while pending and time.monotonic() < deadline:
            server = via or random.choice([r for r in self.replicas if r.process and r.process.poll() is None])
            for job_id in list(pending):
                status, _, job = server.request("GET", f"/v1/jobs/{job_id}")
                if status == 200 and state(job) in ("SUCCEEDED", "FAILED", "CANCELLED"):
                    final[job_id] = job
                    pending.discard(job_id)
            time.sleep(0.1)
        if pending:
            raise AssertionError(f"{len(pending)} jobs did not finish:\n" + self.explain(sorted(pending)[:3]))
        return final

    def explain(self, ids) -> str:
        """Each job's state and every replica's log lines about it: what a failure needs to be read."""
        lines = []
        for job_id in ids:
            status, _, job = self.replicas[0].request("GET", f"/v1/jobs/{job_id}")
            lines.append(f"{job_id}: {status} {job if status != 200 else (state(job), job.get('attempt'), job.get('progress'))}")
            for k, replica in enumerate(self.replicas):
                lines += [f"  r{k}: {line}" for line in replica.log().splitlines() if job_id in line]
        lines.append("store errors and leases lost:")
        for k, replica in enumerate(self.replicas):
            lines += [f"  r{k}: {line}" for line in replica.log().splitlines()
                      if "store failed" in line or "lease" in line][-15:]
        return "\n".join(lines)


class ClusterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.pg = PostgresServer().start()
        # The reference: the same specs run by one process on the embedded SQLite store.
        cls.reference = OrbitlabServer("--workers", "2").start()
        cls.reference_csv: dict[str, bytes] = {}

    @classmethod
    def tearDownClass(cls):
        cls.reference.cleanup()
        cls.pg.cleanup()

    def reference_of(self, spec: dict) -> bytes:
        key = spec["name"]
        if key not in self.reference_csv:
            job = self.reference.submit(spec)
            done = self.reference.wait(job["id"], timeout_s=120)
            self.assertEqual(state(done), "SUCCEEDED", done)
            self.reference_csv[key] = csv_of(self.reference, job["id"])
        return self.reference_csv[key]

    def pg_running(self) -> bool:
        try:
            self.pg.psql("SELECT 1")
            return True
        except Exception:
            return False

    def database(self, name: str) -> str:
        return self.pg.create_database(name)

    def test_three_replicas_share_the_queue_and_agree_with_one_sqlite_process(self):
        cluster = Cluster(self.database("share"), 3).start()
        try:
            specs = [short_spec(k) for k in range(12)]
            ids = []
            for k, spec in enumerate(specs):
                ids.append(cluster.replicas[k % 3].submit(spec)["id"])  # round robin
            final = cluster.wait_all(ids)
            self.assertTrue(all(state(j) == "SUCCEEDED" for j in final.values()), final)
            runs = [sum(ran_on(r, i) for i in ids) for r in cluster.replicas]
            print(f"\n  jobs run per replica: {runs}")
            self.assertEqual(sum(runs), len(ids))  # each job ran once
            self.assertTrue(all(n > 0 for n in runs), runs)
            for spec, job_id in zip(specs, ids):
                reader = random.choice(cluster.replicas)  # any replica serves any result
                self.assertEqual(csv_of(reader, job_id), self.reference_of(spec), spec["name"])
            # A job queued or running elsewhere is watched from any replica (status through the
            # store, then the stored replay).
            watched = cluster.replicas[0].submit(short_spec(99))["id"]
            events = cluster.replicas[2].sse_events(watched, timeout_s=60)
            kinds = [k for k, _ in events]
            self.assertEqual(kinds[-1], "status")
            self.assertEqual(state(events[-1][1]["status"]), "SUCCEEDED")
            self.assertIn("samples", kinds)
        finally:
            cluster.cleanup()

    def test_a_replica_paused_past_its_lease_cannot_touch_the_rerun(self):
        url = self.database("fencing")
        cluster = Cluster(url, 2)
        paused, taker = cluster.replicas
        try:
            paused.start(timeout_s=60)
            # Long enough (0.8 s per 60 days on a fast machine) to be still running when paused.
            spec = streaming_spec("fenced", 400)
            job_id = paused.submit(spec)["id"]
            # Wait until it runs on `paused` and has streamed some chunks.
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:
                _, _, job = paused.request("GET", f"/v1/jobs/{job_id}")
                if state(job) == "RUNNING" and job.get("progress", 0) > 0.02:
                    break
                time.sleep(0.05)
            self.assertEqual(state(job), "RUNNING")
            taker.start(timeout_s=60)
            # Its start-up (done before it listens) took over only expired leases: not this one.
            _, _, job = taker.request("GET", f"/v1/jobs/{job_id}")
            self.assertEqual((state(job), job.get("attempt")), ("RUNNING", 1), job)
            self.assertLess(job.get("progress", 0), 0.5, "the run must still be going when it is paused")
            # A watcher on the paused replica: when its run is abandoned, the watch follows the
            # job on to the re-run's result.
            watched = {}
            watcher = threading.Thread(target=lambda: watched.update(events=paused.sse_events(job_id, timeout_s=120)))
            watcher.start()
            paused.process.send_signal(signal.SIGSTOP)
            try:
                # The lease (3 s) expires on the database's clock; `taker` reaps and re-runs it.
                deadline = time.monotonic() + 30
                while time.monotonic() < deadline:
                    _, _, job = taker.request("GET", f"/v1/jobs/{job_id}")
                    if state(job) == "RUNNING" and job.get("attempt") == 2:
                        break
                    time.sleep(0.05)
                self.assertEqual((state(job), job.get("attempt")), ("RUNNING", 2), job)
            finally:
                paused.process.send_signal(signal.SIGCONT)
            done = cluster.wait_all([job_id], via=taker)[job_id]
            self.assertEqual(state(done), "SUCCEEDED", done)
            self.assertEqual(done["attempt"], 2)
            # The paused replica learnt that it lost the lease and wrote nothing more.
            deadline = time.monotonic() + 20
            while "lease lost" not in paused.log() and time.monotonic() < deadline:
                time.sleep(0.1)
            self.assertIn("lease lost", paused.log())
            self.assertEqual(ran_on(taker, job_id), 1)
            self.assertEqual(csv_of(paused, job_id), self.reference_of(spec))
            self.assertEqual(csv_of(taker, job_id), self.reference_of(spec))
            watcher.join(timeout=120)
            events = watched["events"]
            self.assertEqual(events[-1][0], "status")
            self.assertEqual(state(events[-1][1]["status"]), "SUCCEEDED")
            second = max(k for k, (kind, data) in enumerate(events)
                         if kind == "status" and data["status"].get("attempt") == 2 and state(data["status"]) == "RUNNING")
            after = sum(len(d["samples"].get("samples", [])) for kind, d in events[second:] if kind == "samples")
            rows = self.reference_of(spec).decode().count("\n") - 1
            self.assertEqual(after, rows, "the watch delivers the re-run's samples from its start")
        finally:
            cluster.cleanup()

    def test_replicas_killed_under_load_lose_no_acknowledged_job(self):
        cluster = Cluster(self.database("kills"), 3).start()
        acknowledged: list[tuple[str, dict]] = []
        lock = threading.Lock()
        stop = threading.Event()
        specs = [short_spec(k) for k in range(4)]

        def submitter():
            k = 0
            while not stop.is_set():
                live = [r for r in cluster.replicas if r.process and r.process.poll() is None and r.http_port]
                if live:
                    spec = specs[k % len(specs)]
                    try:
                        status, _, body = random.choice(live).request("POST", "/v1/jobs", spec)
                    except OSError:
                        status = 0  # the replica died while answering: not acknowledged
                    if status == 201:
                        with lock:
                            acknowledged.append((body["id"], spec))
                    k += 1
                time.sleep(0.05)

        thread = threading.Thread(target=submitter)
        thread.start()
        try:
            rng = random.Random(15)
            for cycle in range(20):
                victim = rng.randrange(3)
                cluster.replicas[victim].kill()
                time.sleep(0.3)
                cluster.replicas[victim].start(timeout_s=60)
                time.sleep(0.5)
        finally:
            stop.set()
            thread.join()
        try:
            ids = [i for i, _ in acknowledged]
            print(f"\n  acknowledged {len(ids)} jobs over 20 kill -9 cycles")
            self.assertGreater(len(ids), 50)
            final = cluster.wait_all(ids, timeout_s=300)
            failed = {i: j for i, j in final.items() if state(j) != "SUCCEEDED"}
            self.assertEqual(failed, {})
            reader = cluster.replicas[0]
            for job_id, spec in acknowledged:
                self.assertEqual(csv_of(reader, job_id), self.reference_of(spec), job_id)
        finally:
            cluster.cleanup()

    def test_the_database_away_for_ten_seconds_answers_503_and_loses_nothing(self):
        cluster = Cluster(self.database("away"), 2).start()
        a, b = cluster.replicas
        try:
            before = [a.submit(short_spec(k))["id"] for k in range(3)]
            running = b.submit(streaming_spec("across-outage", 30))["id"]
            self.pg.stop()
            self.addCleanup(lambda: self.pg.start() if not self.pg_running() else None)
            t0 = time.monotonic()
            refused = 0
            while time.monotonic() - t0 < 10:
                status, _, body = a.request("POST", "/v1/jobs", short_spec(50))
                if status == 503:
                    refused += 1
                    self.assertEqual(body["error"]["status"], "UNAVAILABLE", body)
                else:
                    self.fail(f"a submission was answered {status} while the database was away")
                self.assertEqual(a.request("GET", "/healthz")[0], 200)  # liveness never depends on it
                # Ready all the same (every replica would be unready: README "Running a cluster"),
                # and saying why.
                status, _, ready = a.request("GET", "/readyz")
                self.assertEqual(status, 200, ready)
                self.assertEqual(ready["store"], "unreachable", ready)
                time.sleep(0.2)
            self.assertGreater(refused, 5)
            self.assertEqual(b.request("GET", f"/v1/jobs/{before[0]}")[0], 503)
            self.pg.start()
            after = a.submit(short_spec(51))["id"]
            final = cluster.wait_all(before + [running, after], timeout_s=180)
            self.assertTrue(all(state(j) == "SUCCEEDED" for j in final.values()),
                            {i: (state(j), j.get("error")) for i, j in final.items()})
            self.assertEqual(csv_of(a, running), self.reference_of(streaming_spec("across-outage", 30)))
        finally:
            cluster.cleanup()


    def test_a_sqlite_store_moves_into_postgresql_with_its_tenants_and_results(self):
        tokens = {"red": "red-token-0123456789", "blue": "blue-token-0123456789", "ops": "ops-token-0123456789"}
        config = Path(self.reference.data_dir) / "import-tokens.json"
        config.write_text(json.dumps([{"tenant": t, "token_sha256": hashlib.sha256(v.encode()).hexdigest(),
                                       "admin": t == "ops"} for t, v in tokens.items()]))
        source = OrbitlabServer("--workers", "1", "--tokens", str(config)).start()
        try:
            submitted = []  # (tenant, id, spec)
            for k in range(4):
                tenant = "red" if k % 2 else "blue"
                source.token = tokens[tenant]
                spec = short_spec(k)
                submitted.append((tenant, source.submit(spec)["id"], spec))
            source.token = tokens["ops"]
            for _, job_id, _ in submitted:
                self.assertEqual(state(source.wait(job_id, timeout_s=60)), "SUCCEEDED")
            source.token = tokens["blue"]
            queued = source.submit(streaming_spec("cancelled-in-source", 60))["id"]
            source.request("POST", f"/v1/jobs/{queued}:cancel")
            source.wait(queued)
            # Cancelled while it ran, it keeps a partial result, which moves with it.
            partial = source.request("GET", f"/v1/jobs/{queued}/result")[0] == 200
            source.token = tokens["ops"]
            listed = [j["id"] for j in source.request("GET", "/v1/jobs?page_size=50")[2]["jobs"]]
            source.stop()

            url = self.database("imported")
            command = [source.binary, "--import-sqlite", str(source.data_dir), "--store", url]
            first = subprocess.run(command, capture_output=True, text=True, timeout=120)
            self.assertEqual(first.returncode, 0, first.stderr)
            self.assertIn(f"imported 5 jobs ({4 + partial} results", first.stdout)
            again = subprocess.run(command, capture_output=True, text=True, timeout=120)
            self.assertIn("imported 0 jobs", again.stdout)
            self.assertIn("5 already there", again.stdout)

            replica = OrbitlabServer("--store", url, "--tokens", str(config), *LEASE).start(timeout_s=60)
            try:
                replica.token = tokens["ops"]
                self.assertEqual([j["id"] for j in replica.request("GET", "/v1/jobs?page_size=50")[2]["jobs"]], listed)
                for tenant, job_id, spec in submitted:
                    replica.token = tokens[tenant]
                    self.assertEqual(csv_of(replica, job_id), self.reference_of(spec))
                    replica.token = tokens["red" if tenant == "blue" else "blue"]
                    self.assertEqual(replica.request("GET", f"/v1/jobs/{job_id}")[0], 404)  # still not theirs
                replica.token = tokens["blue"]
                self.assertEqual(state(replica.request("GET", f"/v1/jobs/{queued}")[2]), "CANCELLED")
                self.assertEqual(replica.request("GET", f"/v1/jobs/{queued}/result")[0], 200 if partial else 409)
            finally:
                replica.cleanup()
        finally:
            source.cleanup()


    def test_the_kubernetes_config_runs_a_replica_and_kedas_query_counts_its_queue(self):
        import yaml  # Debian's python3-yaml
        kube = Path(__file__).resolve().parents[2] / "deploy" / "kubernetes"
        config_map = yaml.safe_load((kube / "base" / "configmap.yaml").read_text())
        scaled = list(yaml.safe_load_all((kube / "overlays" / "keda" / "scaledobject.yaml").read_text()))
        query = next(d for d in scaled if d["kind"] == "ScaledObject")["spec"]["triggers"][0]["metadata"]["query"]
        conf = Path(self.reference.data_dir) / "k8s-orbitlab.conf"
        conf.write_text(config_map["data"]["orbitlab.conf"])
        url = self.database("kube")
        # The file's every key is a flag this server takes; flags given here override its store
        # and leases (the test's database, short leases).
        replica = OrbitlabServer("--config", str(conf), "--store", url, "--workers", "1", *LEASE).start(timeout_s=60)
        try:
            ids = [replica.submit(streaming_spec(f"keda-{k}", 200))["id"] for k in range(3)]
            # A campaign's units count one by one (queued behind the jobs: the oldest work first).
            campaign = example("s1-mc-circular-a10km")
            campaign["inspection"]["monte_carlo"]["runs"] = 48
            campaign_job = replica.submit(campaign)
            self.assertEqual(campaign_job["units_total"], 6)
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline:
                states = [state(replica.request("GET", f"/v1/jobs/{i}")[2]) for i in ids]
                if "RUNNING" in states:
                    break
                time.sleep(0.05)
            counted = int(self.pg.psql(query, database="kube"))
            self.assertEqual(counted, sum(s in ("QUEUED", "RUNNING") for s in states) + 6, states)
            self.assertGreaterEqual(counted, 8)
            for i in ids + [campaign_job["id"]]:
                replica.request("POST", f"/v1/jobs/{i}:cancel")
            # A Host from the Service's DNS name is answered (allowed-hosts in the ConfigMap).
            status, _, _ = replica.request("GET", "/v1/jobs", headers={"Host": "orbitlab-http.default.svc"})
            self.assertEqual(status, 200)
        finally:
            replica.cleanup()


    def test_a_pg_dump_backup_restores_into_a_working_store(self):
        # README "Running a cluster", Backups: the commands as written there.
        url = self.database("backed_up")
        replica = OrbitlabServer("--store", url, *LEASE).start(timeout_s=60)
        try:
            specs = [short_spec(k) for k in range(3)]
            ids = [replica.submit(s)["id"] for s in specs]
            for i in ids:
                self.assertEqual(state(replica.wait(i, timeout_s=60)), "SUCCEEDED")
            dump = Path(replica.data_dir) / "orbitlab.dump"
            subprocess.run(["pg_dump", "--format=custom", f"--file={dump}", url], check=True, timeout=120)
        finally:
            replica.kill()
        restored = self.database("restored")
        subprocess.run(["pg_restore", "--no-owner", f"--dbname={restored}", str(dump)], check=True, timeout=120)
        again = OrbitlabServer("--store", restored, *LEASE).start(timeout_s=60)
        try:
            for spec, job_id in zip(specs, ids):
                self.assertEqual(csv_of(again, job_id), self.reference_of(spec))
            # The restored store takes new work (its sequences came back with it).
            new = again.submit(short_spec(7))["id"]
            self.assertEqual(state(again.wait(new, timeout_s=60)), "SUCCEEDED")
        finally:
            again.cleanup()
            replica.cleanup()


    def test_the_password_comes_from_a_file_or_pgpassfile_never_the_command_line(self):
        self.database("secret")
        self.pg.require_password("orbitlab_pw", "s3cret-pw", "secret")
        url = f"postgresql://orbitlab_pw@127.0.0.1:{self.pg.port}/secret"
        directory = Path(self.reference.data_dir)
        # In the URL: refused before anything connects.
        bad = subprocess.run([self.reference.binary, "--store", url.replace("orbitlab_pw@", "orbitlab_pw:s3cret-pw@")],
                             capture_output=True, text=True, timeout=30)
        self.assertNotEqual(bad.returncode, 0)
        self.assertIn("must not hold a password", bad.stderr)
        # A wrong one: the database refuses, and the start fails at once with the reason (waiting
        # for the database would not change it).
        (directory / "pw").write_text("wrong\n")
        wrong = OrbitlabServer("--store", url, "--store-password-file", str(directory / "pw"), *LEASE)
        t0 = time.monotonic()
        with self.assertRaises(RuntimeError) as refused:
            wrong.start(timeout_s=90)
        self.assertIn("password authentication failed", str(refused.exception))
        self.assertLess(time.monotonic() - t0, 30)
        wrong.cleanup()
        # --store-password-file.
        (directory / "pw").write_text("s3cret-pw\n")
        replica = OrbitlabServer("--store", url, "--store-password-file", str(directory / "pw"), *LEASE).start(timeout_s=60)
        try:
            job = replica.submit(short_spec(1))["id"]
            self.assertEqual(state(replica.wait(job, timeout_s=60)), "SUCCEEDED")
        finally:
            replica.cleanup()
        # libpq's PGPASSFILE (mode 0600, as libpq requires).
        passfile = directory / "pgpass"
        passfile.write_text(f"127.0.0.1:{self.pg.port}:secret:orbitlab_pw:s3cret-pw\n")
        passfile.chmod(0o600)
        os.environ["PGPASSFILE"] = str(passfile)
        try:
            replica = OrbitlabServer("--store", url, *LEASE).start(timeout_s=60)
            try:
                self.assertEqual(state(replica.wait(job, timeout_s=10)), "SUCCEEDED")
            finally:
                replica.cleanup()
        finally:
            del os.environ["PGPASSFILE"]


if __name__ == "__main__":
    unittest.main()
