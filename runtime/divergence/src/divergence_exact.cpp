// Exact brute-force reference of every divergence measure (the test oracle). Written for clarity:
// Eigen vectors for back-projection, a loop over all bins per normal, logarithms inside the KL sum.
#include "slamadapt/runtime/divergence/divergence_exact.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <optional>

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

void drop(Divergence& d, Measure m) { d.computed.bits &= ~(1u << unsigned(m)); }

void motion_measures(const Frame& current,
                     const Frame& reference,
                     const DivergenceOptions& o,
                     const MotionHint& hint,
                     Divergence& d);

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

LowResLevel low_res(const Frame& frame, int f) {
  LowResLevel l;
  l.factor = f;
  l.width = frame.intensity.width / f;
  l.height = frame.intensity.height / f;
  l.intrinsics = frame.intrinsics.scaled(1.0 / f);
  const size_t n = size_t(l.width) * size_t(l.height);
  l.grey.assign(n, 0.0f);
  l.depth_m.assign(n, 0.0f);
  l.inverse_depth.assign(n, 0.0f);
  double sum = 0.0, sum_sq = 0.0;
  for (int j = 0; j < l.height; ++j) {
    for (int i = 0; i < l.width; ++i) {
      double g = 0.0, z = 0.0;
      int valid = 0;
      for (int y = j * f; y < (j + 1) * f; ++y) {
        for (int x = i * f; x < (i + 1) * f; ++x) {
          g += frame.intensity(x, y);
          if (!frame.depth_m.empty() && valid_depth(frame.depth_m(x, y))) {
            z += frame.depth_m(x, y);
            ++valid;
          }
        }
      }
      const size_t p = size_t(j) * size_t(l.width) + size_t(i);
      l.grey[p] = float(g / (f * f));
      sum += l.grey[p];
      sum_sq += double(l.grey[p]) * l.grey[p];
      if (2 * valid >= f * f) {
        l.depth_m[p] = float(z / valid);
        l.inverse_depth[p] = float(valid / z);
        ++l.depth_count;
      }
    }
  }
  l.grey_mean = n > 0 ? sum / double(n) : 0.0;
  l.grey_std =
      n > 0 ? std::sqrt(std::max(0.0, sum_sq / double(n) - l.grey_mean * l.grey_mean)) : 0.0;
  return l;
}

double expected_flow(const LowResLevel& ref, const Eigen::Isometry3d& T_ref_cur) {
  const Eigen::Isometry3d T_cur_ref = T_ref_cur.inverse();
  const Intrinsics& k = ref.intrinsics;
  double total = 0.0;
  int count = 0;
  for (int v = 0; v < ref.height; ++v) {
    for (int u = 0; u < ref.width; ++u) {
      const double rho = ref.inverse_depth[size_t(v) * size_t(ref.width) + size_t(u)];
      const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      // A point with depth moves with the whole motion; one without (rho = 0) is at infinity.
      const Eigen::Vector3d p = rho > 0.0 ? Eigen::Vector3d(T_cur_ref * (ray / rho))
                                          : Eigen::Vector3d(T_cur_ref.linear() * ray);
      if (!(p.z() > 0.0)) continue;
      const Eigen::Vector2d moved(k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy);
      total += (moved - Eigen::Vector2d(u, v)).norm();
      ++count;
    }
  }
  return count > 0 ? total / count * ref.factor : 0.0;
}

Divergence divergence(const Frame& current, const Frame& reference, const DivergenceOptions& o) {
  return divergence(current, reference, o, MotionHint{});
}

Divergence divergence(const Frame& current,
                      const Frame& reference,
                      const DivergenceOptions& o,
                      const MotionHint& hint) {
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
  if (m.any_motion()) motion_measures(current, reference, o, hint, d);
  return d;
}

namespace {

void motion_measures(const Frame& current,
                     const Frame& reference,
                     const DivergenceOptions& o,
                     const MotionHint& hint,
                     Divergence& d) {
  const LowResLevel lc = low_res(current, o.lowres_factor);
  const LowResLevel lr = low_res(reference, o.lowres_factor);
  const size_t n = lc.grey.size();
  drop(d, Measure::kAlign);  // not part of the oracle
  if (o.measures.has(Measure::kPhotometric)) {
    const double lo = o.photometric_saturation_margin, hi = 255.0 - lo;
    std::vector<size_t> used;
    for (size_t p = 0; p < n; ++p) {
      if (lc.grey[p] >= lo && lc.grey[p] <= hi && lr.grey[p] >= lo && lr.grey[p] <= hi) {
        used.push_back(p);
      }
    }
    if (int(used.size()) >= o.motion_min_valid_pixels) {
      // Least squares by the normal equations of [r 1] [a b]^T = c.
      Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
      Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
      for (size_t p : used) {
        const Eigen::Vector2d row(lr.grey[p], 1.0);
        A += row * row.transpose();
        rhs += row * double(lc.grey[p]);
      }
      const double count = double(used.size());
      const double mean_r = A(0, 1) / count;
      const double var_r = A(0, 0) / count - mean_r * mean_r;
      double a = 1.0;
      if (var_r > 1e-6)
        a = std::clamp(Eigen::Vector2d(A.ldlt().solve(rhs))(0),
                       1.0 / o.photometric_max_gain,
                       o.photometric_max_gain);
      const double b = rhs(1) / count - a * mean_r;
      double sum = 0.0;
      for (size_t p : used) sum += std::abs(lc.grey[p] - (a * lr.grey[p] + b));
      d.photometric = sum / count;
      d.photometric_gain = a;
      d.photometric_offset = b;
    } else {
      drop(d, Measure::kPhotometric);
    }
  }
  if (o.measures.has(Measure::kGeometric)) {
    int count = 0, moved = 0;
    double sum = 0.0;
    for (size_t p = 0; p < n; ++p) {
      if (!(lc.depth_m[p] > 0.0f && lr.depth_m[p] > 0.0f)) continue;
      const double rel = std::abs(double(lc.depth_m[p]) - lr.depth_m[p]) / lr.depth_m[p];
      ++count;
      sum += rel;
      moved += rel > o.geometric_moved_threshold ? 1 : 0;
    }
    if (count >= o.motion_min_valid_pixels) {
      d.geometric = sum / count;
      d.geometric_moved_fraction = double(moved) / count;
    } else {
      drop(d, Measure::kGeometric);
    }
  }
  if (o.measures.has(Measure::kFlow)) {
    std::optional<Eigen::Isometry3d> T = hint.T_ref_cur;
    if (!T && hint.angular_rate_rad_s) {
      const double dt = hint.dt_s > 0.0 ? hint.dt_s : std::max(0.0, current.t_s - reference.t_s);
      const Eigen::Vector3d w = *hint.angular_rate_rad_s * dt;
      T = Eigen::Isometry3d::Identity();
      if (w.norm() > 0.0) T->linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).matrix();
    }
    if (T && T->matrix().allFinite()) {
      d.flow = expected_flow(lr, *T);
    } else {
      drop(d, Measure::kFlow);
    }
  }
}

}  // namespace

}  // namespace slamadapt::runtime::exact
