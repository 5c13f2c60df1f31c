#include "server/api/sample_json.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "server/api/json_mapping.h"

namespace orbitlab::server {
namespace {

// Doubles of every kind: random bit patterns (all exponents, subnormals), decimal-looking
// values, integers, and the special ones.
std::vector<double> awkward_doubles(std::size_t count) {
  std::mt19937_64 random(20261216);
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                0.1,
                                1e21,
                                1e-7,
                                86400.0,
                                6378136.3,
                                std::numeric_limits<double>::quiet_NaN(),
                                std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                std::numeric_limits<double>::epsilon()};
  std::uniform_real_distribution<double> uniform(-1e4, 1e4);
  for (int k = 0; k < 300; ++k) {  // subnormals: fewer significant bits than normal doubles
    const std::uint64_t bits = random() & 0x800FFFFFFFFFFFFFull;
    double subnormal = 0;
    std::memcpy(&subnormal, &bits, sizeof subnormal);
    values.push_back(subnormal);
  }
  while (values.size() < count) {
    const std::uint64_t bits = random();
    double from_bits = 0;
    std::memcpy(&from_bits, &bits, sizeof from_bits);
    values.push_back(from_bits);
    values.push_back(uniform(random));
    values.push_back(std::round(uniform(random) * 1000) / 1000);
  }
  return values;
}

TEST(SampleJson, EveryDoubleIsPrintedAsProtobufPrintsIt) {
  const auto values = awkward_doubles(120000);
  for (std::size_t k = 0; k + 4 <= values.size(); k += 4) {
    v1::Sample sample;
    sample.set_t_s(values[k]);
    for (std::size_t j = 1; j < 4; ++j) sample.add_values(values[k + j]);
    std::string direct;
    append_sample_json(direct, sample);
    ASSERT_EQ(direct, to_json(sample)) << "values " << values[k] << ", " << values[k + 1];
  }
}

TEST(SampleJson, EmptyAndDefaultSamples) {
  v1::Sample sample;  // t_s 0, no values: defaults are printed
  std::string direct;
  append_sample_json(direct, sample);
  EXPECT_EQ(direct, to_json(sample));
}

v1::SampleBatch batch_of(std::size_t samples, bool with_header) {
  const auto values = awkward_doubles(samples * 3 + 20);
  v1::SampleBatch batch;
  if (with_header) {
    auto* column = batch.add_columns();
    column->set_name("x_\"quoted\"_samples\":[]");  // a name that looks like the field
    column->set_unit("km");
    batch.mutable_abscissa()->set_name("theta0");
    batch.mutable_abscissa()->set_unit("deg");
  }
  for (std::size_t k = 0; k < samples; ++k) {
    auto* s = batch.add_samples();
    s->set_t_s(60.0 * static_cast<double>(k));
    s->add_values(values[3 * k]);
    s->add_values(values[3 * k + 1]);
  }
  batch.set_dropped(samples % 7);
  return batch;
}

TEST(SampleJson, BatchesAndEventsEqualTheirProtobufJson) {
  // sample_batch_json copies the frame field by field: a new SampleBatch field must join it.
  ASSERT_EQ(v1::SampleBatch::descriptor()->field_count(), 4) << "update sample_batch_json's frame";
  for (const bool header : {true, false}) {
    for (const std::size_t samples : {0u, 1u, 250u}) {
      const v1::SampleBatch batch = batch_of(samples, header);
      EXPECT_EQ(sample_batch_json(batch), to_json(batch));
      v1::JobEvent event;
      event.set_sequence(12345678901234ull);
      *event.mutable_samples() = batch;
      EXPECT_EQ(job_event_json(event, [](const v1::Job& job) { return to_json(job); }), to_json(event));
    }
  }
  v1::JobEvent status;
  status.set_sequence(3);
  status.mutable_status()->set_id("j0123");
  status.mutable_status()->set_progress(0.25);
  status.mutable_status()->set_state(v1::JOB_STATE_RUNNING);
  EXPECT_EQ(job_event_json(status, [](const v1::Job& job) { return to_json(job); }), to_json(status));
}

TEST(SampleJson, AResultIsItsFrameAroundItsSamples) {
  v1::Result result;
  result.set_job_id("j42");
  auto* metric = result.add_summary();
  metric->set_name("final_altitude");
  metric->set_value(std::numeric_limits<double>::quiet_NaN());
  *result.mutable_columns() = batch_of(0, true).columns();
  *result.mutable_abscissa() = batch_of(0, true).abscissa();
  const v1::SampleBatch batch = batch_of(100, false);
  v1::Result frame = result;
  *result.mutable_samples() = batch.samples();
  const JsonAroundSamples around = json_around_samples(frame);
  std::string joined = around.before;
  for (int k = 0; k < batch.samples_size(); ++k) {
    if (k > 0) joined += ',';
    append_sample_json(joined, batch.samples(k));
  }
  joined += around.after;
  EXPECT_EQ(joined, to_json(result));
}

}  // namespace
}  // namespace orbitlab::server
