#pragma once
// Moving a SQLite store into PostgreSQL (orbitlab-server --import-sqlite DIR --store URL, #15
// item 5): every job with its state, attempt and tenant, every result with its samples, oldest
// first so that lists keep their order. Jobs already in the target are skipped, so an import
// that was interrupted is simply run again. The SQLite store is opened like a server would
// (its lock refuses the import while a server still uses the directory).

#include <cstdint>
#include <functional>
#include <string>

#include "server/store/postgres_job_store.h"
#include "server/store/sqlite_job_store.h"

namespace orbitlab::server {

struct ImportCounts {
  std::int64_t jobs = 0;       // copied
  std::int64_t results = 0;
  std::int64_t samples = 0;
  std::int64_t skipped = 0;    // already in the target
};

ImportCounts import_sqlite_store(SqliteJobStore& from, PostgresJobStore& to,
                                 const std::function<void(const ImportCounts&, std::int64_t total)>& progress);

}  // namespace orbitlab::server
