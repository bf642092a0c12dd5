// Exact brute-force reference of every divergence measure (the test oracle). Written for clarity:
// Eigen vectors for back-projection, a loop over all bins per normal, logarithms inside the KL sum.
#include "slamadapt/runtime/divergence_exact.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

#include "exposure_rebin.hpp"

namespace slamadapt::runtime::exact {

namespace {

constexpr int kGreyLevels = 256;

Eigen::Vector3d back_project(const Intrinsics& k, int u, int v, double z) {
  return {(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z};
}

DivergenceStatus check_frame(const Frame& f) {
  if (f.intensity.empty()) return DivergenceStatus::kEmptyImage;
  if (!f.depth_m.empty() &&
      (f.depth_m.width != f.intensity.width || f.depth_m.height != f.intensity.height)) {
    return DivergenceStatus::kDepthSizeMismatch;
  }
  return DivergenceStatus::kOk;
}

}  // namespace

std::vector<double> intensity_histogram(
    const IntensityImage& image, int x0, int y0, int x1, int y1) {
  std::vector<double> h(kGreyLevels, 0.0);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) h[image(x, y)] += 1.0;
  }
  return h;
}

std::vector<double> exposure_histogram(const IntensityImage& image, const DivergenceOptions& o) {
  double sum = 0.0, sum_sq = 0.0;
  for (std::uint8_t g : image.pixels) {
    sum += g;
    sum_sq += double(g) * double(g);
  }
  const double n = double(image.size());
  const double mean = sum / n;
  const double var = std::max(0.0, sum_sq / n - mean * mean);
  const double gain = detail::exposure_gain(std::sqrt(var), o);
  std::vector<double> h(size_t(o.exposure_bins), 0.0);
  for (std::uint8_t g : image.pixels) {
    detail::rebin_grey_level(g, 1.0, mean, gain, o.exposure_bins, h.data());
  }
  return h;
}

std::vector<Eigen::Vector3d> depth_normals(const DepthImage& depth,
                                           const Intrinsics& k,
                                           const DivergenceOptions& o) {
  std::vector<Eigen::Vector3d> normals;
  const int step = o.difference_step_px;
  for (int v = step; v < depth.height - step; v += o.normal_stride_px) {
    for (int u = step; u < depth.width - step; u += o.normal_stride_px) {
      const double zc = depth(u, v);
      const std::array<std::pair<int, int>, 4> nb = {
          std::pair{u - step, v}, {u + step, v}, {u, v - step}, {u, v + step}};
      if (!valid_depth(depth(u, v))) continue;
      bool usable = true;
      for (const auto& [x, y] : nb) {
        const float z = depth(x, y);
        usable =
            usable && valid_depth(z) && std::abs(double(z) - zc) <= o.max_relative_depth_jump * zc;
      }
      if (!usable) continue;
      const Eigen::Vector3d dx = back_project(k, u + step, v, depth(u + step, v)) -
                                 back_project(k, u - step, v, depth(u - step, v));
      const Eigen::Vector3d dy = back_project(k, u, v + step, depth(u, v + step)) -
                                 back_project(k, u, v - step, depth(u, v - step));
      Eigen::Vector3d n = dx.cross(dy);
      if (!(n.squaredNorm() > 0.0)) continue;
      n.normalize();
      if (n.dot(back_project(k, u, v, zc)) > 0.0) n = -n;
      normals.push_back(n);
    }
  }
  return normals;
}

std::vector<double> sphere_histogram(std::span<const Eigen::Vector3d> normals,
                                     const SphereBinLayout& layout,
                                     double alpha) {
  const double cos_a = std::cos(alpha);
  std::vector<double> h(size_t(layout.size()), 0.0);
  for (const Eigen::Vector3d& n : normals) {
    for (int b = 0; b < layout.size(); ++b) {
      const double d = n.dot(layout.centres[size_t(b)]);
      if (d > cos_a) h[size_t(b)] += (d - cos_a) / (1.0 - cos_a);
    }
  }
  return h;
}

