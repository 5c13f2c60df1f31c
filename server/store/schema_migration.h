#pragma once
// Re-encoding of stored records when the API's messages change shape (the store keeps them as
// serialized protobuf, and an old blob would otherwise parse silently, its moved fields unknown).

#include <string>

namespace orbitlab::server {

// Schema 3 -> 4: a job whose spec is an inspection in v1's pre-release flat layout (every mode's
// fields side by side and a `mode` enum) re-encoded with target/start/flight and the one mode's
// message; other jobs come back as they are. Throws StoreError for bytes that are not a job.
std::string upgrade_job_to_schema4(const std::string& job_bytes);

}  // namespace orbitlab::server
