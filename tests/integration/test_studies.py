"""The studies of issue 20 (clients/studies/) run end to end on a real server in their quick
form: their CSVs hold the printed row and one row per variant, each difference is the one its
values give, and the verdicts the docs quote come out of them (seed 000: the literal reading
of the partials brings five cells within 10 %, the other reading three; Table 3.1: counting
the first stretch adds its month to the sum of t*; Tables 3.2 and 3.3: each reading of their
labels is the same run; Table 3.4: the printed start barely corrects, a drift makes it fire
every revolution; Tables 4.1-4.9: the printed |dE| is the proxy of |dx(t_k)|; Tables
4.10/4.11: a start error alone is nearly inert; Table 4.12: the two-channel gain is nearer the
printed single-channel rows; Table 4.14: no thrust model touches the uncontrolled column; figs
3.23/3.24: the presets' Molniya run corrects once)."""

import csv
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STUDIES = REPO / "clients" / "studies"


def run_quick_study(script: str):
    """Runs clients/studies/<script> --smoke on a server of its own; (its stdout, its --out dir)."""
    out = Path(tempfile.mkdtemp(prefix="orbitlab-study-"))
    binary = os.environ.get("ORBITLAB_SERVER", str(REPO / "build" / "orbitlab-server"))
    run = subprocess.run([sys.executable, str(STUDIES / script), "--server", binary, "--out", str(out), "--smoke"],
                         capture_output=True, text=True, timeout=240)
    if run.returncode != 0:
        raise AssertionError(run.stderr)
    return run.stdout, out


def assert_differences_follow(test, rows, cells):
    printed = rows[0]
    test.assertEqual(printed["variant"], "printed")
    for row in rows[1:]:
        for cell in cells:
            expected = abs(float(row[cell]) - float(printed[cell])) / abs(float(printed[cell]))
            test.assertAlmostEqual(float(row[f"rel_diff_{cell}"]), expected, delta=1e-3 * max(1, expected))
        within = sum(float(row[f"rel_diff_{cell}"]) <= 0.1 for cell in cells)
        test.assertEqual(int(row["cells_within_10pct"]), within)


