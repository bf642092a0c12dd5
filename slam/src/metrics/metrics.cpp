// ATE, RPE and association as TUM's associate.py / evaluate_ate.py / evaluate_rpe.py compute them,
// their quirks reproduced on purpose (dict semantics for duplicate stamps, find_closest_index's
// binary search, the "j is the last pose" exclusion): the same figures as the tools everyone cites.
#include "slamadapt/slam/metrics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <numeric>
#include <string>
#include <tuple>

namespace slamadapt::slam {
namespace {

/// Stamp -> index of the last pose with that stamp (Python dict semantics), sorted by stamp.
/// `keep` filters poses out before they enter the dictionary.
template <typename Keep>
std::vector<std::pair<double, std::size_t>> unique_stamps(const Trajectory& trajectory,
                                                          Keep keep) {
  std::map<double, std::size_t> by_stamp;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    if (keep(trajectory[i])) by_stamp[trajectory[i].t_s] = i;
  }
  return {by_stamp.begin(), by_stamp.end()};
}

/// evaluate_rpe.py's find_closest_index: a binary search that remembers the closest element it
/// visited. `sorted` must not be empty.
std::size_t find_closest_index(const std::vector<double>& sorted, double t) {
  std::size_t beginning = 0;
  std::size_t end = sorted.size();
  double difference = std::abs(sorted[0] - t);
  std::size_t best = 0;
  while (beginning < end) {
    const std::size_t middle = (end + beginning) / 2;
    if (std::abs(sorted[middle] - t) < difference) {
      difference = std::abs(sorted[middle] - t);
      best = middle;
    }
    if (t == sorted[middle]) return middle;
    if (sorted[middle] > t) {
      end = middle;
    } else {
      beginning = middle + 1;
    }
  }
  return best;
}

/// numpy.median: mean of the two middle values for an even count.
double median_of(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t n = values.size();
  std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(n / 2), values.end());
  const double upper = values[n / 2];
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + std::ptrdiff_t(n / 2));
  return 0.5 * (lower + upper);
}

/// evaluate_rpe.py's transform44 (a normalised quaternion and the translation).
Eigen::Matrix4d transform44(const StampedPose& pose) { return pose.T_world_cam().matrix(); }

std::int64_t proc_status_kib(const char* key) {
  std::ifstream status("/proc/self/status");
  std::string line;
  const std::string prefix = std::string(key) + ":";
  while (std::getline(status, line)) {
    if (line.rfind(prefix, 0) == 0) {
      try {
        return std::stoll(line.substr(prefix.size()));  // "VmHWM:   12345 kB"
      } catch (const std::exception&) {
        return 0;
      }
    }
  }
  return 0;
}

/// The overlap check of evaluate_trajectory: estimate stamps that map to distinct estimate stamps
/// through the ground truth and back. Throws MetricsError when fewer than 2 do.
void check_rpe_overlap(const std::vector<double>& stamps_gt, const std::vector<double>& stamps_est,
                       double offset_s) {
  std::vector<std::size_t> returned;
  for (const double t_est : stamps_est) {
    const double t_gt = stamps_gt[find_closest_index(stamps_gt, t_est + offset_s)];
    returned.push_back(find_closest_index(stamps_est, t_gt - offset_s));
  }
  std::sort(returned.begin(), returned.end());
  if (std::unique(returned.begin(), returned.end()) - returned.begin() < 2) {
    throw MetricsError(
        "RPE: the timestamps of the two trajectories barely overlap (fewer than 2 estimate "
        "poses have a distinct nearest ground-truth pose); are these the right files?");
  }
}

/// --fixed_delta --delta_unit f over n estimate poses: index_est = 0..n-1, j = closest index to
/// i + delta, pairs whose j is the last pose are dropped (as TUM does, which also drops
/// (n-2, n-1) for delta 1).
std::vector<std::pair<std::size_t, std::size_t>> fixed_delta_pairs(std::size_t n,
                                                                   int delta_frames) {
  std::vector<double> index_est(n);
  std::iota(index_est.begin(), index_est.end(), 0.0);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = find_closest_index(index_est, index_est[i] + delta_frames);
    if (j != n - 1) pairs.emplace_back(i, j);
  }
  return pairs;
}

}  // namespace

ErrorStats error_stats(std::vector<double> values) {
  ErrorStats stats;
  stats.count = values.size();
  if (values.empty()) return stats;
  const double n = double(values.size());
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const double v : values) {
    sum += v;
    sum_sq += v * v;
  }
  stats.mean = sum / n;
  stats.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (const double v : values) var += (v - stats.mean) * (v - stats.mean);
  stats.std = std::sqrt(var / n);
  const auto [min_it, max_it] = std::minmax_element(values.begin(), values.end());
  stats.min = *min_it;
  stats.max = *max_it;
  stats.median = median_of(std::move(values));
  return stats;
}

