#include "server/jobs/unit_codec.h"

namespace orbitlab::server {

store::UnitOutput encode_unit_output(const std::string& job_id, int unit, const scenario::UnitOutput& output) {
  store::UnitOutput record;
  record.set_job_id(job_id);
  record.set_unit(static_cast<std::uint32_t>(unit));
  for (const scenario::UnitRow& row : output.rows) {
    store::UnitRow* r = record.add_rows();
    r->set_abscissa(row.abscissa);
    r->mutable_values()->Assign(row.values.begin(), row.values.end());
  }
  for (const std::vector<double>& series : output.series) {
    record.add_series()->mutable_values()->Assign(series.begin(), series.end());
  }
  return record;
}

scenario::UnitOutput decode_unit_output(const store::UnitOutput& record) {
  scenario::UnitOutput output;
  output.rows.reserve(static_cast<std::size_t>(record.rows_size()));
  for (const store::UnitRow& r : record.rows()) output.rows.push_back({r.abscissa(), {r.values().begin(), r.values().end()}});
  for (const store::UnitSeries& s : record.series()) output.series.emplace_back(s.values().begin(), s.values().end());
  return output;
}

}  // namespace orbitlab::server
