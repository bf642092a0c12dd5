// Coarse direct alignment: the gate's own estimate of the camera motion since the reference.
//
// Inverse-compositional Gauss-Newton on exposure-normalised grey levels (g - mean)/std of each
// frame, coarse to fine over a small pyramid (10x7, 20x15, 40x30 at VGA by default). The
// reference's pixels with depth and texture give points P; the warp of such a pixel under
// T = T_cur_ref is pi(T P). Per iteration
//   r_k = I_cur(pi(T P_k)) - I_ref(x_k),
//   delta = (H + lambda diag)^-1 sum_k J_k r_k,  T <- T exp(delta)^-1,
// where J_k = grad I_ref(x_k) d pi/dP [I | -[P]x] is the derivative at the reference (delta =
// (translation, rotation), a left perturbation of P) and H = sum J_k J_k^T: both are computed once
// per frame (build_align_levels), when the frame could become a reference, so an iteration costs
// one warp, one bilinear sample and six multiply-adds per point. Points that warp outside the image
// or behind the camera, and residuals above kTrimResidual (occlusions, specular spots), are dropped
// by subtracting their J J^T from H, so the step stays the least-squares one over the points used.
// exp(delta) is taken as (AngleAxis(rotation), translation), exact to first order, which is all
// Gauss-Newton needs.
//
// Two safeguards, both measured on fr1_rpy (docs/divergence.md): a step that raises the truncated
// cost sum min(r^2, trim^2) is undone and retried with 10x the damping (Levenberg-Marquardt), and
// the coarser levels estimate the rotation only (the lower-right 3x3 block of the system): at 20x15
// and below a sideways translation looks like a pan, and free 6-DoF steps there ran away (mean
// estimated flow twice the true one four frames apart on fr1_rpy).
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

#include "motion.hpp"

namespace slamadapt::runtime::detail {

namespace {

/// Pixels with a normalised gradient below this (per level pixel) add nothing but cost.
constexpr float kMinGradient = 0.1f;
/// A pixel whose neighbours' depths differ from its own by more than this fraction sits on a depth
/// edge, where the block mean is a depth nothing has: not used.
constexpr float kMaxRelativeDepthStep = 0.1f;
/// Residuals above this (in grey standard deviations) are taken as outliers.
constexpr float kTrimResidual = 1.5f;
/// Levenberg damping added to H's diagonal, relative to its mean diagonal entry: keeps the step
/// finite where the level cannot tell a rotation from a translation (a narrow field of view).
constexpr double kDamping = 1e-4;
/// Convergence: a step that moves the image by less than this many pixels of the level (0.8
/// full-resolution pixels at 40x30). Tighter (0.02, 0.003) gave the same accuracy on fr1_rpy with
/// 10-20% more iterations.
constexpr double kConvergedPx = 0.05;

}  // namespace

namespace {

/// Fills out.grey and out.depth_m with the s x s block means of a level (grey normalised as
/// (g - mean) * inv_std; depth over valid samples, when at least half of them are valid).
void reduce(const float* grey,
            const float* depth,
            int src_width,
            int src_height,
            const Intrinsics& src_intrinsics,
            int s,
            float mean,
            float inv_std,
            AlignLevel& out) {
  const int w = src_width / s, h = src_height / s;
  out.width = w;
  out.height = h;
  out.intrinsics = s == 1 ? src_intrinsics : src_intrinsics.scaled(1.0 / s);
  const size_t n = size_t(w) * size_t(h);
  out.grey.resize(n);
  out.depth_m.resize(n);
  for (auto* a : {&out.ray_x, &out.ray_y, &out.rho, &out.u, &out.v, &out.value}) a->resize(n);
  out.jacobian.resize(6 * n);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      float g = 0.0f, zs = 0.0f;
      int zn = 0;
      for (int dy = 0; dy < s; ++dy) {
        for (int dx = 0; dx < s; ++dx) {
          const size_t p = size_t(j * s + dy) * size_t(src_width) + size_t(i * s + dx);
          g += grey[p];
          zs += depth[p];
          zn += depth[p] > 0.0f ? 1 : 0;
        }
      }
      const size_t q = size_t(j) * size_t(w) + size_t(i);
      out.grey[q] = (g / float(s * s) - mean) * inv_std;
      out.depth_m[q] = 2 * zn >= s * s ? zs / float(zn) : 0.0f;
    }
  }
}

