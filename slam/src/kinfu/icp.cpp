#include "icp.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstddef>

namespace slamadapt::slam::detail {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

constexpr float kNormalCosThreshold = 0.8f;  // ~37 degrees between live and model normals
// Coarse ICP levels with fewer valid live pixels are skipped.
constexpr int kMinCoarseValid = 300;

/// Normal equations of one Gauss-Newton step, summed over pixels.
struct Accumulator {
  Matrix6d A_icp = Matrix6d::Zero();
  Vector6d b_icp = Vector6d::Zero();
  Matrix6d A_rgb = Matrix6d::Zero();
  Vector6d b_rgb = Vector6d::Zero();
  double icp_sq = 0.0;
  int icp_count = 0;
  int rgb_count = 0;
  int valid = 0;
  int projected = 0;  ///< live pixels that land on a model pixel with a surface

  void join(const Accumulator& o) {
    A_icp += o.A_icp;
    b_icp += o.b_icp;
    A_rgb += o.A_rgb;
    b_rgb += o.b_rgb;
    icp_sq += o.icp_sq;
    icp_count += o.icp_count;
    rgb_count += o.rgb_count;
    valid += o.valid;
    projected += o.projected;
  }
};

/// exp of a twist (v, w) as a rigid transform (rotation by angle-axis, translation v).
Eigen::Isometry3f twist_to_transform(const Vector6d& xi) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  const Eigen::Vector3d w = xi.tail<3>();
  const double angle = w.norm();
  if (angle > 1e-12) {
    T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix().cast<float>();
  }
  T.translation() = xi.head<3>().cast<float>();
  return T;
}

/// Inlier statistics of a finest-level linearisation into `out`.
void record_finest(const Accumulator& acc, TrackOutcome& out) {
  out.inlier_ratio = acc.valid > 0 ? double(acc.icp_count) / double(acc.valid) : 0.0;
  out.rms_m = acc.icp_count > 0 ? std::sqrt(acc.icp_sq / acc.icp_count) : 0.0;
  out.coverage = acc.valid > 0 ? double(acc.projected) / double(acc.valid) : 0.0;
  out.inliers = acc.icp_count;
  out.measured = true;
}

/// One Gauss-Newton linearisation of one pyramid level (`lv` against `md`, the model raycast at
/// T_vol_model) around `T` (live camera in the volume frame).
Accumulator linearise(const LiveLevel& lv, const ModelLevel& md,
                      const Eigen::Isometry3f& T_vol_model, const KinfuConfig& config,
                      const Eigen::Isometry3f& T, bool with_rgb) {
  const Eigen::Isometry3f T_model_vol = T_vol_model.inverse();
  const Eigen::Matrix3f Rm_t = T_model_vol.linear();
  const Camera& mc = md.cam;
  const int w = lv.cam.width;
  const int h = lv.cam.height;
  const float dist2 = float(config.icp_distance_threshold_m * config.icp_distance_threshold_m);
  const float huber = 10.0f / 255.0f;
  return tbb::parallel_reduce(
      tbb::blocked_range<int>(0, h), Accumulator{},
      [&](const tbb::blocked_range<int>& rows, Accumulator acc) {
        for (int y = rows.begin(); y != rows.end(); ++y) {
          for (int x = 0; x < w; ++x) {
            const auto i = std::size_t(y) * std::size_t(w) + std::size_t(x);
            const Eigen::Vector3f& p = lv.vertex[i];
            const Eigen::Vector3f& n = lv.normal[i];
            if (std::isnan(p.x()) || std::isnan(n.x())) continue;
            ++acc.valid;
            const Eigen::Vector3f wp = T * p;
            const Eigen::Vector3f q = T_model_vol * wp;
            if (q.z() <= 0.0f) continue;
            const float uf = mc.fx * q.x() / q.z() + mc.cx;
            const float vf = mc.fy * q.y() / q.z() + mc.cy;
            const int u = int(std::lround(uf));
            const int v = int(std::lround(vf));
            if (u < 0 || v < 0 || u >= mc.width || v >= mc.height) continue;
            const auto j = std::size_t(v) * std::size_t(mc.width) + std::size_t(u);
            const Eigen::Vector3f& m = md.point_vol[j];
            if (std::isnan(m.x())) continue;
            ++acc.projected;
            if ((wp - m).squaredNorm() > dist2) continue;
            const Eigen::Vector3f& nm = md.normal_vol[j];
            if ((T.linear() * n).dot(nm) < kNormalCosThreshold) continue;
            const float r = nm.dot(wp - m);
            Vector6d J;
            J.head<3>() = nm.cast<double>();
            J.tail<3>() = wp.cross(nm).cast<double>();
            acc.A_icp.selfadjointView<Eigen::Upper>().rankUpdate(J);
            acc.b_icp += J * double(r);
            acc.icp_sq += double(r) * double(r);
            ++acc.icp_count;
            if (!with_rgb) continue;
            // Photometric residual against the model's fused intensity (bilinear).
            const int u0 = int(std::floor(uf));
            const int v0 = int(std::floor(vf));
            if (u0 < 0 || v0 < 0 || u0 + 1 >= mc.width || v0 + 1 >= mc.height) continue;
            const float a = uf - float(u0);
            const float b = vf - float(v0);
            const auto k00 = std::size_t(v0) * std::size_t(mc.width) + std::size_t(u0);
            const std::size_t ks[4] = {k00, k00 + 1, k00 + std::size_t(mc.width),
                                       k00 + std::size_t(mc.width) + 1};
            const float wk[4] = {(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b};
            float im = 0.0f, gx = 0.0f, gy = 0.0f;
            bool ok = true;
            for (int c = 0; c < 4; ++c) {
              const float gxc = md.grad_x[ks[c]];
              if (std::isnan(gxc)) {
                ok = false;
                break;
              }
              im += wk[c] * md.intensity[ks[c]];
              gx += wk[c] * gxc;
              gy += wk[c] * md.grad_y[ks[c]];
            }
            if (!ok) continue;
            const float rr = (im - lv.intensity[i]) / 255.0f;
            const float iz = 1.0f / q.z();
            Eigen::Matrix<float, 1, 3> dI_dq;
            dI_dq << gx * mc.fx * iz, gy * mc.fy * iz,
                -(gx * mc.fx * q.x() + gy * mc.fy * q.y()) * iz * iz;
            dI_dq /= 255.0f;
            const Eigen::Matrix<float, 1, 3> g = dI_dq * Rm_t;  // d r / d wp
            Vector6d Jr;
            Jr.head<3>() = g.transpose().cast<double>();
            Jr.tail<3>() = wp.cross(g.transpose()).cast<double>();
            const float ar = std::abs(rr);
            const double wgt = ar <= huber ? 1.0 : double(huber / ar);
            acc.A_rgb.selfadjointView<Eigen::Upper>().rankUpdate(Jr, wgt);
            acc.b_rgb += Jr * (wgt * double(rr));
            ++acc.rgb_count;
          }
        }
        return acc;
      },
      [](Accumulator a, const Accumulator& b) {
        a.join(b);
        return a;
      });
}

}  // namespace