void AssociationOptions::validate() const {
  if (!(max_difference_s > 0.0) || !std::isfinite(max_difference_s)) {
    throw MetricsError("association max_difference_s must be a finite value > 0 (got " +
                       std::to_string(max_difference_s) + ")");
  }
  if (!std::isfinite(offset_s)) {
    throw MetricsError("association offset_s must be finite");
  }
}

void RpeOptions::validate() const {
  if (delta_frames < 1) {
    throw MetricsError("RPE delta_frames must be >= 1 (got " + std::to_string(delta_frames) + ")");
  }
  if (!std::isfinite(offset_s)) {
    throw MetricsError("RPE offset_s must be finite");
  }
}

std::vector<Association> associate(const Trajectory& first, const Trajectory& second,
                                   const AssociationOptions& options) {
  options.validate();
  const auto all = [](const StampedPose&) { return true; };
  const auto a_stamps = unique_stamps(first, all);
  const auto b_stamps = unique_stamps(second, all);

  // Candidates: |a - (b + offset)| < max_difference. The sorted second list bounds the search to a
  // window around a - offset; the exact test below decides, so the set equals associate.py's.
  struct Candidate {
    double diff;
    double a;
    double b;
    std::size_t ia;  // position in a_stamps / b_stamps
    std::size_t ib;
  };
  std::vector<Candidate> candidates;
  const double pad = options.max_difference_s * 1.5 + 1e-9;
  for (std::size_t ia = 0; ia < a_stamps.size(); ++ia) {
    const double a = a_stamps[ia].first;
    const double lo = a - options.offset_s - pad;
    auto it = std::lower_bound(b_stamps.begin(), b_stamps.end(), lo,
                               [](const auto& entry, double v) { return entry.first < v; });
    for (; it != b_stamps.end() && it->first <= a - options.offset_s + pad; ++it) {
      const double b = it->first;
      const double diff = std::abs(a - (b + options.offset_s));
      if (diff < options.max_difference_s) {
        candidates.push_back({diff, a, b, ia, std::size_t(it - b_stamps.begin())});
      }
    }
  }
  // Python sorts the tuples (diff, a, b): by difference, then stamps.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return std::tie(x.diff, x.a, x.b) < std::tie(y.diff, y.a, y.b);
  });
  std::vector<bool> a_used(a_stamps.size(), false);
  std::vector<bool> b_used(b_stamps.size(), false);
  std::vector<std::pair<double, Association>> matches;
  for (const Candidate& c : candidates) {
    if (a_used[c.ia] || b_used[c.ib]) continue;
    a_used[c.ia] = true;
    b_used[c.ib] = true;
    matches.push_back({c.a, {a_stamps[c.ia].second, b_stamps[c.ib].second}});
  }
  std::sort(matches.begin(), matches.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<Association> result;
  result.reserve(matches.size());
  for (const auto& m : matches) result.push_back(m.second);
  return result;
}

AteResult compute_ate(const Trajectory& gt, const Trajectory& est, const AteOptions& options) {
  options.validate();
  AteResult result;
  result.associations = associate(gt, est, options.association);
  const std::size_t n = result.associations.size();
  if (n < 3) {
    throw MetricsError("ATE needs at least 3 associated poses, found " + std::to_string(n) +
                       " (ground truth " + std::to_string(gt.size()) + " poses, estimate " +
                       std::to_string(est.size()) + " poses, max difference " +
                       std::to_string(options.association.max_difference_s) +
                       " s): do the timestamps overlap?");
  }
  // evaluate_ate.py align(model = estimate, data = ground truth).
  Eigen::Matrix3Xd model(3, std::ptrdiff_t(n));
  Eigen::Matrix3Xd data(3, std::ptrdiff_t(n));
  for (std::size_t k = 0; k < n; ++k) {
    model.col(std::ptrdiff_t(k)) = est[result.associations[k].second].t_world_cam;
    data.col(std::ptrdiff_t(k)) = gt[result.associations[k].first].t_world_cam;
  }
  // The least-squares rigid motion (Umeyama 1991, without scale): the same closed form as
  // evaluate_ate.py's SVD of the cross-covariance with the reflection fix.
  const Eigen::Matrix4d T = Eigen::umeyama(model, data, false);
  const Eigen::Matrix3d rot = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d trans = T.topRightCorner<3, 1>();

  result.T_gt_est.linear() = rot;
  result.T_gt_est.translation() = trans;
  result.errors_m.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto col = std::ptrdiff_t(k);
    result.errors_m[k] = (rot * model.col(col) + trans - data.col(col)).norm();
  }
  result.translation_m = error_stats(result.errors_m);
  return result;
}

