"""Durability: kill -9 and restart, graceful SIGTERM, and an unusable data directory, against a
real server. Every acknowledged job survives; finished results are intact; interrupted runs
are re-run (attempt counter) and give bit-identical results."""

import random
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example, long_orbit_spec  # noqa: E402

from orbitlab.v1 import orbitlab_pb2 as pb  # noqa: E402  (generated into build/python)


def medium_spec(name):
    """Roughly 0.5-1 s of engine work with 577 samples."""
    spec = example("orbit-leo-j2-1day")
    spec.update(name=name, duration_s=4 * 86400, sample_interval_s=600)
    spec["orbit"]["step_s"] = 0.5
    return spec


class RestartTest(unittest.TestCase):
    def setUp(self):
        self.server = OrbitlabServer("--workers", "1")

    def tearDown(self):
        self.server.cleanup()

    def restart(self):
        self.server.start()

    def test_kill_9_loses_nothing_and_reruns_the_interrupted_job(self):
        s = self.server.start()
        finished = s.submit(example("orbit-leo-two-body-1orbit"))
        self.assertEqual(s.wait(finished["id"])["state"], "JOB_STATE_SUCCEEDED")
        finished_result = s.request("GET", f"/v1/jobs/{finished['id']}/result", raw=True)[2]
        interrupted = s.submit(medium_spec("interrupted"))
        queued = s.submit(example("orbit-leo-two-body-1orbit"))
        s.wait(interrupted["id"], states=("RUNNING",))
        s.kill()

        self.restart()
        _, _, listing = s.request("GET", "/v1/jobs")
        self.assertEqual({j["id"] for j in listing["jobs"]},
                         {finished["id"], interrupted["id"], queued["id"]})
        self.assertEqual(s.request("GET", f"/v1/jobs/{finished['id']}/result", raw=True)[2],
                         finished_result)
        rerun = s.wait(interrupted["id"])
        self.assertEqual(rerun["state"], "JOB_STATE_SUCCEEDED", rerun)
        self.assertEqual(rerun["attempt"], 2)
        self.assertEqual(s.wait(queued["id"])["state"], "JOB_STATE_SUCCEEDED")

        # The re-run equals an uninterrupted run of the same spec, bit for bit.
        fresh = s.submit(medium_spec("interrupted"))
        self.assertEqual(s.wait(fresh["id"])["state"], "JOB_STATE_SUCCEEDED")
        a = s.request("GET", f"/v1/jobs/{interrupted['id']}/result?format=csv", raw=True)[2]
        b = s.request("GET", f"/v1/jobs/{fresh['id']}/result?format=csv", raw=True)[2]
        self.assertEqual(a, b)
        self.assertEqual(a.count(b"\n"), 1 + 577)

    def test_repeated_kill_9_during_submissions_keeps_every_acknowledged_job(self):
        rng = random.Random(20261213)  # fixed: the same kill moments on every run
        acknowledged = []
        # Five kills can interrupt one job five times; allow that many attempts so that every
        # job must end SUCCEEDED (the give-up rule is tested in the job manager's unit tests).
        s = OrbitlabServer("--workers", "1", "--max-attempts", "10", data_dir=self.server.data_dir)
        self.addCleanup(s.kill)  # the data directory belongs to self.server
        for _ in range(5):
            s.start()
            for k in range(3):
                spec = medium_spec(f"loop-{len(acknowledged)}") if k == 0 else \
                    example("orbit-leo-two-body-1orbit")
                acknowledged.append(s.submit(spec)["id"])
            time.sleep(rng.uniform(0.0, 0.4))
            s.kill()
        s.start()
        # Each kind of job once more on the restarted server, uninterrupted: the reference.
        reference = {}
        for kind, spec in (("loop", medium_spec("reference")), ("orbit", example("orbit-leo-two-body-1orbit"))):
            job_id = s.submit(spec)["id"]
            self.assertEqual(s.wait(job_id, timeout_s=60)["state"], "JOB_STATE_SUCCEEDED")
            reference[kind] = self.result_bytes(s, job_id)
        for job_id in acknowledged:
            job = s.wait(job_id, timeout_s=60)
            self.assertEqual(job["state"], "JOB_STATE_SUCCEEDED", job)
            kind = "loop" if job["spec"]["name"].startswith("loop-") else "orbit"
            # Complete and bit for bit the uninterrupted run's, however often it was interrupted.
            self.assertEqual(self.result_bytes(s, job_id), reference[kind], job)

    @staticmethod
    def result_bytes(server, job_id):
        _, _, blob = server.request("GET", f"/v1/jobs/{job_id}/result?format=protobuf", raw=True)
        result = pb.Result.FromString(blob)
        result.job_id = ""
        return result.SerializeToString()

    def test_sigterm_drains_and_requeues_a_long_running_job(self):
        s = OrbitlabServer("--workers", "1", "--drain-timeout-s", "0.5",
                           data_dir=self.server.data_dir)
        self.addCleanup(s.kill)
        s.start()
        job = s.submit(long_orbit_spec("drained"))
        s.wait(job["id"], states=("RUNNING",))
        t0 = time.monotonic()
        self.assertEqual(s.stop(), 0)
        self.assertLess(time.monotonic() - t0, 5.0)
        self.assertIn("shutting down", s.log())
        self.assertIn("stopped; job store closed", s.log())

        s.start()
        again = s.wait(job["id"], states=("RUNNING",))
        self.assertEqual(again["state"], "JOB_STATE_RUNNING")
        self.assertEqual(again["attempt"], 2)
        s.request("POST", f"/v1/jobs/{job['id']}:cancel")
        self.assertEqual(s.wait(job["id"])["state"], "JOB_STATE_CANCELLED")
        s.kill()

    def test_a_data_directory_that_is_a_file_is_a_clear_start_up_error(self):
        blocker = self.server.data_dir / "not-a-directory"
        blocker.write_text("a file")
        run = subprocess.run([self.server.binary, "--http-listen", "127.0.0.1:0", "--grpc-listen", "127.0.0.1:0",
                              "--data-dir", str(blocker)], capture_output=True, text=True, timeout=20)
        self.assertNotEqual(run.returncode, 0)
        caught = run.stdout + run.stderr
        self.assertIn("cannot be created", caught)

    def test_a_ports_file_that_cannot_be_written_is_a_clear_start_up_error(self):
        # #14 item 7: on a full disk the write of ports.json fails only when it is flushed; the
        # server used to rename the empty file into place and log nothing. /dev/full fails the
        # same way (open succeeds, the flush gets ENOSPC).
        data = self.server.data_dir / "full"
        data.mkdir()
        (data / "ports.json.tmp").symlink_to("/dev/full")
        run = subprocess.run([self.server.binary, "--http-listen", "127.0.0.1:0", "--grpc-listen", "127.0.0.1:0",
                              "--data-dir", str(data)], capture_output=True, text=True, timeout=30)
        self.assertNotEqual(run.returncode, 0)
        self.assertIn("ports.json.tmp (disk full?)", run.stdout + run.stderr)
        self.assertFalse((data / "ports.json").exists())

    def test_a_full_disk_fails_the_job_with_the_reason_and_the_server_stays_up(self):
        # Every file of the server may grow to 3 MiB (RLIMIT_FSIZE, SIGXFSZ ignored): the store
        # of a 20-day orbit sampled every minute (28801 samples, ~5 MB) runs out of room.
        limit = 3 << 20
        s = OrbitlabServer("--workers", "1", data_dir=self.server.data_dir,
                           preexec=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)))
        self.addCleanup(s.kill)
        s.start()
        small = s.submit(example("orbit-leo-two-body-1orbit"))["id"]
        self.assertEqual(s.wait(small)["state"], "JOB_STATE_SUCCEEDED")
        big = example("orbit-leo-j2-1day")
        big.update(name="too-big", duration_s=20 * 86400, sample_interval_s=60)
        job = s.wait(s.submit(big)["id"], timeout_s=120)
        self.assertEqual(job["state"], "JOB_STATE_FAILED", job)
        self.assertRegex(job["error"], r"(?i)stored|full|disk")
        self.assertEqual(s.request("GET", "/healthz")[0], 200)
        self.assertEqual(s.request("GET", f"/v1/jobs/{small}/result")[0], 200)  # earlier results intact
        _, _, metrics = s.request("GET", "/metrics", raw=True)
        self.assertRegex(metrics.decode(), r"orbitlab_store_errors_total [1-9]")
        # Room again after the failed run's samples are gone: a small job still succeeds.
        again = s.submit(example("orbit-leo-two-body-1orbit"))["id"]
        self.assertEqual(s.wait(again)["state"], "JOB_STATE_SUCCEEDED")
        status, _, ready = s.request("GET", "/readyz")  # the store takes writes again
        self.assertEqual((status, ready["store"]), (200, "writable"))

    def test_the_readme_backup_of_a_running_server_restores_every_job(self):
        s = self.server
        s.start()
        done = s.submit(example("orbit-leo-two-body-1orbit"))["id"]
        self.assertEqual(s.wait(done)["state"], "JOB_STATE_SUCCEEDED")
        running = s.submit(long_orbit_spec("running-during-backup"))["id"]
        s.wait(running, states=("RUNNING",))
        original = self.result_bytes(s, done)
        backup = Path(tempfile.mkdtemp(prefix="orbitlab-backup-"))
        self.addCleanup(shutil.rmtree, backup, True)
        # The README's command, while the server runs and writes.
        subprocess.run(["sqlite3", str(s.data_dir / "orbitlab.db"), f".backup {backup / 'orbitlab.db'}"],
                       check=True, capture_output=True, timeout=60)
        s.kill()
        restored = OrbitlabServer("--workers", "1", data_dir=backup)
        self.addCleanup(restored.kill)
        restored.start()
        _, _, copy = restored.request("GET", f"/v1/jobs/{done}/result")
        self.assertEqual(len(copy["samples"]), 187)
        self.assertEqual(self.result_bytes(restored, done), original)
        # The job running at the backup is there and runs again.
        again = restored.wait(running, states=("RUNNING", "SUCCEEDED"))
        self.assertIn(again["state"], ("JOB_STATE_RUNNING", "JOB_STATE_SUCCEEDED"))
        restored.request("POST", f"/v1/jobs/{running}:cancel")

    def test_corrupt_store_is_a_clear_start_up_error(self):
        (self.server.data_dir / "orbitlab.db").write_bytes(b"this is not a database" * 500)
        with self.assertRaises(RuntimeError) as caught:
            self.server.start()
        self.assertIn("not usable", str(caught.exception))
        self.assertNotEqual(self.server.process.returncode, 0)
        self.assertGreater(self.server.process.returncode, 0)  # an exit, not a crash signal

    def test_start_up_reads_a_bounded_part_of_the_store_and_the_full_check_is_on_demand(self):
        # #14 item 10: start-up ran PRAGMA quick_check over the whole file (9.6 s cold for 1.5 GB).
        # A damaged page among the stored samples shows the difference without timing anything:
        # a start-up that reads only the header and schema starts; --check-store finds it.
        s = self.server.start()
        spec = example("orbit-leo-two-body-1orbit")
        spec.update(name="many-chunks", duration_s=20000, sample_interval_s=1)
        spec["orbit"]["step_s"] = 1
        job = s.wait(s.submit(spec)["id"], timeout_s=60)
        self.assertEqual(job["state"], "JOB_STATE_SUCCEEDED")
        self.assertEqual(s.stop(), 0)  # a clean stop checkpoints the WAL into the file
        database = s.data_dir / "orbitlab.db"
        sound = subprocess.run([s.binary, "--data-dir", str(s.data_dir), "--check-store"],
                               capture_output=True, text=True, timeout=60)
        self.assertEqual((sound.returncode, sound.stdout.strip()[-2:]), (0, "ok"), sound.stdout)

        import sqlite3
        with sqlite3.connect(database) as db:
            pages = [row[0] for row in db.execute("SELECT pageno FROM dbstat WHERE name = 'result_chunks' "
                                                  "AND pagetype = 'overflow' ORDER BY pageno")]
            page_size = db.execute("PRAGMA page_size").fetchone()[0]
        self.assertGreater(len(pages), 20)
        victim = pages[len(pages) // 2]
        with open(database, "r+b") as f:
            f.seek((victim - 1) * page_size)
            f.write(b"\xff" * page_size)

        s.start()  # the previous main refused to start: "database disk image is malformed"
        _, _, listed = s.request("GET", "/v1/jobs")
        self.assertEqual([j["id"] for j in listed["jobs"]], [job["id"]])
        s.stop()
        damaged = subprocess.run([s.binary, "--data-dir", str(s.data_dir), "--check-store"],
                                 capture_output=True, text=True, timeout=60)
        self.assertEqual(damaged.returncode, 1, damaged.stdout)
        self.assertNotIn(": ok", damaged.stdout)
        self.assertIn(str(database), damaged.stdout)


if __name__ == "__main__":
    unittest.main()
