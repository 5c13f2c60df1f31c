#include "engine/scenario/units.h"

#include <atomic>
#include <stdexcept>
#include <string>

namespace orbitlab::scenario {

namespace {
// Units handed to parallel_for at once: enough to keep every thread busy, few enough that rows
// and progress follow the work closely.
constexpr int kUnitsPerBatch = 8;
}  // namespace

bool parallel_batches(int count, int batch, RunControl& control,
                      const std::function<void(int task, const std::function<bool()>& stop)>& task,
                      const std::function<void(int done)>& after) {
  std::atomic<bool> stopped{false};
  const std::function<bool()> stop = [&] {
    if (stopped.load(std::memory_order_relaxed)) return true;
    if (!control.stop_requested()) return false;
    stopped = true;
    return true;
  };
  for (int begin = 0; begin < count; begin += batch) {
    if (stop()) return false;
    const int size = std::min(batch, count - begin);
    control.parallel_for(size, [&](int j) {
      if (!stop()) task(begin + j, stop);
    });
    if (stopped || stop()) return false;
    if (after) after(begin + size);
  }
  return true;
}

RunOutcome run_units(const UnitPlan& plan, SampleSink& sink, RunControl& control) {
  plan.begin(sink);
  const int count = plan.unit_count();
  double total = 0;
  for (int k = 0; k < count; ++k) total += plan.unit_weight(k);
  std::vector<UnitOutput> outputs(static_cast<std::size_t>(count));
  int emitted = 0;
  double done_weight = 0;
  const bool completed = parallel_batches(
      count, kUnitsPerBatch, control,
      [&](int unit, const std::function<bool()>& stop) { outputs[static_cast<std::size_t>(unit)] = plan.run_unit(unit, stop); },
      [&](int done) {
        for (; emitted < done; ++emitted) {
          for (const UnitRow& row : outputs[static_cast<std::size_t>(emitted)].rows) sink.on_sample(row.abscissa, row.values);
          done_weight += plan.unit_weight(emitted);
        }
        // The last share is the merge's.
        control.on_progress(total > 0 ? 0.99 * done_weight / total : 0.99);
      });
  if (!completed) return {RunStatus::kCancelled, {}};
  RunOutcome outcome = plan.merge(outputs, sink);
  control.on_progress(1.0);
  return outcome;
}

RunOutcome merge_units(const UnitPlan& plan, const std::vector<UnitOutput>& outputs, SampleSink& sink) {
  if (static_cast<int>(outputs.size()) != plan.unit_count()) {
    throw std::invalid_argument("a merge needs one output per unit: " + std::to_string(outputs.size()) + " of " +
                                std::to_string(plan.unit_count()));
  }
  plan.begin(sink);
  for (const UnitOutput& output : outputs) {
    for (const UnitRow& row : output.rows) sink.on_sample(row.abscissa, row.values);
  }
  return plan.merge(outputs, sink);
}

}  // namespace orbitlab::scenario
