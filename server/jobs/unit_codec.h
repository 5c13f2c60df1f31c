#pragma once
// A unit's output (engine/scenario/units.h) as the protobuf record that crosses processes, and
// back: doubles travel as IEEE bits, so a merge of decoded outputs equals the in-process one.

#include <string>

#include "engine/scenario/units.h"
#include "orbitlab/store/units.pb.h"

namespace orbitlab::server {

store::UnitOutput encode_unit_output(const std::string& job_id, int unit, const scenario::UnitOutput& output);
scenario::UnitOutput decode_unit_output(const store::UnitOutput& record);

}  // namespace orbitlab::server
