#pragma once
// Caller: on whose behalf a request to the JobManager is made. A job belongs to the tenant that
// submitted it; a caller sees (gets, lists, watches, cancels, reads the result of) its own
// tenant's jobs, an operator (admin) every job. A job the caller may not see is answered exactly
// as a job that does not exist, so that ids of other tenants cannot be probed.
#include <string>

#include "orbitlab/v1/orbitlab.pb.h"

namespace orbitlab::server {

struct Caller {
  std::string tenant;  // empty: the anonymous tenant
  bool admin = false;

  static Caller anonymous() { return {}; }
  static Caller operator_of(std::string tenant) { return {std::move(tenant), true}; }
  bool may_see(const v1::Job& job) const { return admin || job.tenant() == tenant; }
};

}  // namespace orbitlab::server
