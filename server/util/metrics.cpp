#include "server/util/metrics.h"

#include <cmath>
#include <sstream>

namespace orbitlab::server {

namespace {

std::string escape(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

std::string label_text(const Labels& labels) {
  std::string text;
  for (const auto& [key, value] : labels) {
    if (!text.empty()) text += ',';
    text += key + "=\"" + escape(value) + "\"";
  }
  return text;
}

std::string number(double v) {
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

const std::vector<double> kLatencyBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                             0.1,   0.25,   0.5,   1,    2.5,   5, 10};

}  // namespace

Metrics::Family& Metrics::family(const std::string& name, Type type) {
  auto [it, inserted] = families_.try_emplace(name);
  if (inserted) {
    it->second.type = type;
    if (type == Type::kHistogram) it->second.bounds = kLatencyBuckets;
  }
  return it->second;
}

void Metrics::describe(const std::string& name, Type type, const std::string& help) {
  std::lock_guard lock(mutex_);
  family(name, type).help = help;
}

void Metrics::describe_histogram(const std::string& name, const std::string& help,
                                 std::vector<double> upper_bounds) {
  std::lock_guard lock(mutex_);
  Family& f = family(name, Type::kHistogram);
  f.help = help;
  f.bounds = std::move(upper_bounds);
}

void Metrics::increment(const std::string& name, const Labels& labels, double by) {
  std::lock_guard lock(mutex_);
  family(name, Type::kCounter).values[label_text(labels)] += by;
}

void Metrics::set(const std::string& name, const Labels& labels, double value) {
  std::lock_guard lock(mutex_);
  family(name, Type::kGauge).values[label_text(labels)] = value;
}

void Metrics::observe(const std::string& name, const Labels& labels, double value) {
  std::lock_guard lock(mutex_);
  Family& f = family(name, Type::kHistogram);
  Histogram& h = f.histograms[label_text(labels)];
  if (h.counts.empty()) h.counts.assign(f.bounds.size(), 0.0);
  for (std::size_t k = 0; k < f.bounds.size(); ++k) {
    if (value <= f.bounds[k]) {
      h.counts[k] += 1;
      break;
    }
  }
  h.sum += value;
  h.count += 1;
}

void Metrics::on_render(std::function<void(Metrics&)> refresh) {
  std::lock_guard lock(mutex_);
  refreshers_.push_back(std::move(refresh));
}

std::string Metrics::render() {
  std::vector<std::function<void(Metrics&)>> refreshers;
  {
    std::lock_guard lock(mutex_);
    refreshers = refreshers_;
  }
  for (auto& refresh : refreshers) refresh(*this);

  std::lock_guard lock(mutex_);
  std::ostringstream out;
  for (const auto& [name, f] : families_) {
    static const char* kTypeNames[] = {"counter", "gauge", "histogram"};
    if (!f.help.empty()) out << "# HELP " << name << ' ' << f.help << '\n';
    out << "# TYPE " << name << ' ' << kTypeNames[static_cast<int>(f.type)] << '\n';
    if (f.type != Type::kHistogram) {
      for (const auto& [labels, value] : f.values) {
        out << name << (labels.empty() ? "" : "{" + labels + "}") << ' ' << number(value) << '\n';
      }
      continue;
    }
    for (const auto& [labels, h] : f.histograms) {
      const std::string sep = labels.empty() ? "" : ",";
      double cumulative = 0;
      for (std::size_t k = 0; k < f.bounds.size(); ++k) {
        cumulative += h.counts[k];
        out << name << "_bucket{" << labels << sep << "le=\"" << number(f.bounds[k]) << "\"} "
            << number(cumulative) << '\n';
      }
      out << name << "_bucket{" << labels << sep << "le=\"+Inf\"} " << number(h.count) << '\n';
      const std::string braces = labels.empty() ? "" : "{" + labels + "}";
      out << name << "_sum" << braces << ' ' << number(h.sum) << '\n';
      out << name << "_count" << braces << ' ' << number(h.count) << '\n';
    }
  }
  return out.str();
}

}  // namespace orbitlab::server
