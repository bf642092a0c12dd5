// Photometric and geometric residuals and the expected optical flow, on the shared low-res level.
//
// Photometric: auto-exposure changes the gain and offset of the whole image, so the residual is
// taken after the least-squares fit cur ~ a ref + b over the pixels unsaturated in both:
//   a = cov(r, c) / var(r) (clamped to [1/g, g]), b = mean(c) - a mean(r),
//   residual = mean |c - a r - b|.
// The mean absolute value (not the RMS) keeps a few occlusion pixels from dominating.
//
// Expected flow of a motion T_ref_cur = (R, t) (T_cur_ref = T_ref_cur^-1 = (R', t')): a reference
// pixel with ray m = ((u - cx)/fx, (v - cy)/fy, 1) and inverse depth rho sees its point at
// P_ref = m / rho, i.e. P_cur ~ R' m + t' rho in homogeneous terms (rho = 0: a point at infinity,
// moved by the rotation alone). Its displacement is fx (P_cur.x/P_cur.z - m.x), fy (P_cur.y/P_cur.z
// - m.y) in level pixels; times f in full-resolution pixels (the level's intrinsics are the
// full-resolution ones scaled by 1/f, so distances scale by exactly f).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>

#include "motion.hpp"

namespace slamadapt::runtime::detail {

namespace {

using F4 = float __attribute__((vector_size(16)));
using I4 = std::int32_t __attribute__((vector_size(16)));
/// Pixels per float partial sum before it is added to a double: keeps the float sums' rounding
/// (of values centred on 128 grey levels, below 2^7 * 2^7 * 256 = 2^22) far below 1e-3.
constexpr size_t kBatch = 256;

inline F4 load4(const float* p) {
  F4 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
inline double lanes_sum(F4 v) { return double(v[0]) + double(v[1]) + double(v[2]) + double(v[3]); }

/// Sums over the pixels unsaturated in both frames of 1, r, c, r^2, r c (r, c centred on 128),
/// four pixels at a time in GCC/Clang vector extensions (GCC does not vectorise float reductions
/// itself without -ffast-math); the last n % 4 pixels are added one by one.
struct FitSums {
  double n = 0, r = 0, c = 0, rr = 0, rc = 0;
};
FitSums fit_sums(const float* c, const float* r, size_t n, float lo, float hi) {
  FitSums s;
  size_t p = 0;
  while (p + 4 <= n) {
    F4 k{}, sr{}, sc{}, srr{}, src{};
    const size_t end = std::min(n - n % 4, p + kBatch);
    for (; p < end; p += 4) {
      const F4 cv = load4(c + p), rv = load4(r + p);
      const I4 use = (cv >= lo) & (cv <= hi) & (rv >= lo) & (rv <= hi);
      const F4 cc = use ? cv - 128.0f : F4{}, rr = use ? rv - 128.0f : F4{};
      k += use ? F4{} + 1.0f : F4{};
      sr += rr;
      sc += cc;
      srr += rr * rr;
      src += rr * cc;
    }
    s.n += lanes_sum(k);
    s.r += lanes_sum(sr);
    s.c += lanes_sum(sc);
    s.rr += lanes_sum(srr);
    s.rc += lanes_sum(src);
  }
  for (; p < n; ++p) {
    if (!(c[p] >= lo && c[p] <= hi && r[p] >= lo && r[p] <= hi)) continue;
    const double cc = c[p] - 128.0, rr = r[p] - 128.0;
    s.n += 1.0;
    s.r += rr;
    s.c += cc;
    s.rr += rr * rr;
    s.rc += rr * cc;
  }
  return s;
}

/// Sum of |c - a r - b| over the same pixels (a, b for the centred values).
double abs_residual_sum(
    const float* c, const float* r, size_t n, float lo, float hi, float a, float b) {
  double total = 0.0;
  size_t p = 0;
  while (p + 4 <= n) {
    F4 acc{};
    const size_t end = std::min(n - n % 4, p + kBatch);
    for (; p < end; p += 4) {
      const F4 cv = load4(c + p), rv = load4(r + p);
      const I4 use = (cv >= lo) & (cv <= hi) & (rv >= lo) & (rv <= hi);
      const F4 e = (cv - 128.0f) - a * (rv - 128.0f) - b;
      acc += use ? (e < 0.0f ? -e : e) : F4{};
    }
    total += lanes_sum(acc);
  }
  for (; p < n; ++p) {
    if (!(c[p] >= lo && c[p] <= hi && r[p] >= lo && r[p] <= hi)) continue;
    total += std::abs((c[p] - 128.0) - a * (r[p] - 128.0) - b);
  }
  return total;
}

}  // namespace

PhotometricFit photometric_residual(const LowResLevel& cur,
                                    const LowResLevel& ref,
                                    double saturation_margin,
                                    double max_gain) {
  PhotometricFit fit;
  if (cur.grey.size() != ref.grey.size()) return fit;
  const float lo = float(saturation_margin), hi = float(255.0 - saturation_margin);
  const size_t n = cur.grey.size();
  const float* c = cur.grey.data();
  const float* r = ref.grey.data();
  // The fit on values centred on 128 (c' = c - 128): the same a, and b = b' + 128 (1 - a).
  const FitSums s = fit_sums(c, r, n, lo, hi);
  fit.pixels = int(s.n);
  if (fit.pixels < 2) return fit;
  const double mr = s.r / s.n, mc = s.c / s.n;
  const double var_r = s.rr / s.n - mr * mr;
  const double cov = s.rc / s.n - mr * mc;
  // A flat reference (var ~ 0) says nothing about the gain: fit the offset only.
  const double a = var_r > 1e-6 ? std::clamp(cov / var_r, 1.0 / max_gain, max_gain) : 1.0;
  const double b_centred = mc - a * mr;
  fit.gain = a;
  fit.offset = b_centred + 128.0 * (1.0 - a);
  fit.residual = abs_residual_sum(c, r, n, lo, hi, float(a), float(b_centred)) / s.n;
  return fit;
}

GeometricChange geometric_residual(const LowResLevel& cur,
                                   const LowResLevel& ref,
                                   double moved_threshold) {
  GeometricChange g;
  if (cur.depth_m.size() != ref.depth_m.size()) return g;
  const size_t n = cur.depth_m.size();
  const float* zc = cur.depth_m.data();
  const float* zr = ref.depth_m.data();
  const float threshold = float(moved_threshold);
  int count = 0, moved = 0;
  double sum = 0.0;
  for (size_t p = 0; p < n; ++p) {
    if (!(zc[p] > 0.0f && zr[p] > 0.0f)) continue;
    const float rel = std::abs(zc[p] - zr[p]) / zr[p];
    ++count;
    sum += rel;
    moved += rel > threshold ? 1 : 0;
  }
  g.pixels = count;
  if (count == 0) return g;
  g.mean_relative = sum / count;
  g.moved_fraction = double(moved) / count;
  return g;
}

double expected_flow(const LowResLevel& ref, const Eigen::Isometry3d& T_ref_cur) {
  const int w = ref.width, h = ref.height;
  if (w == 0 || h == 0 || ref.inverse_depth.size() != size_t(w) * size_t(h)) return 0.0;
  const Eigen::Isometry3d T_cur_ref = T_ref_cur.inverse();
  const Eigen::Matrix3f R = T_cur_ref.linear().cast<float>();
  const Eigen::Vector3f t = T_cur_ref.translation().cast<float>();
  const Intrinsics& k = ref.intrinsics;
  const float fx = float(k.fx), fy = float(k.fy);
  const float inv_fx = float(1.0 / k.fx), inv_fy = float(1.0 / k.fy);
  const float cx = float(k.cx), cy = float(k.cy);
  double total = 0.0;
  int count = 0;
  for (int v = 0; v < h; ++v) {
    const float my = (float(v) - cy) * inv_fy;
    const float* rho = ref.inverse_depth.data() + size_t(v) * size_t(w);
    // Per row in float with a select for the mask, so that the loop vectorises; rows add in double.
    float row_sum = 0.0f;
    int row_count = 0;
    for (int u = 0; u < w; ++u) {
      const float mx = (float(u) - cx) * inv_fx;
      const float px = R(0, 0) * mx + R(0, 1) * my + R(0, 2) + t.x() * rho[u];
      const float py = R(1, 0) * mx + R(1, 1) * my + R(1, 2) + t.y() * rho[u];
      const float pz = R(2, 0) * mx + R(2, 1) * my + R(2, 2) + t.z() * rho[u];
      const bool in_front = pz > 0.0f;
      const float inv_z = 1.0f / (in_front ? pz : 1.0f);
      const float du = fx * (px * inv_z - mx), dv = fy * (py * inv_z - my);
      row_sum += in_front ? std::sqrt(du * du + dv * dv) : 0.0f;
      row_count += in_front ? 1 : 0;
    }
    total += row_sum;
    count += row_count;
  }
  return count > 0 ? total / count * ref.factor : 0.0;
}

std::optional<Eigen::Isometry3d> hinted_motion(const MotionHint& hint, double dt_default_s) {
  if (hint.T_ref_cur) {
    if (!hint.T_ref_cur->matrix().allFinite()) return std::nullopt;
    return *hint.T_ref_cur;
  }
  if (hint.angular_rate_rad_s) {
    const double dt = hint.dt_s > 0.0 ? hint.dt_s : std::max(0.0, dt_default_s);
    const Eigen::Vector3d w = *hint.angular_rate_rad_s * dt;
    if (!w.allFinite()) return std::nullopt;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const double angle = w.norm();
    if (angle > 0.0) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
    return T;
  }
  return std::nullopt;
}

}  // namespace slamadapt::runtime::detail
