"""Rewrite a job spec (as JSON) from v1's pre-release inspection layout to the current one.

Before, `InspectionScenario` held every mode's fields side by side and a `mode` enum; now it has
shared `target`, `start` and `flight` messages and one message per mode in `oneof mode` (README,
"API changelog"). The server's store migrates jobs it already holds (schema 4); this does the same
for specs kept as files:

    orbitlab upgrade-spec old.json > new.json

A spec already in the current layout, or of another kind, comes back unchanged.
"""

from __future__ import annotations

import copy

# The old `mode` enum -> the member of the new `oneof mode`.
MODES = {
    "MODE_UNSPECIFIED": "passive", "MODE_PASSIVE": "passive", "MODE_DESIGN": "design",
    "MODE_THETA_SCAN": "theta_scan", "MODE_DESIGN_TABLE": "design_table",
    "MODE_MONTE_CARLO": "monte_carlo", "MODE_ERROR_SWEEP": "error_sweep",
    "MODE_PERTURBATION_SWEEP": "perturbation_sweep", "MODE_DESIGN_FAMILY": "design_family",
    "MODE_SIZE_SCAN": "size_scan", "MODE_CONTINUOUS_CONTROL": "continuous_control",
    "MODE_IMPULSE_MAINTENANCE": "impulse_maintenance",
}
MODE_NUMBERS = ["passive", "design", "passive", "theta_scan", "design_table", "monte_carlo",
                "error_sweep", "perturbation_sweep", "design_family", "size_scan",
                "continuous_control", "impulse_maintenance"]

START = {"initial_position_m": "position_m", "velocity": "velocity",
         "initial_velocity_m_s": "velocity_m_s", "z_velocity_m_s": "z_velocity_m_s"}
FLIGHT = {name: name for name in ("j2", "moon", "epoch_utc", "step_s", "threshold", "deformation")}
# Each mode's own fields: old name -> name in the mode's message.
SCAN = {"scan_start_deg": "start_deg", "scan_end_deg": "end_deg", "scan_step_deg": "step_deg"}
MODE_FIELDS = {
    "passive": {}, "design": {},
    "theta_scan": {**SCAN, "scan_with_and_without_moon": "with_and_without_moon"},
    "size_scan": {**SCAN, "positions_m": "positions_m"},
    "design_table": {"table_x0_m": "x0_m", "table_perigee_altitudes_km": "perigee_altitudes_km",
                     "table_eccentricities": "eccentricities"},
    "monte_carlo": {"cycles": "cycles", "runs": "runs", "first_run": "first_run",
                    "run_to_cap": "run_to_cap"},
    "error_sweep": {"sweep_quantity": "quantity", "sweep_errors": "errors"},
    "perturbation_sweep": {"sweep_altitudes_km": "altitudes_km", "sweep_x0_m": "x0_m",
                           "ballistic_differences_m2_kg": "ballistic_differences_m2_kg",
                           "drag_density_kg_m3": "drag_density_kg_m3"},
    "design_family": {"positions_m": "positions_m", "family_eccentricities": "eccentricities",
                      "family_arg_latitudes_deg": "arg_latitudes_deg"},
    "continuous_control": {"control": "control", "control_cases": "cases"},
    "impulse_maintenance": {"maintenance": "maintenance", "maintenance_cases": "cases"},
}
SWEEP_QUANTITIES = {"SWEEP_UNSPECIFIED": "QUANTITY_UNSPECIFIED", "SWEEP_X0": "QUANTITY_X0",
                    "SWEEP_Y_DOT0": "QUANTITY_Y_DOT0", "SWEEP_THETA0": "QUANTITY_THETA0"}
OLD_FIELDS = {"mode", *START, *FLIGHT, *(f for fields in MODE_FIELDS.values() for f in fields)}
NEW_MODES = set(MODE_FIELDS)


class SpecUpgradeError(ValueError):
    pass


def _camel(name: str) -> str:
    head, *rest = name.split("_")
    return head + "".join(part.capitalize() for part in rest)


def _take(old: dict, name: str):
    """Pops a field given by its proto name or its JSON (lowerCamel) name."""
    for key in (name, _camel(name)):
        if key in old:
            return True, old.pop(key)
    return False, None


def upgrade_inspection(old: dict) -> dict:
    """The current InspectionScenario for an old one (a new one is returned as it is)."""
    new_keys = {*NEW_MODES, "start", "flight"}
    new_keys |= {_camel(k) for k in new_keys}
    old_keys = OLD_FIELDS | {_camel(k) for k in OLD_FIELDS}
    if not any(key in old_keys for key in old):
        return old
    if any(key in new_keys for key in old):
        raise SpecUpgradeError("inspection mixes the old flat fields with the new messages")
    old = copy.deepcopy(old)
    has_mode, mode = _take(old, "mode")
    if not has_mode:
        mode = "MODE_PASSIVE"
    if isinstance(mode, int):
        if not 0 <= mode < len(MODE_NUMBERS):
            raise SpecUpgradeError(f"unknown inspection mode {mode}")
        member = MODE_NUMBERS[mode]
    elif mode in MODES:
        member = MODES[mode]
    else:
        raise SpecUpgradeError(f"unknown inspection mode {mode!r}")
    new = {}
    found, target = _take(old, "target")
    if found:
        new["target"] = target
    for group, fields in (("start", START), ("flight", FLIGHT)):
        part = {}
        for old_name, new_name in fields.items():
            found, value = _take(old, old_name)
            if found:
                part[new_name] = value
        if part:
            new[group] = part
    own = {}
    for old_name, new_name in MODE_FIELDS[member].items():
        found, value = _take(old, old_name)
        if found:
            own[new_name] = SWEEP_QUANTITIES.get(value, value) if new_name == "quantity" else value
    # Another mode's fields never applied to this one; the old server ignored them too.
    for fields in MODE_FIELDS.values():
        for old_name in fields:
            _take(old, old_name)
    if old:
        raise SpecUpgradeError("unknown inspection fields: " + ", ".join(sorted(old)))
    new[member] = own
    return new


def upgrade_spec(spec: dict) -> dict:
    """A JobSpec (or a preset {name, description, spec}) with its inspection upgraded."""
    if "spec" in spec and isinstance(spec["spec"], dict):
        return {**spec, "spec": upgrade_spec(spec["spec"])}
    if "inspection" not in spec:
        return spec
    return {**spec, "inspection": upgrade_inspection(spec["inspection"])}
