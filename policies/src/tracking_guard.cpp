#include "slamadapt/policies/tracking_guard.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace slamadapt::policies {

const char* to_string(GuardReason reason) {
  switch (reason) {
    case GuardReason::kNone:
      return "none";
    case GuardReason::kLost:
      return "lost";
    case GuardReason::kLowInliers:
      return "low_inliers";
    case GuardReason::kHighResidual:
      return "high_residual";
    case GuardReason::kInlierDrop:
      return "inlier_drop";
    case GuardReason::kBackoff:
      return "backoff";
  }
  return "unknown";
}

void TrackingGuardOptions::validate() const {
  std::ostringstream out;
  auto field = [&](const char* name, double value, const char* rule) {
    out << "TrackingGuardOptions." << name << " = " << value << ": " << rule << "\n";
  };
  if (!(min_inlier_fraction >= 0.0 && min_inlier_fraction <= 1.0)) {
    field("min_inlier_fraction", min_inlier_fraction, "must be in [0, 1]");
  }
  if (!(max_residual_m > 0.0)) field("max_residual_m", max_residual_m, "must be > 0 (+inf: off)");
  if (!(inlier_drop_fraction > 0.0 && inlier_drop_fraction <= 1.0)) {
    field("inlier_drop_fraction", inlier_drop_fraction, "must be in (0, 1]");
  }
  if (!(std::isfinite(mean_reports) && mean_reports >= 1.0)) {
    field("mean_reports", mean_reports, "must be finite and >= 1");
  }
  if (min_reports_for_drop < 1) field("min_reports_for_drop", min_reports_for_drop, "must be >= 1");
  if (hold_frames < 1) field("hold_frames", hold_frames, "must be >= 1");
  if (soft_hold_frames < 1) field("soft_hold_frames", soft_hold_frames, "must be >= 1");
  if (!(soft_tau_scale > 0.0 && soft_tau_scale <= 1.0)) {
    field("soft_tau_scale", soft_tau_scale, "must be in (0, 1]");
  }
  if (max_hold_frames < 0) field("max_hold_frames", max_hold_frames, "must be >= 0 (0: no limit)");
  if (max_hold_frames > 0 && backoff_frames < 1) {
    field("backoff_frames", backoff_frames, "must be >= 1 when max_hold_frames > 0");
  }
  std::string text = out.str();
  if (!text.empty()) text.pop_back();
  if (!text.empty()) throw std::invalid_argument("invalid tracking guard options:\n" + text);
}

TrackingGuard::TrackingGuard(const TrackingGuardOptions& options) : options_(options) {
  options_.validate();
}

void TrackingGuard::reset() noexcept {
  mean_ = 0.0;
  mean_count_ = 0;
  force_left_ = 0;
  force_reason_ = GuardReason::kNone;
  soft_left_ = 0;
  run_ = 0;
  backoff_left_ = 0;
  reports_ = forced_frames_ = scaled_frames_ = backoff_count_ = 0;
}

double TrackingGuard::inlier_mean() const noexcept {
  return mean_count_ > 0 ? mean_ : std::numeric_limits<double>::quiet_NaN();
}

void TrackingGuard::report(const TrackingQuality& q) noexcept {
  const TrackingGuardOptions& o = options_;
  ++reports_;
  const bool inliers_measured = q.inlier_fraction >= 0.0 && q.inlier_fraction <= 1.0;  // NaN fails
  const bool residual_measured = q.residual_m >= 0.0;                                  // NaN fails

  GuardReason hard = GuardReason::kNone;
  if (q.lost) {
    hard = GuardReason::kLost;
  } else if (inliers_measured && q.inlier_fraction < o.min_inlier_fraction) {
    hard = GuardReason::kLowInliers;
  } else if (residual_measured && q.residual_m > o.max_residual_m) {
    hard = GuardReason::kHighResidual;
  }
  if (hard != GuardReason::kNone) {
    force_left_ = o.hold_frames;
    force_reason_ = hard;
  }

  if (!q.lost && inliers_measured) {
    if (mean_count_ >= o.min_reports_for_drop &&
        q.inlier_fraction < (1.0 - o.inlier_drop_fraction) * mean_) {
      soft_left_ = o.soft_hold_frames;
    }
    // Exponential mean whose first values are a plain average (weight 1/n until n reaches
    // mean_reports), so that it does not start biased toward its initial value.
    ++mean_count_;
    const double w = 1.0 / std::min(static_cast<double>(mean_count_), o.mean_reports);
    mean_ += w * (q.inlier_fraction - mean_);
  }
}

GuardAdvice TrackingGuard::advise() noexcept {
  const TrackingGuardOptions& o = options_;
  GuardAdvice a;
  const bool armed = force_left_ > 0 || soft_left_ > 0;
  if (backoff_left_ > 0) {
    --backoff_left_;
    if (armed) a.reason = GuardReason::kBackoff;
    if (a.reason == GuardReason::kBackoff) ++backoff_count_;
  } else if (force_left_ > 0) {
    a.force_keep = true;
    a.reason = force_reason_;
    ++forced_frames_;
  } else if (soft_left_ > 0) {
    a.tau_scale = o.soft_tau_scale;
    a.reason = GuardReason::kInlierDrop;
    ++scaled_frames_;
  }
  // Holds count received frames, during a back-off too (a hold armed long ago is stale by then).
  force_left_ = std::max(0, force_left_ - 1);
  soft_left_ = std::max(0, soft_left_ - 1);

  const bool guarded = a.force_keep || a.tau_scale != 1.0;
  run_ = guarded ? run_ + 1 : 0;
  if (o.max_hold_frames > 0 && run_ >= o.max_hold_frames) {
    run_ = 0;
    backoff_left_ = o.backoff_frames;
  }
  return a;
}

}  // namespace slamadapt::policies
