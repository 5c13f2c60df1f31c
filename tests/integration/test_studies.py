"""The seed-000 study of issue 20 (clients/studies/seed000_sections_3_4.py) runs end to end on a
real server in its quick form: its CSVs hold the printed row and one row per variant, and the
verdicts the docs quote (the literal reading of the partials: five cells within 10 %, the other
reading three) come out of them."""

import csv
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STUDY = REPO / "clients" / "studies" / "seed000_sections_3_4.py"


class Seed000StudyTest(unittest.TestCase):
    def test_the_quick_study_writes_its_tables_and_verdicts(self):
        out = Path(tempfile.mkdtemp(prefix="orbitlab-study-"))
        binary = os.environ.get("ORBITLAB_SERVER", str(REPO / "build" / "orbitlab-server"))
        run = subprocess.run([sys.executable, str(STUDY), "--server", binary, "--out", str(out), "--smoke"],
                             capture_output=True, text=True, timeout=240)
        self.assertEqual(run.returncode, 0, run.stderr)
        search = list(csv.DictReader((out / "passive-search.csv").open()))
        self.assertEqual(search[0]["variant"], "printed")
        self.assertEqual(float(search[0]["omega3"]), 8.68e-6)
        by_partials = {row["partials"]: row for row in search[1:]}
        self.assertEqual(set(by_partials), {"motion without aero", "full motion, aero terms dropped"})
        self.assertEqual(by_partials["full motion, aero terms dropped"]["cells_within_10pct"], "5")
        self.assertEqual(by_partials["motion without aero"]["cells_within_10pct"], "3")
        for row in search[1:]:  # each difference is the one its values give
            for cell in ("gamma", "delta", "beta", "omega1", "omega2", "omega3"):
                printed = float(search[0][cell])
                self.assertAlmostEqual(float(row[f"rel_diff_{cell}"]), abs(float(row[cell]) - printed) / abs(printed), places=3)
        averaging = list(csv.DictReader((out / "a0-averaging.csv").open()))
        self.assertEqual([row["start"] for row in averaging[1:]], ["printed", "own search", "own search"])
        self.assertTrue(all(float(row["rel_diff_beta"]) > 0.3 for row in averaging[1:]), "beta of A0 is not reached")
        self.assertIn("section 3: best variant UTC+3/cd0.00181/mean motion/full motion, aero terms dropped", run.stdout)


if __name__ == "__main__":
    unittest.main()
