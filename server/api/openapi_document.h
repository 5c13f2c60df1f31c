#pragma once
// The OpenAPI document the build generated (server/api/openapi.h; the generated .cpp defines it).

#include <string>

namespace orbitlab::server {

const std::string& openapi_document_text();

}  // namespace orbitlab::server
