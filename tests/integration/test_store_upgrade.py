"""A store written by orbitlab before schema 4 (tests/data/store-schema3, made by its
make_fixture.py with the server of commit 0562b14) opens in today's server: every job lists and
shows with its spec in the current layout (the same spec `orbitlab upgrade-spec` gives for the
file that was submitted), its stored result reads back, a re-run of the migrated spec reproduces
that result (to 1e-9: the engine's last digits may move on purpose), and the job left running by kill -9 runs again to completion."""

from __future__ import annotations

import json
import math
import shutil
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))
from orbitlab_server import OrbitlabServer  # noqa: E402

from google.protobuf import json_format  # noqa: E402
from orbitlab.v1 import orbitlab_pb2 as pb  # noqa: E402
from orbitlab_client.spec_upgrade import upgrade_spec  # noqa: E402

FIXTURE = Path(__file__).resolve().parents[1] / "data" / "store-schema3"


def as_message(spec: dict) -> pb.JobSpec:
    return json_format.ParseDict(spec, pb.JobSpec())


def values(result: dict):
    """What a result says, without its job id: columns, samples and summary values."""
    return ([(c["name"], c.get("unit", "")) for c in result.get("columns", [])],
            [(s["t_s"], s.get("values", [])) for s in result.get("samples", [])],
            [(m["name"], m.get("value", 0.0)) for m in result.get("summary", [])])


# The engine's numbers may move in their last digits on purpose (session 12: the inverse cube of
# the relative models became q*sqrt(q) instead of pow(q, 1.5), within an ulp per evaluation;
# tests/golden/README.md records each such change). A re-run reproduces the stored result to
# this relative difference; names, units, sample times and counts exactly.
RERUN_TOLERANCE = 1e-9
# Values that are numerical noise about zero (a nominal trajectory's closure, ~1e-7 m) move by
# more than that relatively: an absolute micro-unit covers them.
RERUN_ABS_TOLERANCE = 1e-6


def close(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str):  # "NaN", "Infinity" in JSON
        return a == b
    return math.isclose(a, b, rel_tol=RERUN_TOLERANCE, abs_tol=RERUN_ABS_TOLERANCE)


def assert_reproduces(test: unittest.TestCase, after: dict, before: dict) -> None:
    (columns_a, samples_a, summary_a), (columns_b, samples_b, summary_b) = values(after), values(before)
    test.assertEqual(columns_a, columns_b)
    test.assertEqual([t for t, _ in samples_a], [t for t, _ in samples_b])
    test.assertEqual([name for name, _ in summary_a], [name for name, _ in summary_b])
    pairs = [(a, b) for (_, row_a), (_, row_b) in zip(samples_a, samples_b) for a, b in zip(row_a, row_b, strict=True)]
    pairs += [(a, b) for (_, a), (_, b) in zip(summary_a, summary_b)]
    far = [(a, b) for a, b in pairs if not close(a, b)]
    test.assertEqual(far, [], f"{len(far)} of {len(pairs)} values differ by more than {RERUN_TOLERANCE:g}")


class StoreUpgradeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.jobs = json.loads((FIXTURE / "jobs.json").read_text())
        cls.data_dir = Path(tempfile.mkdtemp(prefix="orbitlab-upgrade-"))
        shutil.copy(FIXTURE / "orbitlab.db", cls.data_dir / "orbitlab.db")
        cls.server = OrbitlabServer(data_dir=cls.data_dir).start()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()
        shutil.rmtree(cls.data_dir, ignore_errors=True)

    def test_every_job_lists_and_shows_its_spec_in_the_current_layout(self):
        _, _, page = self.server.request("GET", "/v1/jobs?page_size=100")
        self.assertEqual({j["id"] for j in page["jobs"]}, {j["id"] for j in self.jobs.values()})
        for name, stored in self.jobs.items():
            with self.subTest(job=name):
                status, _, job = self.server.request("GET", f"/v1/jobs/{stored['id']}")
                self.assertEqual(status, 200)
                self.assertEqual(as_message(job["spec"]), as_message(upgrade_spec(stored["spec"])))
                if name != "interrupted":
                    self.assertEqual(job["state"], stored["state"])
                if "inspection" in job["spec"]:  # fixture jobs are named by their mode
                    member = "monte_carlo" if name == "interrupted" else name
                    self.assertIn(member, job["spec"]["inspection"])

    def test_stored_results_read_back_and_a_rerun_reproduces_them(self):
        for name, stored in self.jobs.items():
            if stored["state"] != "JOB_STATE_SUCCEEDED":
                continue
            with self.subTest(job=name):
                status, _, before = self.server.request("GET", f"/v1/jobs/{stored['id']}/result")
                self.assertEqual(status, 200)
                self.assertTrue(before.get("samples") or before.get("summary"))
                _, _, job = self.server.request("GET", f"/v1/jobs/{stored['id']}")
                again = self.server.submit(job["spec"])
                self.assertEqual(self.server.wait(again["id"], timeout_s=300)["state"], "JOB_STATE_SUCCEEDED")
                _, _, after = self.server.request("GET", f"/v1/jobs/{again['id']}/result")
                assert_reproduces(self, after, before)

    def test_the_job_killed_while_running_runs_again(self):
        stored = self.jobs["interrupted"]
        job = self.server.wait(stored["id"], timeout_s=300)
        self.assertEqual(job["state"], "JOB_STATE_SUCCEEDED", job)
        self.assertGreaterEqual(job["attempt"], 2)
        _, _, result = self.server.request("GET", f"/v1/jobs/{stored['id']}/result")
        self.assertEqual(len(result["samples"]), stored["spec"]["inspection"]["runs"])


if __name__ == "__main__":
    unittest.main()
