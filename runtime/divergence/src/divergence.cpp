// The fast divergence engine's dispatch: signatures computed once per frame into reused buffers,
// divergences as dot products of precomputed distributions (the histogram measures) or as passes
// over the shared low-resolution level (the motion measures). The measures themselves live in
// intensity_histograms.cpp, depth_normals.cpp, low_res.cpp, motion_measures.cpp, coarse_align.cpp.
#include "slamadapt/runtime/divergence/divergence.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "distribution.hpp"
#include "motion.hpp"

namespace slamadapt::runtime {

namespace {

constexpr std::array<std::string_view, kMeasureCount> kMeasureNames = {"intensity_kl",
                                                                       "depth_kl",
                                                                       "emd",
                                                                       "windowed",
                                                                       "exposure",
                                                                       "photometric",
                                                                       "geometric",
                                                                       "flow",
                                                                       "align"};

}  // namespace

// ------------------------------------------------------------------------------------------------
std::string_view to_string(Measure m) { return kMeasureNames[size_t(m)]; }

std::optional<Measure> parse_measure(std::string_view name) {
  for (int i = 0; i < kMeasureCount; ++i) {
    if (kMeasureNames[size_t(i)] == name) return Measure(i);
  }
  return std::nullopt;
}

std::string_view describe(DivergenceStatus s) {
  switch (s) {
    case DivergenceStatus::kOk:
      return "ok";
    case DivergenceStatus::kEmptyImage:
      return "the intensity image is empty";
    case DivergenceStatus::kDepthSizeMismatch:
      return "the depth image is not the size of the intensity image";
    case DivergenceStatus::kFrameSizeMismatch:
      return "current and reference frames have different image sizes";
    case DivergenceStatus::kNoSignature:
      return "no signature was computed for a frame";
    case DivergenceStatus::kOptionsMismatch:
      return "the signatures were computed with different divergence options";
  }
  return "unknown divergence status";
}

std::optional<double> Divergence::value(Measure m) const {
  if (!ok() || !computed.has(m)) return std::nullopt;
  switch (m) {
    case Measure::kIntensityKl:
      return intensity;
    case Measure::kDepthKl:
      if (!depth_valid) return std::nullopt;
      return depth;
    case Measure::kIntensityEmd:
      return intensity_emd;
    case Measure::kIntensityWindowedKl:
      return intensity_windowed;
    case Measure::kIntensityExposureKl:
      return intensity_exposure;
    case Measure::kPhotometric:
      return photometric;
    case Measure::kGeometric:
      return geometric;
    case Measure::kFlow:
      return flow;
    case Measure::kAlign:
      return align;
  }
  return std::nullopt;
}

double DivergenceOptions::influence_angle() const {
  return influence_angle_rad > 0.0 ? influence_angle_rad : std::numbers::pi / sphere_rings;
}

void DivergenceOptions::validate() const {
  // Every broken field is named, so that a config is fixed in one go.
  std::string problems;
  auto rule = [&problems](bool ok, const char* field, const std::string& text) {
    if (ok) return;
    problems += (problems.empty() ? "DivergenceOptions." : "; DivergenceOptions.");
    problems += field;
    problems += ": " + text;
  };
  auto finite_positive = [](double x) { return x > 0.0 && std::isfinite(x); };
  rule(measures.bits != 0 && (measures.bits >> kMeasureCount) == 0,
       "measures",
       "must name at least one of the known measures");
  rule(finite_positive(intensity_smoothing),
       "intensity_smoothing",
       "must be finite and > 0 (got " + std::to_string(intensity_smoothing) + ")");
  rule(window_cols >= 1 && window_cols <= 64, "window_cols", "must be in 1..64");
  rule(window_rows >= 1 && window_rows <= 64, "window_rows", "must be in 1..64");
  rule(finite_positive(exposure_target_std), "exposure_target_std", "must be finite and > 0");
  rule(exposure_bins >= 2 && exposure_bins <= 256, "exposure_bins", "must be in 2..256");
  rule(exposure_max_gain >= 1.0 && std::isfinite(exposure_max_gain),
       "exposure_max_gain",
       "must be finite and >= 1");
  rule(sphere_rings >= 2 && sphere_rings <= 64,
       "sphere_rings",
       "must be in 2..64 (got " + std::to_string(sphere_rings) + ")");
  rule(influence_angle_rad >= 0.0 && influence_angle_rad <= std::numbers::pi / 2,
       "influence_angle_rad",
       "must be 0 (= pi/N) or in (0, pi/2]");
  rule(finite_positive(depth_smoothing), "depth_smoothing", "must be finite and > 0");
  rule(max_relative_depth_jump > 0.0, "max_relative_depth_jump", "must be > 0");
  rule(difference_step_px >= 1 && difference_step_px <= 64,
       "difference_step_px",
       "must be in 1..64");
  rule(normal_stride_px >= 1 && normal_stride_px <= 64, "normal_stride_px", "must be in 1..64");
  rule(min_valid_normals >= 1, "min_valid_normals", "must be >= 1");
  rule(lookup_cells_per_face >= 4 && lookup_cells_per_face <= 512,
       "lookup_cells_per_face",
       "must be in 4..512");
  rule(lowres_factor >= 1 && lowres_factor <= 64,
       "lowres_factor",
       "must be in 1..64 (got " + std::to_string(lowres_factor) + ")");
  rule(photometric_saturation_margin >= 0.0 && photometric_saturation_margin < 64.0,
       "photometric_saturation_margin",
       "must be in [0, 64) grey levels");
  rule(photometric_max_gain >= 1.0 && std::isfinite(photometric_max_gain),
       "photometric_max_gain",
       "must be finite and >= 1");
  rule(finite_positive(geometric_moved_threshold),
       "geometric_moved_threshold",
       "must be finite and > 0");
  rule(motion_min_valid_pixels >= 1, "motion_min_valid_pixels", "must be >= 1");
  rule(align_iterations >= 1 && align_iterations <= 50, "align_iterations", "must be in 1..50");
  rule(align_pyramid_levels >= 1 && align_pyramid_levels <= 3,
       "align_pyramid_levels",
       "must be in 1..3");
  if (!problems.empty()) throw std::invalid_argument(problems);
}

// ------------------------------------------------------------------------------------------------
DivergenceEngine::DivergenceEngine(const DivergenceOptions& options) : options_(options) {
  options_.validate();
  layout_ = SphereBinLayout::make(options_.sphere_rings);
  cos_alpha_ = std::cos(options_.influence_angle());
  inv_one_minus_cos_alpha_ = 1.0 / (1.0 - cos_alpha_);
  build_sphere_lookup();
}

DivergenceStatus DivergenceEngine::compute_signature(const Frame& frame,
                                                     FrameSignature& out) const {
  return compute_signature(frame.intensity, frame.depth_m, frame.intrinsics, frame.t_s, out);
}

DivergenceStatus DivergenceEngine::compute_signature(const IntensityImage& intensity,
                                                     const DepthImage& depth_m,
                                                     const Intrinsics& intrinsics,
                                                     double t_s,
                                                     FrameSignature& out) const {
  out.status_ = DivergenceStatus::kNoSignature;
  if (intensity.empty() || intensity.size() != size_t(intensity.width) * size_t(intensity.height)) {
    return out.status_ = DivergenceStatus::kEmptyImage;
  }
  const bool has_depth = !depth_m.empty();
  if (has_depth && (depth_m.width != intensity.width || depth_m.height != intensity.height ||
                    depth_m.size() != intensity.size())) {
    return out.status_ = DivergenceStatus::kDepthSizeMismatch;
  }
  out.measures_ = options_.measures;
  out.bin_count_ = layout_.size();
  out.width_ = intensity.width;
  out.height_ = intensity.height;
  out.t_s_ = t_s;
  out.normal_count_ = 0;
  const MeasureSet m = options_.measures;
  if (m.any_histogram()) compute_intensity(intensity, out);
  if (m.any_motion()) {
    const bool rays = m.has(Measure::kFlow) || m.has(Measure::kAlign);
    detail::build_low_res(intensity,
                          depth_m,
                          intrinsics,
                          options_.lowres_factor,
                          rays,
                          options_.use_avx2,
                          out.grey_columns_,
                          out.low_res_);
    if (m.has(Measure::kAlign)) {
      out.align_.resize(size_t(options_.align_pyramid_levels));
      detail::build_align_levels(out.low_res_, options_.align_half_resolution, out.align_);
    }
  }
  if (m.has(Measure::kDepthKl)) {
    out.depth_hist_.resize(size_t(layout_.size()));
    std::fill(out.depth_hist_.begin(), out.depth_hist_.end(), 0.0);
    if (has_depth) compute_depth(depth_m, intrinsics, out);
    out.depth_.p.resize(out.depth_hist_.size());
    out.depth_.log_p.resize(out.depth_hist_.size());
    detail::fill_distribution(out.depth_hist_.data(),
                              layout_.size(),
                              options_.depth_smoothing,
                              out.depth_.p,
                              out.depth_.log_p,
                              out.depth_.neg_entropy);
  }
  return out.status_ = DivergenceStatus::kOk;
}

Divergence DivergenceEngine::divergence(const FrameSignature& c, const FrameSignature& r) const {
  return divergence(c, r, MotionHint{});
}

Divergence DivergenceEngine::divergence(const FrameSignature& c,
                                        const FrameSignature& r,
                                        const MotionHint& hint) const {
  return divergence(c, r, hint, options_.measures);
}

Divergence DivergenceEngine::divergence(const FrameSignature& c,
                                        const FrameSignature& r,
                                        const MotionHint& hint,
                                        MeasureSet only) const {
  Divergence d;
  if (!c.ok() || !r.ok()) {
    d.status = !c.ok() ? c.status() : r.status();
    return d;
  }
  const MeasureSet m_requested = options_.measures;
  if (c.measures_ != options_.measures || r.measures_ != options_.measures ||
      c.bin_count_ != layout_.size() || r.bin_count_ != layout_.size() ||
      (m_requested.any_motion() && (c.low_res_.factor != options_.lowres_factor ||
                                    r.low_res_.factor != options_.lowres_factor))) {
    d.status = DivergenceStatus::kOptionsMismatch;
    return d;
  }
  if (c.width_ != r.width_ || c.height_ != r.height_) {
    d.status = DivergenceStatus::kFrameSizeMismatch;
    return d;
  }
  const MeasureSet m = m_requested & only;
  d.status = DivergenceStatus::kOk;
  d.computed = m;
  if (m.has(Measure::kIntensityKl)) {
    d.intensity = detail::kl(c.intensity_.p, c.intensity_.neg_entropy, r.intensity_.log_p);
  }
  if (m.has(Measure::kDepthKl)) {
    d.depth_valid = c.normal_count_ >= options_.min_valid_normals &&
                    r.normal_count_ >= options_.min_valid_normals;
    if (d.depth_valid) d.depth = detail::kl(c.depth_.p, c.depth_.neg_entropy, r.depth_.log_p);
  }
  if (m.has(Measure::kIntensityEmd)) {
    double e = 0.0;
    for (int u = 0; u + 1 < detail::kGreyLevels; ++u)
      e += std::abs(c.cdf_[size_t(u)] - r.cdf_[size_t(u)]);
    d.intensity_emd = e;
  }
  if (m.has(Measure::kIntensityWindowedKl)) {
    const size_t windows = c.windows_.size();
    double sum = 0.0;
    for (size_t w = 0; w < windows; ++w) {
      sum += detail::kl(c.windows_[w].p, c.windows_[w].neg_entropy, r.windows_[w].log_p);
    }
    d.intensity_windowed = sum / double(windows);
  }
  if (m.has(Measure::kIntensityExposureKl)) {
    d.intensity_exposure = detail::kl(c.exposure_.p, c.exposure_.neg_entropy, r.exposure_.log_p);
  }
  if (m.any_motion()) motion_divergence(c, r, hint, m, d);
  return d;
}

void DivergenceEngine::motion_divergence(const FrameSignature& c,
                                         const FrameSignature& r,
                                         const MotionHint& hint,
                                         MeasureSet m,
                                         Divergence& d) const {
  const int min_pixels = options_.motion_min_valid_pixels;
  auto drop = [&d](Measure measure) { d.computed.bits &= ~(1u << unsigned(measure)); };
  if (m.has(Measure::kPhotometric)) {
    const detail::PhotometricFit fit =
        detail::photometric_residual(c.low_res_,
                                     r.low_res_,
                                     options_.photometric_saturation_margin,
                                     options_.photometric_max_gain);
    if (fit.pixels >= min_pixels) {
      d.photometric = fit.residual;
      d.photometric_gain = fit.gain;
      d.photometric_offset = fit.offset;
    } else {
      drop(Measure::kPhotometric);
    }
  }
  if (m.has(Measure::kGeometric)) {
    const detail::GeometricChange g =
        detail::geometric_residual(c.low_res_, r.low_res_, options_.geometric_moved_threshold);
    if (g.pixels >= min_pixels) {
      d.geometric = g.mean_relative;
      d.geometric_moved_fraction = g.moved_fraction;
    } else {
      drop(Measure::kGeometric);
    }
  }
  const std::optional<Eigen::Isometry3d> predicted = detail::hinted_motion(hint, c.t_s_ - r.t_s_);
  if (m.has(Measure::kFlow)) {
    if (predicted) {
      d.flow = detail::expected_flow(r.low_res_, *predicted);
    } else {
      drop(Measure::kFlow);
    }
  }
  if (m.has(Measure::kAlign)) {
    const detail::AlignEstimate e =
        detail::coarse_align(std::span<const detail::AlignLevel>(c.align_),
                             std::span<const detail::AlignLevel>(r.align_),
                             predicted.value_or(Eigen::Isometry3d::Identity()),
                             options_.align_iterations,
                             min_pixels);
    if (e.ok) {
      d.align_T_ref_cur = e.T_ref_cur;
      d.align_iterations = e.iterations;
      d.align = detail::expected_flow(r.low_res_, e.T_ref_cur);
    } else {
      drop(Measure::kAlign);
    }
  }
}

}  // namespace slamadapt::runtime