class StudiesTest(unittest.TestCase):
    def test_the_quick_seed000_study_writes_its_tables_and_verdicts(self):
        stdout, out = run_quick_study("seed000_sections_3_4.py")
        search = list(csv.DictReader((out / "passive-search.csv").open()))
        self.assertEqual(search[0]["variant"], "printed")
        self.assertEqual(float(search[0]["omega3"]), 8.68e-6)
        by_partials = {row["partials"]: row for row in search[1:]}
        self.assertEqual(set(by_partials), {"motion without aero", "full motion, aero terms dropped"})
        self.assertEqual(by_partials["full motion, aero terms dropped"]["cells_within_10pct"], "5")
        self.assertEqual(by_partials["motion without aero"]["cells_within_10pct"], "3")
        assert_differences_follow(self, search, ("gamma", "delta", "beta", "omega1", "omega2", "omega3"))
        averaging = list(csv.DictReader((out / "a0-averaging.csv").open()))
        self.assertEqual([row["start"] for row in averaging[1:]], ["printed", "own search", "own search"])
        self.assertTrue(all(float(row["rel_diff_beta"]) > 0.3 for row in averaging[1:]), "beta of A0 is not reached")
        self.assertIn("section 3: best variant UTC+3/cd0.00181/mean motion/full motion, aero terms dropped", stdout)

    def test_the_quick_table_3_1_study_writes_its_table(self):
        # 45 days: the first passive stretch (33-37 days from 0.2 deg past theta_0*) and all ten impulses.
        stdout, out = run_quick_study("shcherbakov_table_3_1.py")
        rows = list(csv.DictReader((out / "table-3-1.csv").open()))
        self.assertEqual(len(rows), 1 + 8)  # two readings of the labels, of the sum and of what t* counts
        cells = [k for k in rows[0] if k.startswith(("sum_dv_", "sum_t_star_", "rho_max_final_"))]
        self.assertEqual(len(cells), 12)
        assert_differences_follow(self, rows, cells)
        reference, with_first = rows[1], rows[2]
        self.assertEqual(with_first["t_star"], "with the first stretch")
        self.assertGreater(float(with_first["sum_t_star_47.5"]), float(reference["sum_t_star_47.5"]) + 30)  # 33-37 days first
        # J2 is symmetric under theta -> theta + 180 deg: 47.5 and 227.5 deg fly alike.
        self.assertAlmostEqual(float(reference["sum_dv_47.5"]), float(reference["sum_dv_227.5"]), places=4)
        self.assertLess(float(reference["rho_max_final_47.5"]), 10)    # shrinks from 10 km
        self.assertGreater(float(reference["rho_max_final_132.5"]), 10)  # grows
        self.assertIn("Table 3.1: best variant", stdout)

    def test_the_quick_table_3_2_study_reads_the_points_four_ways(self):
        stdout, out = run_quick_study("shcherbakov_table_3_2.py")
        rows = list(csv.DictReader((out / "table-3-2.csv").open()))
        self.assertEqual(len(rows), 1 + 4)
        cells = [k for k in rows[0] if k.startswith(("t_star_", "delta_v_", "total_delta_v_", "final_rho_min_"))]
        self.assertEqual(len(cells), 26)
        assert_differences_follow(self, rows, cells)
        by_reading = {row["labels"]: row for row in rows[1:]}
        # One run read with A and B swapped: the same numbers in the other row.
        self.assertEqual(by_reading["A <-> B"]["t_star_low_a"], by_reading["orbitlab's fig 3.5"]["t_star_low_b"])
        self.assertEqual(by_reading["C <-> D"]["final_rho_min_c"], by_reading["orbitlab's fig 3.5"]["final_rho_min_d"])
        self.assertIn("Table 3.2: best variant", stdout)

    def test_the_quick_table_3_3_study_reads_one_run_four_ways(self):
        stdout, out = run_quick_study("shcherbakov_table_3_3.py")
        rows = list(csv.DictReader((out / "table-3-3.csv").open()))
        self.assertEqual(len(rows), 1 + 4)
        cells = [k for k in rows[0] if k.startswith(("rho_max_", "t_star_", "sum_t_star_", "sum_dv_"))]
        self.assertEqual(len(cells), 48)
        assert_differences_follow(self, rows, cells)
        by_reading = {row["labels"]: row for row in rows[1:]}
        # theta -> theta + 180 reads the 40.2 column from the 220.2 case: the same numbers moved.
        self.assertEqual(by_reading["theta + 180"]["sum_dv_40.2"], by_reading["header angles"]["sum_dv_220.2"])
        self.assertIn("Table 3.3: best variant", stdout)

    def test_the_quick_table_3_4_study_sweeps_the_drift(self):
        stdout, out = run_quick_study("shcherbakov_table_3_4.py")
        rows = list(csv.DictReader((out / "table-3-4.csv").open()))
        self.assertEqual([row["drift_m_s"] for row in rows[1:]], ["0.0", "-0.0318"])
        assert_differences_follow(self, rows, [k for k in rows[0] if k.startswith(("impulses_", "sum_"))])
        printed_start, drifting = rows[1], rows[2]
        # 10 days from the printed start: (1.5) holds, nothing to correct; the drift calls for 0.3 m/s a revolution.
        self.assertEqual(float(printed_start["impulses_0.3"]), 0)
        self.assertGreater(float(drifting["impulses_0.3"]), 30)
        self.assertAlmostEqual(float(drifting["sum_dv_0.3"]), 0.3 * float(drifting["impulses_0.3"]), places=6)
        self.assertIn("Table 3.4: best variant", stdout)

    def test_the_quick_table_4_12_study_compares_the_single_channel_gains(self):
        stdout, out = run_quick_study("shcherbakov_table_4_12.py")
        rows = list(csv.DictReader((out / "table-4-12.csv").open()))
        self.assertEqual([row["gain"] for row in rows[1:]], ["own Riccati", "two-channel, other dropped"])
        cells = [k for k in rows[0] if k.endswith(("_n6", "_n5", "_n4")) and not k.startswith("rel_diff_")]
        self.assertEqual(len(cells), 66)  # the printed zeros (the unused channel's u) are not judged
        assert_differences_follow(self, rows, cells)
        own, dropped = rows[1], rows[2]
        # The two-channel gain brings the u_x deviations to the printed scale; the own one is 6-8 times off.
        self.assertGreater(float(own["dx_max_ux_n6"]), 5 * 34.2)
        self.assertLess(float(dropped["median_rel_diff"]), float(own["median_rel_diff"]))
        self.assertIn("Table 4.12: best variant", stdout)

    def test_the_quick_table_4_14_study_compares_the_thrust_models(self):
        stdout, out = run_quick_study("shcherbakov_table_4_14.py")
        rows = list(csv.DictReader((out / "table-4-14.csv").open()))
        self.assertEqual([row["thrust"] for row in rows[1:]], ["throttled", "on/off", "on/off nearest"])
        cells = [k for k in rows[0] if k.startswith(("delta_v_", "energy_"))]
        self.assertEqual(len(cells), 27)
        assert_differences_follow(self, rows, cells)
        # No thruster, no thrust model: the uncontrolled column is the same in every variant.
        for h in (300, 400, 500):
            self.assertEqual(len({row[f"energy_none_h{h}"] for row in rows[1:]}), 1)
        self.assertIn("Table 4.14: best variant", stdout)

    def test_the_quick_tables_4_10_4_11_study_places_the_errors(self):
        stdout, out = run_quick_study("shcherbakov_tables_4_10_4_11.py")
        for file in ("table-4-10.csv", "table-4-11.csv"):
            rows = list(csv.DictReader((out / file).open()))
            cells = [k for k in rows[0] if k.startswith(("delta_v_mean_", "energy_mean_"))]
            self.assertEqual(len(cells), 12)
            assert_differences_follow(self, rows, cells)
        rows = list(csv.DictReader((out / "table-4-10.csv").open()))
        both, start_only = rows[1], rows[2]
        self.assertEqual(start_only["errors"], "start only")
        # A start error alone only moves the nominal it begins: the law has almost nothing to do.
        self.assertLess(float(start_only["delta_v_mean_lqr_n6"]), 0.1 * float(both["delta_v_mean_lqr_n6"]))
        self.assertIn("Table 4.10: best variant", stdout)
        self.assertIn("Table 4.11: best variant", stdout)

    def test_the_quick_tables_4_1_4_9_study_reads_every_row(self):
        stdout, out = run_quick_study("shcherbakov_tables_4_1_4_9.py")
        for file, cells in (("table-4-2.csv", 36), ("table-4-7.csv", 72)):
            rows = list(csv.DictReader((out / file).open()))
            keys = [k for k in rows[0] if k.startswith(("dx_", "dy_", "u_", "delta_v_", "energy_"))]
            self.assertEqual(len(keys), cells)
            assert_differences_follow(self, rows, keys)
        proxy, true = list(csv.DictReader((out / "table-4-2.csv").open()))[1:3]
        self.assertEqual(true["energy"], "true |dE|")
        # The printed |dE| column is 2 (mu/r^2)|dx(t_k)| at 400 km: 17.39 m/s^2 per metre.
        self.assertAlmostEqual(float(proxy["energy_n6"]) / float(proxy["dx_final_n6"]), 2 * 3.986e14 / 6771e3 ** 2, delta=0.05)
        self.assertNotEqual(true["energy_n6"], proxy["energy_n6"])
        self.assertIn("Table 4.2: best variant", stdout)

    def test_the_quick_figs_3_23_3_24_study_counts_the_impulses(self):
        stdout, out = run_quick_study("shcherbakov_figs_3_23_3_24.py")
        rows = list(csv.DictReader((out / "figs-3-23-3-24.csv").open()))
        self.assertEqual([row["point"] for row in rows[1:]], ["3", "1"])  # the presets' point first
        assert_differences_follow(self, rows, ["mean_impulse_molniya", "mean_impulse_gto"])
        presets, first_point = rows[1], rows[2]
        self.assertEqual(float(presets["impulses_molniya"]), 1)  # the dashboard's one ringed impulse
        self.assertGreater(float(first_point["impulses_gto"]), 5)  # theta_0*1 on the GTO fires often
        self.assertIn("Figs 3.23/3.24: best variant", stdout)


if __name__ == "__main__":
    unittest.main()
