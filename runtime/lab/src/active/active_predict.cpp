// Candidate predictions of active_predict.hpp: one raycast warped to 49 views, or 49 raycasts.
#include "slamadapt/runtime/lab/active_predict.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "slamadapt/runtime/divergence/divergence.hpp"

namespace slamadapt::runtime {
namespace {

/// Nearest-neighbour downsampling to w x h (the last camera frame as a prediction-size reference).
void downsample(const Frame& in, int w, int h, IntensityImage& intensity, DepthImage& depth) {
  const int fx = std::max(1, in.width() / w);
  const int fy = std::max(1, in.height() / h);
  intensity.resize(w, h);
  depth.resize(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int sx = std::min(in.width() - 1, x * fx);
      const int sy = std::min(in.height() - 1, y * fy);
      intensity(x, y) = in.intensity(sx, sy);
      depth(x, y) = in.depth_m.empty() ? 0.0f : in.depth_m(sx, sy);
    }
  }
}

/// The engine of the flow measure on prediction-size images: the low-res level at half the
/// prediction resolution (80x60 -> 40x30), enough for a mean displacement.
DivergenceOptions flow_options() {
  DivergenceOptions o;
  o.measures = MeasureSet{Measure::kFlow};
  o.lowres_factor = 2;
  return o;
}

}  // namespace

std::optional<PredictionMethod> parse_prediction_method(std::string_view s) {
  if (s == "raycast") return PredictionMethod::kRaycastEach;
  if (s == "warp") return PredictionMethod::kWarp;
  return std::nullopt;
}

std::string_view to_string(PredictionMethod m) {
  return m == PredictionMethod::kWarp ? "warp" : "raycast";
}

void CandidatePredictorOptions::validate() const {
  const auto bad = [](const char* field, const char* rule) {
    throw std::invalid_argument(std::string("CandidatePredictorOptions.") + field + ": " + rule);
  };
  if (width < 16 || height < 16) bad("width/height", "must be >= 16");
  if (!(intrinsics.fx > 0.0 && intrinsics.fy > 0.0)) bad("intrinsics", "fx, fy must be > 0");
  if (!(camera_pixels_per_prediction_pixel > 0.0))
    bad("camera_pixels_per_prediction_pixel", "must be > 0");
  if (warp_margin_px < 0 || warp_margin_px > std::max(width, height))
    bad("warp_margin_px", "must be in [0, max(width, height)]");
  if (reference_stride < 1 || reference_stride > 4 || width / reference_stride < 16 ||
      height / reference_stride < 16)
    bad("reference_stride", "must be in 1..4 and leave a reference of at least 16x16");
}

struct CandidatePredictor::Impl {
  const slam::Pipeline& pipeline;
  CandidatePredictorOptions o;
  DivergenceEngine histogram_engine;
  DivergenceEngine flow_engine{flow_options()};
  Eigen::Isometry3d T_world_ref = Eigen::Isometry3d::Identity();
  bool have_reference = false;
  long raycasts = 0;
  // The reference view at prediction size (a crop of the wide raycast for kWarp) and its
  // signatures; the wide raycast itself.
  IntensityImage ref_i, hist_ref_i, wide_i, view_i;
  DepthImage ref_d, hist_ref_d, wide_d, view_d;
  FrameSignature flow_ref, hist_ref, view_sig;
  std::vector<std::int32_t> fill;  // crack pixel -> the neighbour it copies, -1: none

  Impl(const slam::Pipeline& p, const CandidatePredictorOptions& opt) : pipeline(p), o(opt) {
    o.validate();
  }

  // kWarp: the reference is raycast on every stride-th pixel (a (w/s) x (h/s) image with the
  // intrinsics scaled by 1/s), plus a margin of margin/s of those pixels on every side.
  int stride() const { return o.method == PredictionMethod::kWarp ? o.reference_stride : 1; }
  int margin() const {
    return o.method == PredictionMethod::kWarp ? o.warp_margin_px / stride() : 0;
  }
  Intrinsics reference_intrinsics() const { return o.intrinsics.scaled(1.0 / stride()); }
  Intrinsics wide_intrinsics() const {
    Intrinsics k = reference_intrinsics();
    k.cx += margin();
    k.cy += margin();
    return k;
  }