/// Selects the reference points of a level (depth, no depth edge, texture), their Jacobians and H.
void select_points(AlignLevel& out) {
  const int w = out.width, h = out.height;
  const Intrinsics& k = out.intrinsics;
  const float fx = float(k.fx), fy = float(k.fy), cx = float(k.cx), cy = float(k.cy);
  std::array<double, 36> H{};
  int m = 0;
  double depth_sum = 0.0;
  const float* img = out.grey.data();
  const float* depth = out.depth_m.data();
  for (int j = 1; j + 1 < h; ++j) {
    for (int i = 1; i + 1 < w; ++i) {
      const size_t q = size_t(j) * size_t(w) + size_t(i);
      const float z = depth[q];
      if (!(z > 0.0f)) continue;
      const float step = kMaxRelativeDepthStep * z;
      bool smooth = true;
      for (const size_t nb : {q - 1, q + 1, q - size_t(w), q + size_t(w)}) {
        smooth = smooth && depth[nb] > 0.0f && std::abs(depth[nb] - z) <= step;
      }
      if (!smooth) continue;
      const float gx = 0.5f * (img[q + 1] - img[q - 1]);
      const float gy = 0.5f * (img[q + size_t(w)] - img[q - size_t(w)]);
      if (gx * gx + gy * gy < kMinGradient * kMinGradient) continue;
      const float mx = (float(i) - cx) / fx, my = (float(j) - cy) / fy;
      const float X = mx * z, Y = my * z;
      // J = (a, b, c | -b Z + c Y, a Z - c X, -a Y + b X) with (a, b, c) = grad I . d pi / dP.
      const float a = gx * fx / z, b = gy * fy / z, c = -(a * X + b * Y) / z;
      const std::array<float, 6> J = {a, b, c, -b * z + c * Y, a * z - c * X, -a * Y + b * X};
      out.ray_x[size_t(m)] = mx;
      out.ray_y[size_t(m)] = my;
      out.rho[size_t(m)] = 1.0f / z;
      out.u[size_t(m)] = float(i);
      out.v[size_t(m)] = float(j);
      out.value[size_t(m)] = img[q];
      for (size_t e = 0; e < 6; ++e) {
        out.jacobian[6 * size_t(m) + e] = J[e];
        for (size_t f = e; f < 6; ++f) H[e * 6 + f] += double(J[e]) * double(J[f]);
      }
      depth_sum += z;
      ++m;
    }
  }
  for (size_t e = 0; e < 6; ++e) {
    for (size_t f = 0; f < e; ++f) H[e * 6 + f] = H[f * 6 + e];
  }
  out.points = m;
  out.hessian = H;
  out.mean_depth_m = m > 0 ? depth_sum / m : 0.0;
}

