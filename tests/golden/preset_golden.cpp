// The golden outputs of every preset: each built-in preset, shortened so that all of them run
// in about a minute, goes through the server's own validate/run path; what the run hands its
// sample sink (abscissa, columns, every sample, summary, status) is serialised bit for bit and
// hashed. A refactoring that claims "behaviour unchanged" must leave every hash as it was.
//
//   preset_golden --check FILE   compare with FILE (exit 1 on any difference)
//   preset_golden --record FILE  write FILE anew (only when a change of output is intended,
//                                said in the commit that does it)
//   ... --dump DIR               also write each preset's recorded text to DIR/<preset>.txt, so
//                                that a change of structure can be diffed against its values
//
// A preset that plans units (a campaign) is also run as the server runs it (#16): each unit on
// its own, last unit first, its output through the store's record (unit_codec) and back, then
// merged; its hash must be the whole run's, whatever the order the units finish in.
//
// Hashes are of IEEE-754 bit patterns, so they hold for one build on one machine kind (glibc's
// libm picks its variant by CPU features); see tests/golden/README.md.

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "server/auth/access_tokens.h"
#include "server/jobs/scenario_runner.h"
#include "server/jobs/unit_codec.h"
#include "server/presets.h"

namespace {

using namespace orbitlab;

// Shortening: the caps keep every code path of a preset (every case, cycle, scan point) and cut
// its length, so the whole catalogue runs in about a minute on two cores.
constexpr double kMaxDuration_s = 2.0 * 86400.0;
constexpr unsigned kMaxTrials = 12;
constexpr unsigned kMaxNavigationRuns = 3;
constexpr unsigned kMaxMaintenanceRuns = 3;
constexpr double kMinResolveInterval_s = 20;  // SDRE's Riccati solves dominate otherwise

void shorten(v1::JobSpec& spec) {
  if (spec.duration_s() > kMaxDuration_s) spec.set_duration_s(kMaxDuration_s);
  if (spec.sample_interval_s() > spec.duration_s() && spec.duration_s() > 0) {
    spec.set_sample_interval_s(spec.duration_s());
  }
  if (!spec.has_inspection()) return;
  auto& in = *spec.mutable_inspection();
  if (in.has_monte_carlo()) {
    auto& mc = *in.mutable_monte_carlo();
    mc.set_runs(std::min(mc.has_runs() ? mc.runs() : 1000u, kMaxTrials));
  }
  auto cap_control = [](v1::InspectionScenario::ContinuousControl& c) {
    if (c.has_navigation_runs()) c.set_navigation_runs(std::min(c.navigation_runs(), kMaxNavigationRuns));
    if (c.has_resolve_interval_s()) c.set_resolve_interval_s(std::max(c.resolve_interval_s(), kMinResolveInterval_s));
  };
  auto cap_missions = [](v1::InspectionScenario::Maintenance& m) {
    if (m.has_runs()) m.set_runs(std::min(m.runs(), kMaxMaintenanceRuns));
  };
  if (in.has_continuous_control()) {
    auto& campaign = *in.mutable_continuous_control();
    if (campaign.has_control()) cap_control(*campaign.mutable_control());
    for (auto& c : *campaign.mutable_cases()) {
      if (c.has_control()) cap_control(*c.mutable_control());
    }
  }
  if (in.has_impulse_maintenance()) {
    auto& campaign = *in.mutable_impulse_maintenance();
    if (campaign.has_maintenance()) cap_missions(*campaign.mutable_maintenance());
    for (auto& c : *campaign.mutable_cases()) {
      if (c.has_maintenance()) cap_missions(*c.mutable_maintenance());
    }
  }
}

// Everything a run hands its sink, in order, with doubles as their bit patterns.
class RecordingSink final : public scenario::SampleSink {
 public:
  void on_abscissa(const scenario::ColumnInfo& a) override { out_ << "abscissa " << a.name << " [" << a.unit << "]\n"; }
  void on_columns(const std::vector<scenario::ColumnInfo>& columns) override {
    for (const auto& c : columns) out_ << "column " << c.name << " [" << c.unit << "]" << structure(c.group, c.quantity) << "\n";
  }
  void on_sample(double t_s, std::span<const double> values) override {
    ++samples_;
    out_ << bits(t_s);
    for (double v : values) out_ << ' ' << bits(v);
    out_ << '\n';
  }
  void on_outcome(const scenario::RunOutcome& outcome) {
    out_ << "status " << (outcome.status == scenario::RunStatus::kCompleted ? "completed" : "cancelled") << '\n';
    for (const auto& m : outcome.summary) {
      out_ << "metric " << m.name << " [" << m.unit << "] " << bits(m.value) << structure(m.group, m.quantity)
           << (m.value_name.empty() ? "" : " = " + m.value_name)
           << (m.index ? " series " + m.series + " index " + std::to_string(*m.index) : "")
           << (m.kind == scenario::SummaryMetric::Kind::kFlag ? " flag" : m.kind == scenario::SummaryMetric::Kind::kLowerBound ? " lower-bound" : "")
           << (m.at ? " at " + bits(*m.at) + " " + m.at_unit : "") << '\n';
    }
  }
  std::string text() const { return out_.str(); }
  std::size_t samples() const { return samples_; }

