#include "server/jobs/unit_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "server/jobs/job_kinds.h"
#include "server/presets.h"

namespace orbitlab::server {
namespace {

// Everything handed to a sink, doubles as bit patterns: equal text, equal bits.
struct Transcript : scenario::SampleSink {
  std::ostringstream out;
  void on_abscissa(const scenario::ColumnInfo& a) override { out << "abscissa " << a.name << '\n'; }
  void on_columns(const std::vector<scenario::ColumnInfo>& c) override {
    for (const auto& column : c) out << "column " << column.name << '\n';
  }
  void on_sample(double t, std::span<const double> v) override {
    out << std::bit_cast<std::uint64_t>(t);
    for (double x : v) out << ' ' << std::bit_cast<std::uint64_t>(x);
    out << '\n';
  }
  void outcome(const scenario::RunOutcome& o) {
    for (const auto& m : o.summary) out << "metric " << m.name << ' ' << std::bit_cast<std::uint64_t>(m.value) << '\n';
  }
};

struct Serial : scenario::RunControl {
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

v1::JobSpec preset(const char* name) {
  const auto p = PresetCatalog::built_in().find(name);
  EXPECT_TRUE(p.has_value()) << name;
  return p->spec();
}

// The kind's units run last first, each output crossing as a serialized record (as between
// replicas), merged by a plan built afresh: the same transcript as the in-process run.
void expect_same_through_records(const v1::JobSpec& spec, std::size_t max_record_bytes) {
  const JobKind* kind = find_job_kind(spec.scenario_case());
  ASSERT_NE(kind, nullptr);
  ASSERT_TRUE(kind->validate(spec, {}).empty());
  Transcript reference;
  Serial control;
  reference.outcome(kind->run(spec, reference, control));

  ASSERT_NE(kind->plan, nullptr);
  const auto plan = kind->plan(spec);
  ASSERT_NE(plan, nullptr);
  const int count = plan->unit_count();
  std::vector<scenario::UnitOutput> outputs(static_cast<std::size_t>(count));
  std::size_t largest = 0;
  for (int unit = count - 1; unit >= 0; --unit) {
    const std::string bytes = encode_unit_output("j1", unit, kind->plan(spec)->run_unit(unit, [] { return false; })).SerializeAsString();
    largest = std::max(largest, bytes.size());
    store::UnitOutput record;
    ASSERT_TRUE(record.ParseFromString(bytes));
    EXPECT_EQ(record.unit(), static_cast<std::uint32_t>(unit));
    outputs[static_cast<std::size_t>(unit)] = decode_unit_output(record);
  }
  Transcript merged;
  plan->begin(merged);
  for (const auto& o : outputs) {
    for (const auto& row : o.rows) merged.on_sample(row.abscissa, row.values);
  }
  merged.outcome(plan->merge(outputs, merged));
  EXPECT_EQ(merged.out.str(), reference.out.str());
  ::testing::Test::RecordProperty("largest_record_bytes", static_cast<int>(largest));
  EXPECT_LE(largest, max_record_bytes) << "a unit's record should stay small";
}

TEST(UnitCodec, MonteCarloTrialsMergeTheSameFromRecords) {
  v1::JobSpec spec = preset("s1-mc-circular-a10km");
  spec.set_duration_s(2 * 86400.0);
  spec.mutable_inspection()->mutable_monte_carlo()->set_runs(20);
  expect_same_through_records(spec, 4096);  // 8 trials x 2 cycles x 9 values
}

TEST(UnitCodec, ControlCasesAndTheirNavigationRunsMergeTheSameFromRecords) {
  v1::JobSpec spec = preset("s1-table-4-10");
  auto& campaign = *spec.mutable_inspection()->mutable_continuous_control();
  campaign.mutable_control()->set_navigation_runs(6);
  campaign.mutable_control()->set_resolve_interval_s(50);
  for (auto& c : *campaign.mutable_cases()) c.mutable_control()->clear_navigation_runs();
  expect_same_through_records(spec, 256 * 1024);  // a case's trajectory block rides in its unit
}

TEST(UnitCodec, EmptyOutputsAndTheKeyRoundTrip) {
  const store::UnitOutput record = encode_unit_output("jx", 41, {});
  EXPECT_EQ(record.job_id(), "jx");
  EXPECT_EQ(record.unit(), 41u);
  const scenario::UnitOutput back = decode_unit_output(record);
  EXPECT_TRUE(back.rows.empty());
  EXPECT_TRUE(back.series.empty());
  scenario::UnitOutput nan_row;
  nan_row.rows.push_back({-0.0, {std::numeric_limits<double>::quiet_NaN(), -0.0}});
  const scenario::UnitOutput again = decode_unit_output(encode_unit_output("jx", 0, nan_row));
  EXPECT_TRUE(std::signbit(again.rows[0].abscissa));
  EXPECT_TRUE(std::isnan(again.rows[0].values[0]));
  EXPECT_TRUE(std::signbit(again.rows[0].values[1]));
}

}  // namespace
}  // namespace orbitlab::server