  void begin(const Eigen::Isometry3d& T_world_cam, const Frame& last_frame) {
    T_world_ref = T_world_cam;
    const int w = o.width / stride(), h = o.height / stride();
    ref_i.resize(w, h);
    ref_d.resize(w, h);
    if (o.method == PredictionMethod::kWarp) {
      const int m = margin();
      wide_i.resize(w + 2 * m, h + 2 * m);
      wide_d.resize(w + 2 * m, h + 2 * m);
      (void)pipeline.render(T_world_cam, wide_intrinsics(), wide_i, wide_d);
      for (int y = 0; y < h; ++y) {
        std::copy_n(wide_i.row(y + m) + m, w, ref_i.row(y));
        std::copy_n(wide_d.row(y + m) + m, w, ref_d.row(y));
      }
    } else {
      (void)pipeline.render(T_world_cam, o.intrinsics, ref_i, ref_d);
    }
    ++raycasts;
    (void)flow_engine.compute_signature(ref_i, ref_d, reference_intrinsics(), 0.0, flow_ref);
    if (o.reference == PredictionReference::kLastFrame) {
      downsample(last_frame, o.width, o.height, hist_ref_i, hist_ref_d);
      (void)histogram_engine.compute_signature(hist_ref_i, hist_ref_d, o.intrinsics, 0.0, hist_ref);
    } else if (o.method == PredictionMethod::kWarp) {
      // The reference goes through the same warp (its cracks filled alike): none/none gives 0.
      (void)warp(T_world_cam);
      (void)histogram_engine.compute_signature(view_i, view_d, o.intrinsics, 0.0, hist_ref);
    } else {
      (void)histogram_engine.compute_signature(ref_i, ref_d, o.intrinsics, 0.0, hist_ref);
    }
    have_reference = true;
  }

