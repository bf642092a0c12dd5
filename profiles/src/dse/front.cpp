#include <algorithm>
#include <cmath>

#include "slamadapt/profiles/dse_front.hpp"
#include "slamadapt/profiles/pareto.hpp"

namespace slamadapt::profiles {

std::string objective_metric(Objective objective) {
  switch (objective) {
    case Objective::kAte: return "ate_m";
    case Objective::kTime: return "time_per_frame_ms";
    case Objective::kMemory: return "memory_mb";
    case Objective::kEnergy: return "energy_j_per_frame";
  }
  return "?";
}

void FrontOptions::validate() const {
  if (pipeline.empty()) throw DseError("front: no pipeline name");
  const auto& names = bound_statistic_names();
  if (statistic == "window") {
    const auto& candidates = window_statistic_candidates();
    if (std::none_of(candidates.begin(), candidates.end(), [&](const policies::StatisticSpec& c) {
          return c.same_as(window_statistic);
        })) {
      std::string known;
      for (const auto& c : candidates) known.append(known.empty() ? "" : ", ").append(c.name());
      throw DseError("window statistic '" + window_statistic.name() +
                     "' is not one the DSE records (" + known + ")");
    }
    if (!(bound_quantile > 0.0 && bound_quantile <= 1.0)) {
      throw DseError("bound quantile must be in (0, 1]");
    }
    if (!(window_s > 0.0) || !(target.max_rpe_m > 0.0) || !(target.max_rpe_deg > 0.0)) {
      throw DseError("window length and window targets must be > 0");
    }
  } else if (std::find(names.begin(), names.end(), statistic) == names.end()) {
    throw DseError("unknown MS-bound statistic '" + statistic +
                   "' (expected max, mean, p50, p95, p99 or window)");
  }
  if (objectives.empty()) throw DseError("front: no objectives");
}

namespace {

double bound_of(const SampleRecord& r, const std::string& measure, const std::string& stat) {
  const auto it = r.divergence.find(measure);
  if (it == r.divergence.end()) return 0.0;
  const double v = statistic(it->second, stat);
  return std::isfinite(v) ? v : 0.0;
}

std::optional<double> finite_or_none(double v) {
  if (std::isfinite(v)) return v;
  return std::nullopt;
}

}  // namespace

bool window_tracked(const WindowRecord& w, const WindowTarget& target) {
  return w.lost == 0 && std::isfinite(w.rpe_m) && std::isfinite(w.rpe_deg) &&
         w.rpe_m <= target.max_rpe_m && w.rpe_deg <= target.max_rpe_deg;
}

double window_bound(const SampleRecord& r, const std::string& measure,
                    policies::DivergenceStride stride, const policies::StatisticSpec& spec,
                    double bound_quantile, const WindowTarget& target) {
  const std::string key = window_statistic_key(measure, stride, spec);
  std::vector<double> values;
  for (const WindowRecord& w : r.windows) {
    if (!window_tracked(w, target)) continue;
    const auto it = w.statistic.find(key);
    if (it != w.statistic.end() && !std::isnan(it->second)) values.push_back(it->second);
  }
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  // Nearest rank, as the run-time statistic (policies/divergence_statistic.hpp).
  const auto rank = static_cast<std::size_t>(std::ceil(bound_quantile * double(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

std::vector<WindowCorrelation> window_rank_correlations(std::span<const SampleRecord> records,
                                                        const std::vector<std::string>& measures,
                                                        const WindowTarget& target) {
  std::vector<WindowCorrelation> out;
  for (const auto stride : window_strides()) {
  for (const std::string& m : measures) {
    for (const policies::StatisticSpec& spec : window_statistic_candidates()) {
      WindowCorrelation c;
      c.measure = m;
      c.stride = stride;
      c.statistic = spec.name();
      const std::string key = window_statistic_key(m, stride, spec);
      std::vector<double> x, e_m, e_deg, untracked;
      for (const SampleRecord& r : records) {
        if (!r.ok) continue;
        for (const WindowRecord& w : r.windows) {
          const auto it = w.statistic.find(key);
          if (it == w.statistic.end() || !std::isfinite(it->second)) continue;
          x.push_back(it->second);
          e_m.push_back(w.rpe_m);
          e_deg.push_back(w.rpe_deg);
          untracked.push_back(window_tracked(w, target) ? 0.0 : 1.0);
          if (std::isfinite(w.rpe_m)) ++c.windows;
        }
      }
      c.rho_rpe_m = spearman(x, e_m);
      c.rho_rpe_deg = spearman(x, e_deg);
      c.rho_untracked = spearman(x, untracked);
      out.push_back(std::move(c));
    }
  }
  }
  return out;
}

ProfileFile front_profile_file(std::span<const SampleRecord> records, const FrontOptions& options) {
  options.validate();
  std::vector<std::size_t> front = pareto_front(records, options.objectives);
  if (front.empty()) {
    throw DseError("no successful sample: there is no front to write (see the error column of "
                   "the results file)");
  }
  std::sort(front.begin(), front.end(), [&](std::size_t a, std::size_t b) {
    if (records[a].time_per_frame_ms != records[b].time_per_frame_ms) {
      return records[a].time_per_frame_ms < records[b].time_per_frame_ms;
    }
    return records[a].point.id < records[b].point.id;
  });
  ProfileFile file;
  file.pipeline = options.pipeline;
  file.provenance = options.provenance;
  const bool windows = options.statistic == "window";
  if (windows) {
    file.divergence = DivergenceInfo::for_window_bounds(options.intensity_measure,
                                                        options.depth_measure,
                                                        options.stride,
                                                        options.window_statistic);
    file.divergence.bound_window_s = options.window_s;
    file.divergence.bound_quantile = options.bound_quantile;
  } else {
    file.divergence.intensity = options.intensity_measure;
    file.divergence.depth = options.depth_measure;
    file.divergence.statistic = options.statistic;
  }
  for (Objective o : options.objectives) file.objectives.push_back(objective_metric(o));
  for (std::size_t i : front) {
    const SampleRecord& r = records[i];
    Profile p;
    p.name = "dse" + std::to_string(r.point.id) + "-k" + std::to_string(r.point.keep_every);
    p.params = r.point.params;
    if (windows) {
      // A sample that tracked no window gets bound 0: it covers nothing beyond a still camera.
      const auto bound = [&](const std::string& measure) {
        const double b = window_bound(r, measure, options.stride, options.window_statistic,
                                      options.bound_quantile, options.target);
        return std::isfinite(b) ? b : 0.0;
      };
      p.ms_bound.intensity = bound(options.intensity_measure);
      p.ms_bound.depth = bound(options.depth_measure);
    } else {
      p.ms_bound.intensity = bound_of(r, options.intensity_measure, options.statistic);
      p.ms_bound.depth = bound_of(r, options.depth_measure, options.statistic);
    }
    if (std::isfinite(r.keep_fraction)) p.keep_fraction = r.keep_fraction;
    p.metrics.ate_m = r.ate_m;
    p.metrics.time_per_frame_ms = r.time_per_frame_ms;
    p.metrics.memory_mb = finite_or_none(r.memory_mb);
    p.metrics.energy_j_per_frame = finite_or_none(r.energy_j_per_frame);
    file.profiles.push_back(std::move(p));
  }
  return file;
}

HypervolumeFrame hypervolume_frame(const std::vector<std::span<const SampleRecord>>& runs,
                                   std::span<const Objective> objectives) {
  HypervolumeFrame frame;
  frame.min.assign(objectives.size(), std::numeric_limits<double>::infinity());
  frame.max.assign(objectives.size(), -std::numeric_limits<double>::infinity());
  for (const auto& run : runs) {
    const ObjectiveTable table = objective_table(run, objectives);
    for (const auto& p : table.points) {
      for (std::size_t k = 0; k < p.size(); ++k) {
        frame.min[k] = std::min(frame.min[k], p[k]);
        frame.max[k] = std::max(frame.max[k], p[k]);
      }
    }
  }
  return frame;
}

double normalised_hypervolume(std::span<const SampleRecord> records,
                              std::span<const Objective> objectives, const HypervolumeFrame& frame,
                              std::ptrdiff_t first_n) {
  std::vector<SampleRecord> chosen(records.begin(), records.end());
  std::sort(chosen.begin(), chosen.end(),
            [](const SampleRecord& a, const SampleRecord& b) { return a.point.id < b.point.id; });
  if (first_n >= 0 && static_cast<std::size_t>(first_n) < chosen.size()) {
    chosen.resize(static_cast<std::size_t>(first_n));
  }
  const ObjectiveTable table = objective_table(chosen, objectives);
  std::vector<ObjectivePoint> points;
  for (const auto& p : table.points) {
    ObjectivePoint q(p.size());
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double span = frame.max[k] - frame.min[k];
      q[k] = span > 0.0 ? (p[k] - frame.min[k]) / span : 0.0;
    }
    points.push_back(std::move(q));
  }
  const std::vector<double> reference(objectives.size(), 1.1);
  return hypervolume(points, reference);
}

double ate_rank_correlation(std::span<const SampleRecord> records, const std::string& measure,
                            const std::string& stat, std::span<const std::size_t> which) {
  std::vector<double> x, y;
  auto add = [&](const SampleRecord& r) {
    if (!r.ok) return;
    const auto it = r.divergence.find(measure);
    if (it == r.divergence.end()) return;
    x.push_back(statistic(it->second, stat));
    y.push_back(r.ate_m);
  };
  if (which.empty()) {
    for (const SampleRecord& r : records) add(r);
  } else {
    for (std::size_t i : which) add(records[i]);
  }
  return spearman(x, y);
}

}  // namespace slamadapt::profiles
