#include "slamadapt/runtime/lab/difficulty.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>

namespace slamadapt::runtime {

DivergenceOptions DifficultyOptions::all_measures() {
  DivergenceOptions options;
  options.measures = MeasureSet{Measure::kIntensityKl, Measure::kDepthKl, Measure::kIntensityEmd,
                                Measure::kIntensityWindowedKl, Measure::kIntensityExposureKl};
  return options;
}

void DifficultyOptions::validate() const {
  if (skips.empty()) throw std::invalid_argument("difficulty: skips: need at least one skip");
  std::set<int> seen;
  for (int k : skips) {
    if (k < 1) throw std::invalid_argument("difficulty: skips: " + std::to_string(k) + " is < 1");
    if (!seen.insert(k).second) {
      throw std::invalid_argument("difficulty: skips: " + std::to_string(k) + " given twice");
    }
  }
  if (max_frames && *max_frames < 2) {
    throw std::invalid_argument("difficulty: max_frames must be >= 2");
  }
  divergence.validate();
  if (divergence.measures.bits == 0) throw std::invalid_argument("difficulty: no measure selected");
}

DifficultyReport compute_difficulty(FrameSource& source, const std::string& uri,
                                    const DifficultyOptions& options) {
  options.validate();
  const DivergenceEngine engine(options.divergence);
  const int max_skip = *std::max_element(options.skips.begin(), options.skips.end());
  const std::size_t ring = static_cast<std::size_t>(max_skip) + 1;
  std::vector<FrameSignature> signatures(ring);
  std::vector<Measure> measures;
  for (int m = 0; m < kMeasureCount; ++m) {
    if (options.divergence.measures.has(Measure(m))) measures.push_back(Measure(m));
  }
  // values[measure index][skip index]
  std::vector<std::vector<std::vector<double>>> values(
      measures.size(), std::vector<std::vector<double>>(options.skips.size()));
  std::vector<std::vector<std::int64_t>> no_depth(measures.size(),
                                                  std::vector<std::int64_t>(options.skips.size()));
  DifficultyReport report;
  report.source = uri;
  report.description = source.info().description;
  Frame frame;
  std::int64_t t = 0;
  while (!options.max_frames || t < *options.max_frames) {
    const PullResult pulled = source.next(frame);
    if (pulled.status == PullStatus::kEnd) break;
    if (pulled.status == PullStatus::kFailed) {
      throw std::runtime_error(uri + ": source failed after " + std::to_string(t) +
                               " frames: " + pulled.reason);
    }
    if (pulled.status == PullStatus::kSkipped) {
      ++report.skipped_frames;
      continue;
    }
    FrameSignature& current = signatures[static_cast<std::size_t>(t) % ring];
    (void)engine.compute_signature(frame, current);
    for (std::size_t s = 0; s < options.skips.size(); ++s) {
      const int k = options.skips[s];
      if (t < k) continue;
      const FrameSignature& reference = signatures[static_cast<std::size_t>(t - k) % ring];
      const Divergence d = engine.divergence(current, reference);
      if (!d.ok()) {
        ++report.invalid_pairs;
        continue;
      }
      for (std::size_t m = 0; m < measures.size(); ++m) {
        const std::optional<double> v = d.value(measures[m]);
        if (v) {
          values[m][s].push_back(*v);
        } else if (measures[m] == Measure::kDepthKl) {
          ++no_depth[m][s];
        }
      }
    }
    ++t;
  }
  report.frames = t;
  if (t < 2) {
    throw std::runtime_error(uri + ": difficulty needs at least two frames, the source gave " +
                             std::to_string(t));
  }
  for (std::size_t m = 0; m < measures.size(); ++m) {
    for (std::size_t s = 0; s < options.skips.size(); ++s) {
      DifficultyRow row;
      row.measure = measures[m];
      row.skip = options.skips[s];
      row.stats = profiles::summarize(values[m][s]);
      row.no_depth_pairs = no_depth[m][s];
      report.rows.push_back(row);
    }
  }
  return report;
}

profiles::DifficultyInfo recording_difficulty(FrameSource& source, const std::string& uri,
                                              Measure intensity,
                                              std::optional<std::int64_t> max_frames) {
  DifficultyOptions options;
  options.skips = {1};
  options.divergence.measures = MeasureSet{intensity, Measure::kDepthKl};
  options.max_frames = max_frames;
  const DifficultyReport report = compute_difficulty(source, uri, options);
  profiles::DifficultyInfo out;
  out.frames = report.frames;
  for (const DifficultyRow& row : report.rows) {
    if (row.stats.count == 0) return {};  // a component never measured: no range to record
    profiles::DifficultyRange& r = row.measure == Measure::kDepthKl ? out.depth : out.intensity;
    r = {row.stats.p50, row.stats.p95, row.stats.max};
  }
  return out;
}

namespace {

std::string number(double v) {
  if (!std::isfinite(v)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

}  // namespace

std::string format_difficulty_table(const DifficultyReport& report) {
  std::ostringstream out;
  out << report.source << " (" << report.description << "): " << report.frames << " frames";
  if (report.skipped_frames > 0) out << ", " << report.skipped_frames << " skipped by the source";
  if (report.invalid_pairs > 0) out << ", " << report.invalid_pairs << " pairs without divergence";
  out << "\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-13s %4s %6s %10s %10s %10s %10s %10s %10s\n", "measure",
                "skip", "pairs", "max", "mean", "variance", "p50", "p95", "p99");
  out << line;
  for (const DifficultyRow& r : report.rows) {
    std::snprintf(line, sizeof line, "%-13s %4d %6zu %10s %10s %10s %10s %10s %10s\n",
                  std::string(to_string(r.measure)).c_str(), r.skip, r.stats.count,
                  number(r.stats.max).c_str(), number(r.stats.mean).c_str(),
                  number(r.stats.variance).c_str(), number(r.stats.p50).c_str(),
                  number(r.stats.p95).c_str(), number(r.stats.p99).c_str());
    out << line;
  }
  return out.str();
}

std::string format_difficulty_csv(const DifficultyReport& report) {
  std::ostringstream out;
  out << "measure,skip,count,max,mean,variance,p50,p95,p99,no_depth_pairs\n";
  for (const DifficultyRow& r : report.rows) {
    auto f = [](double v) { return std::isfinite(v) ? number(v) : std::string(); };
    out << to_string(r.measure) << "," << r.skip << "," << r.stats.count << "," << f(r.stats.max)
        << "," << f(r.stats.mean) << "," << f(r.stats.variance) << "," << f(r.stats.p50) << ","
        << f(r.stats.p95) << "," << f(r.stats.p99) << "," << r.no_depth_pairs << "\n";
  }
  return out.str();
}

std::string format_difficulty_json(const DifficultyReport& report) {
  nlohmann::json j;
  j["source"] = report.source;
  j["description"] = report.description;
  j["frames"] = report.frames;
  j["skipped_frames"] = report.skipped_frames;
  j["invalid_pairs"] = report.invalid_pairs;
  j["variance"] = "population";
  j["percentiles"] = "linear interpolation";
  nlohmann::json rows = nlohmann::json::array();
  for (const DifficultyRow& r : report.rows) {
    auto f = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
    rows.push_back({{"measure", std::string(to_string(r.measure))},
                    {"skip", r.skip},
                    {"count", r.stats.count},
                    {"max", f(r.stats.max)},
                    {"mean", f(r.stats.mean)},
                    {"variance", f(r.stats.variance)},
                    {"p50", f(r.stats.p50)},
                    {"p95", f(r.stats.p95)},
                    {"p99", f(r.stats.p99)},
                    {"no_depth_pairs", r.no_depth_pairs}});
  }
  j["rows"] = rows;
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

}  // namespace slamadapt::runtime
