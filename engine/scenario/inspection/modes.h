#pragma once
// The inspection modes, one module each (the file named beside each group). A mode validates its
// own struct of In::Mode (the target, start and flight shared by all are checked in
// inspection_scenario.cpp) and either runs as one stream of samples or, when its work is
// independent units, plans them (units.h). inspection_scenario.cpp keeps the one table from In::Mode to these functions.

#include <memory>
#include <vector>

#include "engine/scenario/inspection/common.h"
#include "engine/scenario/units.h"

namespace orbitlab::scenario::inspection {

using Errors = std::vector<FieldError>;

// design.cpp: the nominal trajectory (1.1); families of them (figs 2.1, 2.5-2.7); their sizes
// against theta_0 (figs 2.8-2.11); Tables 2.1/2.2.
void validate_design(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
RunOutcome run_design(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control);
void validate_design_family(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
RunOutcome run_design_family(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control);
void validate_size_scan(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_size_scan(const In& in, const JobTiming& timing);
void validate_design_table(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_design_table(const In& in, const JobTiming& timing);

// passive.cpp: passive flight by (1.2) and t*; t* against theta_0 (figs 2.14-2.16).
void validate_passive(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
RunOutcome run_passive(const In& in, const JobTiming& timing, SampleSink& sink, RunControl& control);
void validate_theta_scan(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_theta_scan(const In& in, const JobTiming& timing);

// monte_carlo.cpp: section 2.4's dispersed trials; one error at a time (figs 2.17-2.19).
void validate_monte_carlo(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_monte_carlo(const In& in, const JobTiming& timing);
void validate_error_sweep(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_error_sweep(const In& in, const JobTiming& timing);

// perturbation_sweep.cpp: each disturbance alone against the altitude (figs 2.12, 2.13).
void validate_perturbation_sweep(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_perturbation_sweep(const In& in, const JobTiming& timing);

// continuous_control.cpp: chapter 4's LQR / SDRE cases and their navigation-error runs.
void validate_continuous_control(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_continuous_control(const In& in, const JobTiming& timing);

// impulse_maintenance.cpp: chapter 3's single-impulse corrections and their missions.
void validate_impulse_maintenance(const In& in, const JobTiming& timing, const JobLimits& limits, Errors& errors);
std::unique_ptr<UnitPlan> plan_impulse_maintenance(const In& in, const JobTiming& timing);

// The step limit of one flight of duration_s (design, passive, each trial of a sweep).
void validate_flight_steps(const In& in, const JobTiming& timing, const JobLimits& limits, const char* what, Errors& errors);

}  // namespace orbitlab::scenario::inspection
