"""Durability: kill -9 and restart, graceful SIGTERM, and an unusable data directory, against a
real server. Every acknowledged job survives; finished results are intact; interrupted runs
are re-run (attempt counter) and give bit-identical results."""

import random
import sys
import time
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer, example, long_orbit_spec  # noqa: E402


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
        for job_id in acknowledged:
            job = s.wait(job_id, timeout_s=60)
            self.assertEqual(job["state"], "JOB_STATE_SUCCEEDED", job)
            _, _, result = s.request("GET", f"/v1/jobs/{job_id}/result")
            expected = 577 if job["spec"]["name"].startswith("loop-") else 187
            self.assertEqual(len(result["samples"]), expected)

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

    def test_corrupt_store_is_a_clear_start_up_error(self):
        (self.server.data_dir / "orbitlab.db").write_bytes(b"this is not a database" * 500)
        with self.assertRaises(RuntimeError) as caught:
            self.server.start()
        self.assertIn("not usable", str(caught.exception))
        self.assertNotEqual(self.server.process.returncode, 0)
        self.assertGreater(self.server.process.returncode, 0)  # an exit, not a crash signal


if __name__ == "__main__":
    unittest.main()
