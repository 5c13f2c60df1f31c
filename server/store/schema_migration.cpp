#include "server/store/schema_migration.h"

#include "orbitlab/store/schema3.pb.h"
#include "orbitlab/v1/orbitlab.pb.h"
#include "server/store/job_store.h"

namespace orbitlab::server {

namespace {

using Old = store::schema3::InspectionScenario;
using New = v1::InspectionScenario;

template <class Repeated, class Target>
void copy_list(const Repeated& from, Target* to) {
  to->Assign(from.begin(), from.end());
}

template <class Scan>
void copy_scan(const Old& old, Scan& scan) {
  scan.set_start_deg(old.scan_start_deg());
  if (old.has_scan_end_deg()) scan.set_end_deg(old.scan_end_deg());
  if (old.has_scan_step_deg()) scan.set_step_deg(old.scan_step_deg());
}

// The one mode's fields: the old server read no other mode's, so none is carried over.
void copy_mode(const Old& old, New& out) {
  switch (old.mode()) {
    case Old::MODE_DESIGN: out.mutable_design(); break;
    case Old::MODE_THETA_SCAN: {
      auto& scan = *out.mutable_theta_scan();
      copy_scan(old, scan);
      scan.set_with_and_without_moon(old.scan_with_and_without_moon());
      break;
    }
    case Old::MODE_DESIGN_TABLE: {
      auto& table = *out.mutable_design_table();
      copy_list(old.table_x0_m(), table.mutable_x0_m());
      copy_list(old.table_perigee_altitudes_km(), table.mutable_perigee_altitudes_km());
      copy_list(old.table_eccentricities(), table.mutable_eccentricities());
      break;
    }
    case Old::MODE_MONTE_CARLO: {
      auto& trials = *out.mutable_monte_carlo();
      *trials.mutable_cycles() = old.cycles();
      if (old.has_runs()) trials.set_runs(old.runs());
      trials.set_first_run(old.first_run());
      trials.set_run_to_cap(old.run_to_cap());
      break;
    }
    case Old::MODE_ERROR_SWEEP: {
      auto& sweep = *out.mutable_error_sweep();
      sweep.set_quantity(old.sweep_quantity());
      copy_list(old.sweep_errors(), sweep.mutable_errors());
      break;
    }
    case Old::MODE_PERTURBATION_SWEEP: {
      auto& sweep = *out.mutable_perturbation_sweep();
      copy_list(old.sweep_altitudes_km(), sweep.mutable_altitudes_km());
      copy_list(old.sweep_x0_m(), sweep.mutable_x0_m());
      copy_list(old.ballistic_differences_m2_kg(), sweep.mutable_ballistic_differences_m2_kg());
      copy_list(old.drag_density_kg_m3(), sweep.mutable_drag_density_kg_m3());
      break;
    }
    case Old::MODE_DESIGN_FAMILY: {
      auto& family = *out.mutable_design_family();
      copy_list(old.positions_m(), family.mutable_positions_m());
      copy_list(old.family_eccentricities(), family.mutable_eccentricities());
      copy_list(old.family_arg_latitudes_deg(), family.mutable_arg_latitudes_deg());
      break;
    }
    case Old::MODE_SIZE_SCAN: {
      auto& scan = *out.mutable_size_scan();
      copy_scan(old, scan);
      copy_list(old.positions_m(), scan.mutable_positions_m());
      break;
    }
    case Old::MODE_CONTINUOUS_CONTROL: {
      auto& campaign = *out.mutable_continuous_control();
      if (old.has_control()) *campaign.mutable_control() = old.control();
      *campaign.mutable_cases() = old.control_cases();
      break;
    }
    case Old::MODE_IMPULSE_MAINTENANCE: {
      auto& campaign = *out.mutable_impulse_maintenance();
      if (old.has_maintenance()) *campaign.mutable_maintenance() = old.maintenance();
      *campaign.mutable_cases() = old.maintenance_cases();
      break;
    }
    default: out.mutable_passive(); break;  // MODE_UNSPECIFIED was passive
  }
}

New upgrade_inspection(const Old& old) {
  New out;
  if (old.has_target()) *out.mutable_target() = old.target();
  if (!old.initial_position_m().empty() || old.velocity() != 0 || !old.initial_velocity_m_s().empty() ||
      old.z_velocity_m_s() != 0) {
    auto& start = *out.mutable_start();
    copy_list(old.initial_position_m(), start.mutable_position_m());
    start.set_velocity(old.velocity());
    copy_list(old.initial_velocity_m_s(), start.mutable_velocity_m_s());
    start.set_z_velocity_m_s(old.z_velocity_m_s());
  }
  if (old.has_j2() || old.moon() || !old.epoch_utc().empty() || old.has_step_s() || old.has_threshold() ||
      old.deformation() != 0) {
    auto& flight = *out.mutable_flight();
    if (old.has_j2()) flight.set_j2(old.j2());
    flight.set_moon(old.moon());
    flight.set_epoch_utc(old.epoch_utc());
    if (old.has_step_s()) flight.set_step_s(old.step_s());
    if (old.has_threshold()) flight.set_threshold(old.threshold());
    flight.set_deformation(old.deformation());
  }
  copy_mode(old, out);
  return out;
}

}  // namespace

std::string upgrade_job_to_schema4(const std::string& job_bytes) {
  v1::Job job;
  if (!job.ParseFromString(job_bytes)) throw StoreError("job store holds an unreadable job record");
  const New& now = job.spec().inspection();
  // A spec in the current layout names its mode or has a start or flight message; an old one
  // parses as a target and unknown fields only.
  if (!job.spec().has_inspection() || now.mode_case() != New::MODE_NOT_SET || now.has_start() || now.has_flight()) {
    return job_bytes;
  }
  store::schema3::Job old;
  if (!old.ParseFromString(job_bytes)) throw StoreError("job store holds an unreadable schema-3 inspection job");
  *job.mutable_spec()->mutable_inspection() = upgrade_inspection(old.spec().inspection());
  std::string bytes;
  if (!job.SerializeToString(&bytes)) throw StoreError("cannot serialize an upgraded job");
  return bytes;
}

}  // namespace orbitlab::server