  /// Forward warp of the wide reference into the candidate view; returns the valid fraction.
  double warp(const Eigen::Isometry3d& T_world_cand) {
    const int w = o.width, h = o.height;
    view_i.resize(w, h);
    view_d.resize(w, h);
    std::fill(view_i.pixels.begin(), view_i.pixels.end(), std::uint8_t{0});
    std::fill(view_d.pixels.begin(), view_d.pixels.end(), 0.0f);
    const Eigen::Isometry3f T_cand_ref = (T_world_cand.inverse() * T_world_ref).cast<float>();
    const Eigen::Matrix3f R = T_cand_ref.linear();
    const Eigen::Vector3f t = T_cand_ref.translation();
    const Intrinsics kw = wide_intrinsics();
    const float fx = float(o.intrinsics.fx), fy = float(o.intrinsics.fy);
    const float cx = float(o.intrinsics.cx), cy = float(o.intrinsics.cy);
    const float inv_fx = float(1.0 / kw.fx), inv_fy = float(1.0 / kw.fy);
    const float wcx = float(kw.cx), wcy = float(kw.cy);
    const int s = stride();
    const float half = 0.5f * float(s - 1);
    for (int v = 0; v < wide_d.height; ++v) {
      const float* drow = wide_d.row(v);
      const std::uint8_t* irow = wide_i.row(v);
      const float my = (float(v) - wcy) * inv_fy;
      for (int u = 0; u < wide_d.width; ++u) {
        const float z = drow[u];
        if (!valid_depth(z)) continue;
        const Eigen::Vector3f p = R * Eigen::Vector3f((float(u) - wcx) * inv_fx * z, my * z, z) + t;
        if (!(p.z() > 0.0f)) continue;
        // The s x s block of prediction pixels around the projection (s = 1: the nearest).
        const int x0 = int(std::lround(fx * p.x() / p.z() + cx - half));
        const int y0 = int(std::lround(fy * p.y() / p.z() + cy - half));
        for (int y = std::max(0, y0); y < std::min(h, y0 + s); ++y) {
          for (int x = std::max(0, x0); x < std::min(w, x0 + s); ++x) {
            const std::size_t k = std::size_t(y) * std::size_t(w) + std::size_t(x);
            if (view_d.pixels[k] == 0.0f || p.z() < view_d.pixels[k]) {  // z-buffer: the nearest
              view_d.pixels[k] = p.z();
              view_i.pixels[k] = irow[u];
            }
          }
        }
      }
    }
    // Cracks: an empty pixel between two predicted ones (left/right or up/down) takes the nearer
    // (decided on the splatted pixels only, then applied: a crack is filled, a hole stays).
    std::size_t valid = 0;
    fill.assign(view_d.pixels.size(), -1);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t k = std::size_t(y) * std::size_t(w) + std::size_t(x);
        if (view_d.pixels[k] > 0.0f) {
          ++valid;
          continue;
        }
        const auto consider = [&](std::size_t a, std::size_t b) {
          if (!(view_d.pixels[a] > 0.0f && view_d.pixels[b] > 0.0f)) return;
          const std::size_t n = view_d.pixels[a] <= view_d.pixels[b] ? a : b;
          if (fill[k] < 0 || view_d.pixels[n] < view_d.pixels[std::size_t(fill[k])])
            fill[k] = std::int32_t(n);
        };
        if (x > 0 && x + 1 < w) consider(k - 1, k + 1);
        if (y > 0 && y + 1 < h) consider(k - std::size_t(w), k + std::size_t(w));
        valid += fill[k] >= 0;
      }
    }
    for (std::size_t k = 0; k < fill.size(); ++k) {
      if (fill[k] < 0) continue;
      view_d.pixels[k] = view_d.pixels[std::size_t(fill[k])];
      view_i.pixels[k] = view_i.pixels[std::size_t(fill[k])];
    }
    return double(valid) / double(std::size_t(w) * std::size_t(h));
  }

  policies::CandidatePrediction predict(const Eigen::Isometry3d& T_world_cand,
                                        bool histogram,
                                        IntensityImage* image) {
    policies::CandidatePrediction p;
    if (!have_reference) {
      p.ok = false;
      return p;
    }
    MotionHint hint;
    const Eigen::Isometry3d T_ref_cand = T_world_ref.inverse() * T_world_cand;
    const auto flow_of = [&](const Eigen::Isometry3d& T) {
      hint.T_ref_cur = T;
      const Divergence f = flow_engine.divergence(flow_ref, flow_ref, hint);
      p.flow_valid = f.ok() && f.computed.has(Measure::kFlow);
      return p.flow_valid ? f.flow * stride() * o.camera_pixels_per_prediction_pixel : 0.0;
    };
    if (o.flow_of_parts) {
      Eigen::Isometry3d rotation = T_ref_cand, translation = Eigen::Isometry3d::Identity();
      rotation.translation().setZero();
      translation.translation() = T_ref_cand.translation();
      p.flow_px = flow_of(rotation);
      if (p.flow_valid) p.flow_px += flow_of(translation);
    } else {
      p.flow_px = flow_of(T_ref_cand);
    }
    const bool need_view = histogram || image != nullptr;
    if (o.method == PredictionMethod::kRaycastEach) {
      view_i.resize(o.width, o.height);
      view_d.resize(o.width, o.height);
      p.valid_fraction = pipeline.render(T_world_cand, o.intrinsics, view_i, view_d);
      ++raycasts;
    } else {
      p.valid_fraction = warp(T_world_cand);
    }
    if (need_view && histogram) {
      const DivergenceStatus st =
          histogram_engine.compute_signature(view_i, view_d, o.intrinsics, 0.0, view_sig);
      const Divergence d = histogram_engine.divergence(view_sig, hist_ref);
      p.ok = st == DivergenceStatus::kOk && d.ok();
      p.delta_intensity = d.intensity;
      p.delta_depth = d.depth;
      p.depth_valid = d.depth_valid;
    }
    if (image) *image = view_i;
    return p;
  }
};

CandidatePredictor::CandidatePredictor(const slam::Pipeline& pipeline,
                                       const CandidatePredictorOptions& options)
    : impl_(std::make_unique<Impl>(pipeline, options)) {}
CandidatePredictor::~CandidatePredictor() = default;

void CandidatePredictor::begin(const Eigen::Isometry3d& T_world_cam, const Frame& last_frame) {
  impl_->begin(T_world_cam, last_frame);
}

policies::CandidatePrediction CandidatePredictor::predict(const Eigen::Isometry3d& T_world_cand,
                                                          bool histogram,
                                                          IntensityImage* image) {
  return impl_->predict(T_world_cand, histogram, image);
}

long CandidatePredictor::raycasts() const { return impl_->raycasts; }

}  // namespace slamadapt::runtime