RpeResult compute_rpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& options) {
  options.validate();
  // read_trajectory: poses with an all-zero quaternion are skipped (NaNs never get past our reader).
  const auto oriented = [](const StampedPose& p) { return p.has_orientation(); };
  const auto gt_entries = unique_stamps(gt, oriented);
  const auto est_entries = unique_stamps(est, oriented);
  if (gt_entries.size() < 2 || est_entries.size() < 2) {
    throw MetricsError("RPE needs at least 2 poses with orientation in each trajectory (ground truth " +
                       std::to_string(gt_entries.size()) + ", estimate " +
                       std::to_string(est_entries.size()) + ")");
  }
  std::vector<double> stamps_gt;
  std::vector<double> stamps_est;
  for (const auto& e : gt_entries) stamps_gt.push_back(e.first);
  for (const auto& e : est_entries) stamps_est.push_back(e.first);

  check_rpe_overlap(stamps_gt, stamps_est, options.offset_s);
  const auto pairs = fixed_delta_pairs(stamps_est.size(), options.delta_frames);

  std::vector<double> gt_intervals;
  for (std::size_t k = 1; k < stamps_gt.size(); ++k) {
    gt_intervals.push_back(stamps_gt[k] - stamps_gt[k - 1]);
  }
  const double gt_max_time_difference = 2.0 * median_of(gt_intervals);

  RpeResult result;
  std::vector<double> trans_errors;
  std::vector<double> rot_errors_deg;
  for (const auto& [i, j] : pairs) {
    const double stamp_est_0 = stamps_est[i];
    const double stamp_est_1 = stamps_est[j];
    const std::size_t g0 = find_closest_index(stamps_gt, stamp_est_0 + options.offset_s);
    const std::size_t g1 = find_closest_index(stamps_gt, stamp_est_1 + options.offset_s);
    const double stamp_gt_0 = stamps_gt[g0];
    const double stamp_gt_1 = stamps_gt[g1];
    if (std::abs(stamp_gt_0 - (stamp_est_0 + options.offset_s)) > gt_max_time_difference ||
        std::abs(stamp_gt_1 - (stamp_est_1 + options.offset_s)) > gt_max_time_difference) {
      continue;
    }
    const Eigen::Matrix4d est_0 = transform44(est[est_entries[i].second]);
    const Eigen::Matrix4d est_1 = transform44(est[est_entries[j].second]);
    const Eigen::Matrix4d gt_0 = transform44(gt[gt_entries[g0].second]);
    const Eigen::Matrix4d gt_1 = transform44(gt[gt_entries[g1].second]);
    // ominus(a, b) = a^-1 b
    const Eigen::Matrix4d rel_est = est_1.inverse() * est_0;
    const Eigen::Matrix4d rel_gt = gt_1.inverse() * gt_0;
    const Eigen::Matrix4d error44 = rel_est.inverse() * rel_gt;
    RpePair pair;
    pair.t_est_0_s = stamp_est_0;
    pair.t_est_1_s = stamp_est_1;
    pair.t_gt_0_s = stamp_gt_0;
    pair.t_gt_1_s = stamp_gt_1;
    pair.translation_m = error44.block<3, 1>(0, 3).norm();
    const double c = std::clamp((error44.block<3, 3>(0, 0).trace() - 1.0) / 2.0, -1.0, 1.0);
    pair.rotation_deg = std::acos(c) * 180.0 / std::numbers::pi;
    trans_errors.push_back(pair.translation_m);
    rot_errors_deg.push_back(pair.rotation_deg);
    result.pairs.push_back(pair);
  }
  if (result.pairs.size() < 2) {
    throw MetricsError("RPE: fewer than 2 pose pairs have ground truth within " +
                       std::to_string(gt_max_time_difference) +
                       " s (twice the median ground-truth interval)");
  }
  result.translation_m = error_stats(std::move(trans_errors));
  result.rotation_deg = error_stats(std::move(rot_errors_deg));
  return result;
}

FrameTimeStats frame_time_stats(std::vector<double> times_ms) {
  FrameTimeStats stats;
  stats.frames = times_ms.size();
  if (times_ms.empty()) return stats;
  std::sort(times_ms.begin(), times_ms.end());
  stats.total_ms = std::accumulate(times_ms.begin(), times_ms.end(), 0.0);
  stats.mean_ms = stats.total_ms / double(times_ms.size());
  stats.median_ms = median_of(times_ms);
  // Nearest rank: the smallest value with at least 95 % of the values at or below it.
  const auto rank = std::size_t(std::ceil(0.95 * double(times_ms.size())));
  stats.p95_ms = times_ms[std::max<std::size_t>(rank, 1) - 1];
  stats.max_ms = times_ms.back();
  stats.fps = stats.total_ms > 0.0 ? 1000.0 * double(times_ms.size()) / stats.total_ms : 0.0;
  return stats;
}

std::int64_t peak_memory_bytes() { return proc_status_kib("VmHWM") * 1024; }

std::int64_t current_memory_bytes() { return proc_status_kib("VmRSS") * 1024; }

}  // namespace slamadapt::slam
