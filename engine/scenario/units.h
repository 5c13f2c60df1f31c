#pragma once
// Independent work as units: a campaign (Monte Carlo trials, sweep and scan points, control and
// maintenance cases, their error runs) is planned into units, each run from the plan and its
// index alone, and merged. The seam a distributed run spreads over machines:
//  - a unit is identified by its index (0 .. unit_count() - 1): the whole key;
//  - run_unit is deterministic from (plan, index) — the plan is built from the job's spec alone,
//    so every process that builds it gets the same units — and returns a small output of plain
//    numbers (rows for the samples, series for the merge), serialisable as it is;
//  - merge sees the outputs placed by index, so it is independent of the order they arrive in;
//  - units are batches sized for about 0.1–1 s of work, so the per-unit overhead stays small.
// run_units is the in-process caller: the units through RunControl::parallel_for, their rows
// streamed in unit order as soon as every earlier unit is done.

#include <algorithm>
#include <functional>
#include <vector>

#include "engine/scenario/run.h"

namespace orbitlab::scenario {

struct UnitRow {
  double abscissa = 0;  // the sample's t_s (time, or the result's abscissa)
  std::vector<double> values;
};

struct UnitOutput {
  std::vector<UnitRow> rows;                 // samples, streamed in unit order before the merge
  std::vector<std::vector<double>> series;   // what the merge needs besides (per plan's layout)
};

class UnitPlan {
 public:
  virtual ~UnitPlan() = default;
  virtual int unit_count() const = 0;
  // The unit's share of the work (progress); equal by default.
  virtual double unit_weight(int unit) const {
    (void)unit;
    return 1;
  }
  // Abscissa and columns, before any row.
  virtual void begin(SampleSink& sink) const = 0;
  // `stop` is polled during the work; once it returns true the output is discarded.
  virtual UnitOutput run_unit(int unit, const std::function<bool()>& stop) const = 0;
  // After every unit, outputs[k] being unit k's: the rows units do not carry (tables across
  // cases), then the summary.
  virtual RunOutcome merge(const std::vector<UnitOutput>& outputs, SampleSink& sink) const = 0;
};

// Calls task(0) .. task(count - 1) through control.parallel_for, `batch` at a time; after each
// batch `after(done)` (done = tasks finished so far), from the calling thread. A task receives
// the stop predicate to poll; once it is true (stop requested) no further task starts. Returns
// false when stopped.
bool parallel_batches(int count, int batch, RunControl& control,
                      const std::function<void(int task, const std::function<bool()>& stop)>& task,
                      const std::function<void(int done)>& after = {});

// Runs every unit in process and merges: begin, rows in unit order as they complete, progress
// by weight, merge. Cancelled as soon as control asks.
RunOutcome run_units(const UnitPlan& plan, SampleSink& sink, RunControl& control);

// The same sink calls from outputs that were run elsewhere (outputs[k] being unit k's): begin,
// every unit's rows in unit order, merge. invalid_argument unless there is one output per unit.
RunOutcome merge_units(const UnitPlan& plan, const std::vector<UnitOutput>& outputs, SampleSink& sink);

// Splits `count` items into units of at most `per_unit`: unit k covers [first(k), first(k) + size(k)).
struct UnitRanges {
  int count = 0, per_unit = 1;
  int units() const { return (count + per_unit - 1) / per_unit; }
  int first(int unit) const { return unit * per_unit; }
  int size(int unit) const { return std::min(per_unit, count - first(unit)); }
};

}  // namespace orbitlab::scenario
