// The analysis text of a DSE (docs/dse.md quotes it): which divergence statistic predicts ATE,
// the front, and the figure-6 check against the default configuration.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "slamadapt/profiles/dse_front.hpp"
#include "slamadapt/runtime/lab/dse_runner.hpp"

namespace slamadapt::runtime {

namespace {

std::string num(double v, const char* format = "%.4g") {
  if (!std::isfinite(v)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

using Rho = std::function<double(const std::string&, const std::string&)>;

// One table: a row per measure, a column per statistic, rho(measure, statistic) in the cells.
void write_rho_table(std::ostringstream& out, const std::string& title,
                     const std::vector<std::string>& measures, const Rho& rho) {
  const auto& stats = profiles::bound_statistic_names();
  out << title << "\n\n| measure |";
  for (const auto& s : stats) out << " " << s << " |";
  out << "\n|---|";
  for (std::size_t s = 0; s < stats.size(); ++s) out << "---|";
  out << "\n";
  for (const std::string& m : measures) {
    out << "| " << m << " |";
    for (const auto& s : stats) out << " " << num(rho(m, s), "%.3f") << " |";
    out << "\n";
  }
  out << "\n";
}

// Which divergence statistic predicts ATE (and tracking loss); `ok` counts successful samples.
void write_statistic_tables(std::ostringstream& out,
                            const std::vector<profiles::SampleRecord>& records,
                            const std::vector<std::string>& measures, std::size_t ok) {
  std::vector<std::size_t> sweep;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (records[i].point.origin == "default") sweep.push_back(i);
  }
  std::vector<std::size_t> all;
  for (std::size_t i = 0; i < records.size(); ++i) all.push_back(i);

  write_rho_table(out,
                  "Spearman rank correlation of ATE with the stream's divergence, default "
                  "configuration across drop rates (samples that lost track included, as in "
                  "fig3_*.png; " +
                      std::to_string(sweep.size()) + " samples):",
                  measures, [&](const std::string& m, const std::string& s) {
                    std::vector<double> x, y;
                    for (std::size_t i : sweep) {
                      const auto it = records[i].divergence.find(m);
                      if (it == records[i].divergence.end() || records[i].frames_processed == 0) {
                        continue;
                      }
                      x.push_back(profiles::statistic(it->second, s));
                      y.push_back(records[i].ate_m);
                    }
                    return profiles::spearman(x, y);
                  });
  write_rho_table(out,
                  "Spearman rank correlation of ATE with the stream's divergence, all successful "
                  "samples (" +
                      std::to_string(ok) + " samples):",
                  measures, [&](const std::string& m, const std::string& s) {
                    return profiles::ate_rank_correlation(records, m, s, all);
                  });

  // Tracking loss: over every sample that ran SLAM (failed ones included), how the fraction of
  // frames on which tracking was lost ranks with the stream's divergence.
  std::vector<const profiles::SampleRecord*> ran;
  for (const auto& r : records) {
    if (r.frames_processed > 0 && !r.divergence.empty()) ran.push_back(&r);
  }
  write_rho_table(out,
                  "Spearman rank correlation of the tracking-loss fraction (frames lost / frames "
                  "SLAM got) with the stream's divergence, every sample that ran (" +
                      std::to_string(ran.size()) + " samples):",
                  measures, [&](const std::string& m, const std::string& s) {
                    std::vector<double> x, y;
                    for (const auto* r : ran) {
                      const auto it = r->divergence.find(m);
                      if (it == r->divergence.end()) continue;
                      x.push_back(profiles::statistic(it->second, s));
                      y.push_back(double(r->frames_lost) / double(r->frames_processed));
                    }
                    return profiles::spearman(x, y);
                  });
}

// Figure 6: the fastest and the most accurate samples measured against the default configuration.
void write_default_comparison(std::ostringstream& out,
                              const std::vector<profiles::SampleRecord>& records) {
  const profiles::SampleRecord* def = nullptr;
  for (const auto& r : records) {
    if (r.point.id == 0 && r.ok) def = &r;
  }
  if (def == nullptr) {
    out << "the default configuration (id 0) did not run or failed: no figure-6 comparison\n\n";
    return;
  }
  out << "default configuration (id 0, every frame): ATE " << num(def->ate_m) << " m, "
      << num(def->time_per_frame_ms) << " ms/frame\n";
  const profiles::SampleRecord* fastest = nullptr;
  const profiles::SampleRecord* most_accurate = nullptr;
  for (const auto& r : records) {
    if (!r.ok || !std::isfinite(r.ate_m) || !std::isfinite(r.time_per_frame_ms)) continue;
    if (r.ate_m <= def->ate_m &&
        (fastest == nullptr || r.time_per_frame_ms < fastest->time_per_frame_ms)) {
      fastest = &r;
    }
    if (r.time_per_frame_ms <= def->time_per_frame_ms &&
        (most_accurate == nullptr || r.ate_m < most_accurate->ate_m)) {
      most_accurate = &r;
    }
  }
  if (fastest != nullptr) {
    out << "fastest at no worse ATE: id " << fastest->point.id << " (k="
        << fastest->point.keep_every << "): " << num(fastest->time_per_frame_ms)
        << " ms/frame, ATE " << num(fastest->ate_m) << " m -> "
        << num(def->time_per_frame_ms / fastest->time_per_frame_ms, "%.2f") << "x faster\n";
  }
  if (most_accurate != nullptr) {
    out << "lowest ATE at no more time: id " << most_accurate->point.id << " (k="
        << most_accurate->point.keep_every << "): ATE " << num(most_accurate->ate_m) << " m, "
        << num(most_accurate->time_per_frame_ms) << " ms/frame -> ATE x"
        << num(most_accurate->ate_m / def->ate_m, "%.2f") << " of the default\n";
  }
  out << "\n";
}

void write_front(std::ostringstream& out, const std::vector<profiles::SampleRecord>& records,
                 const std::vector<profiles::Objective>& objectives,
                 const std::vector<std::string>& measures, std::size_t ok) {
  const std::vector<std::size_t> front = profiles::pareto_front(records, objectives);
  out << "Pareto front (" << front.size() << " of " << ok << " successful samples; objectives";
  for (auto o : objectives) out << " " << profiles::objective_name(o);
  out << "):\n\n| id | k | ATE (m) | time/frame (ms) | memory (MiB) | energy (J/frame) |";
  for (const std::string& m : measures) out << " " << m << " max | " << m << " p95 |";
  out << "\n|---|---|---|---|---|---|";
  for (std::size_t i = 0; i < measures.size(); ++i) out << "---|---|";
  out << "\n";
  for (std::size_t i : front) {
    const auto& r = records[i];
    out << "| " << r.point.id << " | " << r.point.keep_every << " | " << num(r.ate_m) << " | "
        << num(r.time_per_frame_ms) << " | " << num(r.memory_mb) << " | "
        << num(r.energy_j_per_frame) << " |";
    for (const std::string& m : measures) {
      const auto it = r.divergence.find(m);
      out << " " << (it == r.divergence.end() ? "-" : num(it->second.max)) << " | "
          << (it == r.divergence.end() ? "-" : num(it->second.p95)) << " |";
    }
    out << "\n";
  }
}

}  // namespace

std::string dse_report(const std::vector<profiles::SampleRecord>& records,
                       const std::vector<profiles::Objective>& objectives,
                       const std::vector<std::string>& measures) {
  std::ostringstream out;
  std::size_t ok = 0;
  for (const auto& r : records) ok += r.ok ? 1 : 0;
  out << "samples: " << records.size() << " (" << ok << " ok, " << records.size() - ok
      << " failed)\n\n";
  write_statistic_tables(out, records, measures, ok);
  write_default_comparison(out, records);
  write_front(out, records, objectives, measures, ok);
  return out.str();
}

}  // namespace slamadapt::runtime

namespace slamadapt::runtime {

std::string dse_window_report(const std::vector<profiles::SampleRecord>& records,
                              const std::vector<std::string>& measures,
                              const profiles::WindowTarget& target, double window_s) {
  std::size_t samples = 0, windows = 0, tracked = 0;
  for (const auto& r : records) {
    if (!r.ok || r.windows.empty()) continue;
    ++samples;
    for (const auto& w : r.windows) {
      ++windows;
      if (profiles::window_tracked(w, target)) ++tracked;
    }
  }
  std::ostringstream out;
  char line[512];
  out << "\n## Bounds from windows\n\n";
  if (windows == 0) {
    out << "No windows recorded (results from before window bounds).\n";
    return out.str();
  }
  std::snprintf(line, sizeof line,
                "%zu windows of %.3g s in %zu successful samples; %zu tracked (no frame lost, "
                "RPE <= %.3g m and <= %.3g deg).\n\n",
                windows, window_s, samples, tracked, target.max_rpe_m, target.max_rpe_deg);
  out << line;
  out << "Spearman rank correlation over those windows of each measure's run-time statistic "
         "(largest value in the window) with the window's error, best first by translation:\n\n"
         "| measure | stride | statistic | windows | rho vs RPE (m) | rho vs RPE (deg) | rho vs not tracked |\n"
         "|---|---|---|---|---|---|---|\n";
  std::vector<profiles::WindowCorrelation> rows =
      profiles::window_rank_correlations(records, measures, target);
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
    const double x = std::isnan(a.rho_rpe_m) ? -2.0 : a.rho_rpe_m;
    const double y = std::isnan(b.rho_rpe_m) ? -2.0 : b.rho_rpe_m;
    return x > y;
  });
  for (const auto& c : rows) {
    std::snprintf(line, sizeof line, "| %s | %s | %s | %zu | %.3f | %.3f | %.3f |\n",
                  c.measure.c_str(), policies::to_string(c.stride), c.statistic.c_str(), c.windows,
                  c.rho_rpe_m, c.rho_rpe_deg, c.rho_untracked);
    out << line;
  }
  return out.str();
}

}  // namespace slamadapt::runtime