double smoothed_kl(std::span<const double> c, std::span<const double> r, double s) {
  assert(c.size() == r.size());
  double nc = 0.0, nr = 0.0;
  for (double x : c) nc += x;
  for (double x : r) nr += x;
  const double bins = double(c.size());
  double kl = 0.0;
  for (size_t u = 0; u < c.size(); ++u) {
    const double pc = (c[u] + s) / (nc + bins * s);
    const double pr = (r[u] + s) / (nr + bins * s);
    kl += pc * std::log(pc / pr);
  }
  return std::max(0.0, kl);
}

double emd(std::span<const double> c, std::span<const double> r) {
  assert(c.size() == r.size());
  double nc = 0.0, nr = 0.0;
  for (double x : c) nc += x;
  for (double x : r) nr += x;
  double cc = 0.0, cr = 0.0, e = 0.0;
  for (size_t u = 0; u + 1 < c.size(); ++u) {
    cc += c[u] / nc;
    cr += r[u] / nr;
    e += std::abs(cc - cr);
  }
  return e;
}

Divergence divergence(const Frame& current, const Frame& reference, const DivergenceOptions& o) {
  o.validate();
  Divergence d;
  if (const DivergenceStatus s = check_frame(current); s != DivergenceStatus::kOk) {
    d.status = s;
    return d;
  }
  if (const DivergenceStatus s = check_frame(reference); s != DivergenceStatus::kOk) {
    d.status = s;
    return d;
  }
  if (current.width() != reference.width() || current.height() != reference.height()) {
    d.status = DivergenceStatus::kFrameSizeMismatch;
    return d;
  }
  const MeasureSet m = o.measures;
  d.status = DivergenceStatus::kOk;
  d.computed = m;
  const IntensityImage& ic = current.intensity;
  const IntensityImage& ir = reference.intensity;
  const int w = ic.width, h = ic.height;
  if (m.has(Measure::kIntensityKl) || m.has(Measure::kIntensityEmd)) {
    const auto hc = intensity_histogram(ic, 0, 0, w, h);
    const auto hr = intensity_histogram(ir, 0, 0, w, h);
    if (m.has(Measure::kIntensityKl)) d.intensity = smoothed_kl(hc, hr, o.intensity_smoothing);
    if (m.has(Measure::kIntensityEmd)) d.intensity_emd = emd(hc, hr);
  }
  if (m.has(Measure::kIntensityWindowedKl)) {
    const int cols = std::min(o.window_cols, w), rows = std::min(o.window_rows, h);
    double sum = 0.0;
    for (int wy = 0; wy < rows; ++wy) {
      for (int wx = 0; wx < cols; ++wx) {
        const int x0 = int(std::int64_t(wx) * w / cols), x1 = int(std::int64_t(wx + 1) * w / cols);
        const int y0 = int(std::int64_t(wy) * h / rows), y1 = int(std::int64_t(wy + 1) * h / rows);
        sum += smoothed_kl(intensity_histogram(ic, x0, y0, x1, y1),
                           intensity_histogram(ir, x0, y0, x1, y1),
                           o.intensity_smoothing);
      }
    }
    d.intensity_windowed = sum / double(cols * rows);
  }
  if (m.has(Measure::kIntensityExposureKl)) {
    d.intensity_exposure =
        smoothed_kl(exposure_histogram(ic, o), exposure_histogram(ir, o), o.intensity_smoothing);
  }
  if (m.has(Measure::kDepthKl)) {
    const SphereBinLayout layout = SphereBinLayout::make(o.sphere_rings);
    const double alpha = o.influence_angle();
    const auto nc = current.depth_m.empty() ? std::vector<Eigen::Vector3d>{}
                                            : depth_normals(current.depth_m, current.intrinsics, o);
    const auto nr = reference.depth_m.empty()
                        ? std::vector<Eigen::Vector3d>{}
                        : depth_normals(reference.depth_m, reference.intrinsics, o);
    d.depth_valid = int(nc.size()) >= o.min_valid_normals && int(nr.size()) >= o.min_valid_normals;
    if (d.depth_valid) {
      d.depth = smoothed_kl(sphere_histogram(nc, layout, alpha),
                            sphere_histogram(nr, layout, alpha),
                            o.depth_smoothing);
    }
  }
  return d;
}

}  // namespace slamadapt::runtime::exact