TrackOutcome track_frame_to_model(const std::array<LiveLevel, kLevels>& live,
                                  const std::array<ModelLevel, kLevels>& model,
                                  const Eigen::Isometry3f& T_vol_model, const KinfuConfig& config,
                                  const Eigen::Isometry3f& T_init) {
  TrackOutcome out;
  Eigen::Isometry3f T = T_init;
  const bool with_rgb = config.photometric;
  const double w_icp = config.icp_rgb_weight;
  for (int l = kLevels - 1; l >= 0; --l) {
    for (int it = 0; it < config.icp_iterations(l); ++it) {
      const Accumulator acc = linearise(live[std::size_t(l)], model[std::size_t(l)], T_vol_model,
                                         config, T, with_rgb);
      if (l == 0) record_finest(acc, out);
      // A coarse level with few valid live pixels (e.g. surfaces at grazing angles lose their
      // normals when binned) cannot constrain the pose and may pull it away: go finer instead.
      if (l > 0 && acc.valid < kMinCoarseValid) break;
      if (acc.icp_count < 6) {
        out.solved = false;
        break;
      }
      Matrix6d A = acc.A_icp.selfadjointView<Eigen::Upper>();
      Vector6d b = acc.b_icp;
      if (with_rgb && acc.rgb_count > 6) {
        A = w_icp * A + Matrix6d(acc.A_rgb.selfadjointView<Eigen::Upper>());
        b = w_icp * b + acc.b_rgb;
      }
      const Eigen::LDLT<Matrix6d> ldlt(A);
      if (ldlt.info() != Eigen::Success) {
        out.solved = false;
        break;
      }
      const Vector6d xi = -ldlt.solve(b);
      if (!xi.allFinite()) {
        out.solved = false;
        break;
      }
      T = twist_to_transform(xi) * T;
      if (xi.norm() < config.icp_threshold) break;
    }
    if (!out.solved) break;
  }
  // Inlier statistics at the final pose when level 0 ran no iteration.
  if (config.icp_iterations_l0 == 0 && out.solved) {
    record_finest(linearise(live[0], model[0], T_vol_model, config, T, false), out);
  }
  out.T_vol_cam = T;
  return out;
}

}  // namespace slamadapt::slam::detail