 private:
  // Written only when present, so results without structure hash as they always did.
  static std::string structure(const std::string& group, const std::string& quantity) {
    return group.empty() ? "" : " group " + group + " quantity " + quantity;
  }
  static std::string bits(double v) {
    char buffer[17];
    std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(std::bit_cast<std::uint64_t>(v)));
    return buffer;
  }
  std::ostringstream out_;
  std::size_t samples_ = 0;
};

class SequentialControl final : public scenario::RunControl {
 public:
  bool stop_requested() const override { return false; }
  void on_progress(double) override {}
};

struct Golden {
  std::string hash;
  std::size_t samples = 0;
  double seconds = 0;
  std::string text;        // what was hashed, kept only for --dump
  std::string units_hash;  // of the run as units; empty for a preset without units
  int units = 0;
  double plan_seconds = 0;  // building the plan from the spec, as every replica does once per job
};

// The units of `plan` run one by one, last first, each output encoded and decoded as it
// crosses processes, then merged: the hash of what the merge hands its sink.
std::string run_as_units(const scenario::UnitPlan& plan, const std::string& name) {
  std::vector<scenario::UnitOutput> outputs(static_cast<std::size_t>(plan.unit_count()));
  for (int k = plan.unit_count() - 1; k >= 0; --k) {
    std::string bytes;
    server::encode_unit_output(name, k, plan.run_unit(k, [] { return false; })).SerializeToString(&bytes);
    store::UnitOutput record;
    if (!record.ParseFromString(bytes)) throw std::runtime_error("unit output does not parse back");
    outputs[static_cast<std::size_t>(k)] = server::decode_unit_output(record);
  }
  RecordingSink sink;
  sink.on_outcome(scenario::merge_units(plan, outputs, sink));
  return server::sha256_hex(sink.text());
}

Golden run_preset(const v1::Preset& preset, bool keep_text) {
  v1::JobSpec spec = preset.spec();
  shorten(spec);
  const auto errors = server::validate_spec(spec, scenario::JobLimits::unbounded());
  if (!errors.empty()) throw std::runtime_error("shortened spec is invalid: " + server::describe_errors(errors));
  Golden golden;
  const auto planning = std::chrono::steady_clock::now();
  if (const auto plan = server::plan_spec(spec)) {
    golden.plan_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - planning).count();
    golden.units = plan->unit_count();
    golden.units_hash = run_as_units(*plan, preset.name());
  }
  RecordingSink sink;
  SequentialControl control;
  const auto start = std::chrono::steady_clock::now();
  sink.on_outcome(server::run_spec(spec, sink, control));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  golden.hash = server::sha256_hex(sink.text());
  if (keep_text) golden.text = sink.text();
  golden.samples = sink.samples();
  golden.seconds = seconds;
  return golden;
}

