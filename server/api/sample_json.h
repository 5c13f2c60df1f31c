#pragma once
// The samples of a result or an event in protobuf's JSON mapping (json_mapping.h), written
// directly instead of through MessageToJsonString: byte for byte what it prints (compact,
// proto field names, defaults printed, NaN and infinities as the strings "NaN", "Infinity",
// "-Infinity"), at a fraction of its cost. Samples are the bulk of every result and stream;
// the rest of a message still goes through protobuf (json_around_samples).

#include <functional>
#include <string>
#include <string_view>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

// One double as protobuf's JSON printer writes it (SimpleDtoa: 15 significant digits, 17 when
// 15 do not read back as the same double).
void append_json_double(std::string& out, double value);

// {"t_s":...,"values":[...]}
void append_sample_json(std::string& out, const v1::Sample& sample);

// The JSON of a message whose `samples` field is empty, split where the samples' elements go:
// to_json(message with samples) == before + (samples joined by ",") + after.
struct JsonAroundSamples {
  std::string before;
  std::string after;
};
JsonAroundSamples json_around_samples(const google::protobuf::Message& message_without_samples);

// to_json(batch), with the samples written directly.
std::string sample_batch_json(const v1::SampleBatch& batch);

// to_json(event), with the samples written directly and a status event's job by `job_json`
// (the same job is sent to every watcher of it: a cache can encode it once).
std::string job_event_json(const v1::JobEvent& event,
                           const std::function<std::string(const v1::Job&)>& job_json);

}  // namespace orbitlab::server
