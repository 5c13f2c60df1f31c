"""clients/python/orbitlab_client/spec_upgrade.py and `orbitlab upgrade-spec`: specs of the old
flat inspection layout rewritten to target/start/flight + the mode's message. (The same rewrite
as the store's schema-4 migration: tests/integration/test_store_upgrade.py compares the two.)"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "clients" / "python"))
from orbitlab_client.spec_upgrade import SpecUpgradeError, upgrade_spec  # noqa: E402

OLD_MONTE_CARLO = {
    "name": "mc", "duration_s": 86400, "seed": 3,
    "inspection": {
        "mode": "MODE_MONTE_CARLO", "target": {"perigee_altitude_km": 500, "critical_argument": 1},
        "initial_position_m": [10000, 0, 0], "step_s": 20, "moon": True,
        "runs": 100, "cycles": [{"label": "position", "sigma_position_m": [10, 10, 0]}],
        "scan_step_deg": 5,  # another mode's field: ignored then, dropped now
    },
}


class SpecUpgradeTest(unittest.TestCase):
    def test_flat_fields_move_into_their_messages(self):
        self.assertEqual(upgrade_spec(OLD_MONTE_CARLO), {
            "name": "mc", "duration_s": 86400, "seed": 3,
            "inspection": {
                "target": {"perigee_altitude_km": 500, "critical_argument": 1},
                "start": {"position_m": [10000, 0, 0]},
                "flight": {"step_s": 20, "moon": True},
                "monte_carlo": {"runs": 100, "cycles": [{"label": "position", "sigma_position_m": [10, 10, 0]}]},
            }})

    def test_json_names_enum_numbers_and_renamed_enum_values(self):
        old = {"inspection": {"mode": 6, "initialPositionM": [1, 2, 3], "sweepQuantity": "SWEEP_THETA0",
                              "sweepErrors": [0.5]}}
        self.assertEqual(upgrade_spec(old)["inspection"], {
            "start": {"position_m": [1, 2, 3]}, "error_sweep": {"quantity": "QUANTITY_THETA0", "errors": [0.5]}})
        campaign = upgrade_spec({"inspection": {"mode": "MODE_CONTINUOUS_CONTROL", "control": {"law": "LAW_SDRE"},
                                                "control_cases": [{"label": "a"}]}})["inspection"]
        self.assertEqual(campaign, {"continuous_control": {"control": {"law": "LAW_SDRE"}, "cases": [{"label": "a"}]}})
        self.assertEqual(upgrade_spec({"inspection": {"target": {}, "threshold": 0.1}})["inspection"],
                         {"target": {}, "flight": {"threshold": 0.1}, "passive": {}})

    def test_current_specs_other_kinds_and_presets_pass_through(self):
        current = upgrade_spec(OLD_MONTE_CARLO)
        self.assertEqual(upgrade_spec(current), current)
        orbit = {"duration_s": 60, "orbit": {"perigee_altitude_km": 400}}
        self.assertEqual(upgrade_spec(orbit), orbit)
        preset = {"name": "p", "description": "d", "spec": OLD_MONTE_CARLO}
        self.assertEqual(upgrade_spec(preset)["spec"], current)
        for path in sorted((REPO / "clients" / "examples").glob("*.json")):
            spec = json.loads(path.read_text())
            self.assertEqual(upgrade_spec(spec), spec, path.name)  # the presets are current

    def test_mixed_unknown_or_bad_modes_are_refused(self):
        with self.assertRaises(SpecUpgradeError):
            upgrade_spec({"inspection": {"runs": 5, "monte_carlo": {}}})
        with self.assertRaisesRegex(SpecUpgradeError, "runz"):
            upgrade_spec({"inspection": {"mode": "MODE_MONTE_CARLO", "runz": 5}})
        with self.assertRaisesRegex(SpecUpgradeError, "MODE_WARP"):
            upgrade_spec({"inspection": {"mode": "MODE_WARP"}})

    def test_the_command_line_rewrites_a_file_without_a_server(self):
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            [os.environ.get("PYTHONPATH", ""), str(REPO / "clients" / "python")])}
        with tempfile.TemporaryDirectory() as tmp:
            old = Path(tmp) / "old.json"
            old.write_text(json.dumps(OLD_MONTE_CARLO))
            done = subprocess.run([sys.executable, "-m", "orbitlab_client", "--server", "127.0.0.1:9",
                                   "upgrade-spec", str(old)], capture_output=True, text=True, env=env, timeout=60)
            self.assertEqual(done.returncode, 0, done.stderr)
            self.assertEqual(json.loads(done.stdout), upgrade_spec(OLD_MONTE_CARLO))
            old.write_text('{"inspection": {"mode": "MODE_WARP"}}')
            bad = subprocess.run([sys.executable, "-m", "orbitlab_client", "upgrade-spec", str(old)],
                                 capture_output=True, text=True, env=env, timeout=60)
            self.assertEqual(bad.returncode, 2)
            self.assertIn("MODE_WARP", bad.stderr)


if __name__ == "__main__":
    unittest.main()