/// Gauss-Newton iterations at one level, updating T_cur_ref. Returns false when fewer than
/// `min_points` points were usable or a step was not finite; T_cur_ref is then not to be used.
bool iterate(const AlignLevel& cur,
             const AlignLevel& ref,
             int max_iterations,
             int min_points,
             bool rotation_only,
             Eigen::Isometry3d& T_cur_ref,
             AlignEstimate& est) {
  if (ref.points < min_points || cur.width != ref.width || cur.height != ref.height ||
      cur.width < 2 || cur.height < 2) {
    return false;
  }
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  const Mat6 H_all =
      Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(ref.hessian.data());
  const Intrinsics& k = ref.intrinsics;
  const float fx = float(k.fx), fy = float(k.fy);
  const int w = cur.width, h = cur.height;
  const float u_max = float(w - 1), v_max = float(h - 1);
  const float* img = cur.grey.data();
  // A level has converged when a step moves the image by less than kConvergedPx of its pixels
  // (rotation: f * angle; translation: f * |v| / mean depth).
  const double focal = 0.5 * (k.fx + k.fy);
  const double inv_depth = 1.0 / std::max(ref.mean_depth_m, 1e-3);
  // The truncated quadratic cost sum min(r^2, trim^2) (a point out of view costs trim^2) of the
  // last accepted pose: a step that raises it is undone and retried with 10x the damping, so the
  // estimate does not run away where the linearisation is poor (few points, a large motion).
  double previous_cost = std::numeric_limits<double>::infinity();
  Eigen::Isometry3d previous = T_cur_ref;
  const double trim_cost = double(kTrimResidual) * double(kTrimResidual);
  double lambda = kDamping;
  Mat6 H_previous = H_all;
  Vec6 g_previous = Vec6::Zero();
  for (int it = 0; it < max_iterations; ++it) {
    const Eigen::Matrix3f R = T_cur_ref.linear().cast<float>();
    const Eigen::Vector3f t = T_cur_ref.translation().cast<float>();
    Mat6 H = H_all;
    Vec6 g = Vec6::Zero();
    int used = 0;
    double cost = 0.0;
    for (int p = 0; p < ref.points; ++p) {
      // Homogeneous: T P ~ R ray + t rho, whose projection is that of T P (rho > 0). The pixel
      // is then its own plus the change of the projection, so the identity warp is exact.
      const float mx = ref.ray_x[size_t(p)], my = ref.ray_y[size_t(p)], rho = ref.rho[size_t(p)];
      const float px = R(0, 0) * mx + R(0, 1) * my + R(0, 2) + t.x() * rho;
      const float py = R(1, 0) * mx + R(1, 1) * my + R(1, 2) + t.y() * rho;
      const float pz = R(2, 0) * mx + R(2, 1) * my + R(2, 2) + t.z() * rho;
      const float* J = ref.jacobian.data() + 6 * size_t(p);
      float r = 0.0f;
      bool inside = pz > 1e-3f * rho;  // in front of the camera by more than 1 mm
      if (inside) {
        const float inv_z = 1.0f / pz;
        const float u = ref.u[size_t(p)] + fx * (px * inv_z - mx);
        const float v = ref.v[size_t(p)] + fy * (py * inv_z - my);
        inside = u >= 0.0f && v >= 0.0f && u < u_max && v < v_max;
        if (inside) {
          const int u0 = int(u), v0 = int(v);
          const float au = u - float(u0), av = v - float(v0);
          const float* row = img + size_t(v0) * size_t(w) + size_t(u0);
          const float top = row[0] + au * (row[1] - row[0]);
          const float bottom = row[w] + au * (row[w + 1] - row[w]);
          r = top + av * (bottom - top) - ref.value[size_t(p)];
          inside = std::abs(r) <= kTrimResidual;
        }
      }
      if (inside) {
        for (int e = 0; e < 6; ++e) g[e] += double(J[e]) * double(r);
        cost += double(r) * double(r);
        ++used;
      } else {
        cost += trim_cost;
        for (int e = 0; e < 6; ++e) {
          for (int f = e; f < 6; ++f) H(e, f) -= double(J[e]) * double(J[f]);
        }
      }
    }
    ++est.iterations;
    if (cost > previous_cost) {
      // Levenberg-Marquardt: undo the step and retry a shorter one from the previous pose.
      T_cur_ref = previous;
      lambda *= 10.0;
      H = H_previous;
      g = g_previous;
    } else {
      est.points = used;
      if (used < min_points) return false;  // too little of the reference is seen
      previous_cost = cost;
      previous = T_cur_ref;
      H_previous = H;
      g_previous = g;
      lambda = std::max(kDamping, lambda / 3.0);
    }
    Mat6 A = H;
    A.triangularView<Eigen::StrictlyLower>() = A.transpose().triangularView<Eigen::StrictlyLower>();
    A.diagonal().array() += lambda * A.diagonal().mean() + 1e-12;
    Vec6 delta = Vec6::Zero();
    if (rotation_only) {
      delta.tail<3>() = A.bottomRightCorner<3, 3>().ldlt().solve(g.tail<3>());
    } else {
      delta = A.ldlt().solve(g);
    }
    if (!delta.allFinite()) return false;
    const Eigen::Vector3d v = delta.head<3>(), omega = delta.tail<3>();
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    const double angle = omega.norm();
    if (angle > 0.0) step.linear() = Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
    step.translation() = v;
    T_cur_ref = T_cur_ref * step.inverse();
    if (focal * (angle + v.norm() * inv_depth) < kConvergedPx) break;
  }
  return true;
}

}  // namespace

void build_align_levels(const LowResLevel& level, bool half, std::vector<AlignLevel>& levels) {
  const float mean = float(level.grey_mean);
  const float inv_std = float(1.0 / std::max(1.0, level.grey_std));
  reduce(level.grey.data(),
         level.depth_m.data(),
         level.width,
         level.height,
         level.intrinsics,
         half ? 2 : 1,
         mean,
         inv_std,
         levels[0]);
  select_points(levels[0]);
  for (size_t l = 1; l < levels.size(); ++l) {
    const AlignLevel& finer = levels[l - 1];
    // The finer level's grey is normalised already (mean 0, std 1).
    reduce(finer.grey.data(),
           finer.depth_m.data(),
           finer.width,
           finer.height,
           finer.intrinsics,
           2,
           0.0f,
           1.0f,
           levels[l]);
    select_points(levels[l]);
  }
}

AlignEstimate coarse_align(std::span<const AlignLevel> cur,
                           std::span<const AlignLevel> ref,
                           const Eigen::Isometry3d& T_ref_cur_start,
                           int iterations_per_level,
                           int min_points) {
  AlignEstimate est;
  est.T_ref_cur = T_ref_cur_start;
  if (cur.empty() || cur.size() != ref.size()) return est;
  Eigen::Isometry3d T_cur_ref = T_ref_cur_start.inverse();
  // Coarse to fine: a coarser level sees a motion as fewer pixels, inside the basin of the linear
  // steps; it only needs a quarter of the points per halving, and is skipped when it lacks them.
  for (size_t l = cur.size(); l-- > 1;) {
    Eigen::Isometry3d T = T_cur_ref;
    const int needed = std::max(10, min_points >> (2 * l));
    if (iterate(cur[l], ref[l], iterations_per_level, needed, true, T, est)) {
      T_cur_ref = T;
    }
  }
  if (!iterate(cur[0], ref[0], iterations_per_level, min_points, false, T_cur_ref, est)) {
    return est;
  }
  est.T_ref_cur = T_cur_ref.inverse();
  est.ok = true;
  return est;
}

}  // namespace slamadapt::runtime::detail