std::map<std::string, std::string> read_golden(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::map<std::string, std::string> hashes;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name, hash;
    fields >> name >> hash;
    hashes[name] = hash;
  }
  return hashes;
}

}  // namespace

int main(int argc, char** argv) {
  const bool dump = argc == 5 && std::string(argv[3]) == "--dump";
  if ((argc != 3 && !dump) || (std::string(argv[1]) != "--check" && std::string(argv[1]) != "--record")) {
    std::cerr << "usage: preset_golden --check|--record FILE [--dump DIR]\n";
    return 2;
  }
  const bool record = std::string(argv[1]) == "--record";
  const std::string path = argv[2];
  const std::string dump_dir = dump ? argv[4] : "";
  try {
    const auto catalog = server::PresetCatalog::built_in();
    const auto& presets = catalog.all();
    std::vector<Golden> results(presets.size());
    std::vector<std::string> failures(presets.size());
    std::atomic<std::size_t> next{0};
    auto worker = [&] {
      for (std::size_t k = next++; k < presets.size(); k = next++) {
        try {
          results[k] = run_preset(presets[k], dump);
        } catch (const std::exception& e) {
          failures[k] = e.what();
        }
      }
    };
    std::vector<std::thread> threads;
    for (unsigned t = 0; t < std::max(1u, std::min(2u, std::thread::hardware_concurrency())); ++t) threads.emplace_back(worker);
    for (auto& t : threads) t.join();

    if (dump) {
      for (std::size_t k = 0; k < presets.size(); ++k) {
        const std::string file = dump_dir + "/" + presets[k].name() + ".txt";
        std::ofstream out(file);
        out << results[k].text;
        if (!out) throw std::runtime_error("cannot write " + file);
      }
    }
    int bad = 0;
    for (std::size_t k = 0; k < presets.size(); ++k) {
      if (!failures[k].empty()) {
        std::cout << presets[k].name() << ": FAILED " << failures[k] << '\n';
        ++bad;
      }
    }
    if (record) {
      std::ofstream out(path);
      out << "# preset sha256-of-sink-output samples (tests/golden/preset_golden.cpp; shortened runs)\n";
      for (std::size_t k = 0; k < presets.size(); ++k) {
        out << presets[k].name() << ' ' << results[k].hash << ' ' << results[k].samples << '\n';
      }
      std::cout << "recorded " << presets.size() << " presets in " << path << '\n';
      return bad == 0 ? 0 : 1;
    }
    auto golden = read_golden(path);
    for (std::size_t k = 0; k < presets.size(); ++k) {
      const auto& name = presets[k].name();
      const auto it = golden.find(name);
      std::string verdict = "same";
      if (!failures[k].empty()) {
        verdict = "FAILED";
      } else if (it == golden.end()) {
        verdict = "NEW (no golden output; record it)";
        ++bad;
      } else if (it->second != results[k].hash) {
        verdict = "DIFFERENT";
        ++bad;
      } else if (!results[k].units_hash.empty() && results[k].units_hash != results[k].hash) {
        verdict = "UNITS DIFFER";  // run as units, the output is not the whole run's
        ++bad;
      }
      std::printf("%-34s %-12s %7zu samples %7.2f s%s\n", name.c_str(), verdict.c_str(), results[k].samples,
                  results[k].seconds,
                  results[k].units ? (" (" + std::to_string(results[k].units) + " units, planned in " +
                                      std::to_string(static_cast<int>(1e6 * results[k].plan_seconds)) + " us)").c_str()
                                   : "");
      if (it != golden.end()) golden.erase(it);
    }
    for (const auto& [name, hash] : golden) {
      std::cout << name << ": in the golden file but no longer a preset\n";
      ++bad;
    }
    std::cout << (presets.size() - bad) << " passed, " << bad << " failed\n";
    return bad == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "preset_golden: " << e.what() << '\n';
    return 2;
  }
}
