#include "preprocess.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>

namespace slamadapt::slam::detail {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kBlockTolerance_m = 0.05f;

template <typename F>
void for_rows(int height, F&& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) body(y);
  });
}

bool is_valid(float d) { return d > 0.0f && std::isfinite(d); }

}  // namespace

Camera half(const Camera& cam) {
  return {cam.fx * 0.5f,   cam.fy * 0.5f,  (cam.cx + 0.5f) * 0.5f - 0.5f,
          (cam.cy + 0.5f) * 0.5f - 0.5f, cam.width / 2, cam.height / 2};
}

int downsample_frame(const slamadapt::DepthImage& depth_m, const slamadapt::IntensityImage& grey,
                     int ratio, float cutoff_m, slamadapt::DepthImage& depth_out,
                     std::vector<float>& grey_out) {
  const int w = depth_m.width / ratio;
  const int h = depth_m.height / ratio;
  depth_out.resize(w, h);
  grey_out.resize(std::size_t(w) * std::size_t(h));
  std::atomic<int> valid_total{0};
  for_rows(h, [&](int y) {
    int valid_row = 0;
    for (int x = 0; x < w; ++x) {
      float first = 0.0f, sum = 0.0f;
      int count = 0;
      int grey_sum = 0;
      for (int dy = 0; dy < ratio; ++dy) {
        const float* drow = depth_m.row(y * ratio + dy) + x * ratio;
        const std::uint8_t* grow = grey.row(y * ratio + dy) + x * ratio;
        for (int dx = 0; dx < ratio; ++dx) {
          grey_sum += grow[dx];
          const float d = drow[dx];
          if (!is_valid(d) || d > cutoff_m) continue;
          if (count == 0) first = d;
          if (std::abs(d - first) > kBlockTolerance_m) continue;
          sum += d;
          ++count;
        }
      }
      depth_out(x, y) = count > 0 ? sum / float(count) : 0.0f;
      valid_row += count > 0 ? 1 : 0;
      grey_out[std::size_t(y) * std::size_t(w) + std::size_t(x)] =
          float(grey_sum) / float(ratio * ratio);
    }
    valid_total += valid_row;
  });
  return valid_total.load();
}

void bilateral_filter(const slamadapt::DepthImage& in, slamadapt::DepthImage& out) {
  constexpr int kRadius = 2;
  constexpr float kInvSigmaSpace2 = 1.0f / (2.0f * 2.0f * 2.0f);
  constexpr float kInvSigmaDepth2 = 1.0f / (2.0f * 0.04f * 0.04f);
  out.resize(in.width, in.height);
  const int w = in.width;
  const int h = in.height;
  for_rows(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      const float c = in(x, y);
      if (!(c > 0.0f)) {
        out(x, y) = 0.0f;
        continue;
      }
      float sum = 0.0f, wsum = 0.0f;
      for (int dy = -kRadius; dy <= kRadius; ++dy) {
        const int yy = y + dy;
        if (yy < 0 || yy >= h) continue;
        for (int dx = -kRadius; dx <= kRadius; ++dx) {
          const int xx = x + dx;
          if (xx < 0 || xx >= w) continue;
          const float d = in(xx, yy);
          if (!(d > 0.0f)) continue;
          const float diff = d - c;
          const float wgt = std::exp(-float(dx * dx + dy * dy) * kInvSigmaSpace2 -
                                     diff * diff * kInvSigmaDepth2);
          sum += wgt * d;
          wsum += wgt;
        }
      }
      out(x, y) = sum / wsum;
    }
  });
}

void pyr_down(const LiveLevel& fine, LiveLevel& coarse) {
  coarse.cam = half(fine.cam);
  const int w = coarse.cam.width;
  const int h = coarse.cam.height;
  coarse.depth_m.resize(w, h);
  coarse.intensity.resize(std::size_t(w) * std::size_t(h));
  const int fw = fine.cam.width;
  for_rows(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      float first = 0.0f, sum = 0.0f, grey = 0.0f;
      int count = 0;
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const int fx = 2 * x + dx;
          const int fy = 2 * y + dy;
          grey += fine.intensity[std::size_t(fy) * std::size_t(fw) + std::size_t(fx)];
          const float d = fine.depth_m(fx, fy);
          if (!(d > 0.0f)) continue;
          if (count == 0) first = d;
          if (std::abs(d - first) > kBlockTolerance_m) continue;
          sum += d;
          ++count;
        }
      }
      coarse.depth_m(x, y) = count > 0 ? sum / float(count) : 0.0f;
      coarse.intensity[std::size_t(y) * std::size_t(w) + std::size_t(x)] = grey * 0.25f;
    }
  });
}

void compute_vertex_normal(LiveLevel& level) {
  const Camera& cam = level.cam;
  const int w = cam.width;
  const int h = cam.height;
  const auto n = std::size_t(w) * std::size_t(h);
  level.vertex.resize(n);
  level.normal.resize(n);
  const float ifx = 1.0f / cam.fx;
  const float ify = 1.0f / cam.fy;
  for_rows(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      const float d = level.depth_m(x, y);
      auto& v = level.vertex[std::size_t(y) * std::size_t(w) + std::size_t(x)];
      if (d > 0.0f) {
        v = Eigen::Vector3f((float(x) - cam.cx) * d * ifx, (float(y) - cam.cy) * d * ify, d);
      } else {
        v = Eigen::Vector3f(kNaN, kNaN, kNaN);
      }
    }
  });
  for_rows(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      auto& normal = level.normal[std::size_t(y) * std::size_t(w) + std::size_t(x)];
      normal = Eigen::Vector3f(kNaN, kNaN, kNaN);
      if (x == 0 || y == 0 || x + 1 >= w || y + 1 >= h) continue;
      const auto& c = level.vertex[std::size_t(y) * std::size_t(w) + std::size_t(x)];
      const auto& l = level.vertex[std::size_t(y) * std::size_t(w) + std::size_t(x - 1)];
      const auto& r = level.vertex[std::size_t(y) * std::size_t(w) + std::size_t(x + 1)];
      const auto& u = level.vertex[std::size_t(y - 1) * std::size_t(w) + std::size_t(x)];
      const auto& d = level.vertex[std::size_t(y + 1) * std::size_t(w) + std::size_t(x)];
      if (std::isnan(c.x()) || std::isnan(l.x()) || std::isnan(r.x()) || std::isnan(u.x()) ||
          std::isnan(d.x())) {
        continue;
      }
      // Depth jumps make normals meaningless: skip when a neighbour is far off relative to depth.
      const float jump = 0.05f * c.z();
      if (std::abs(l.z() - r.z()) > 2.0f * jump || std::abs(u.z() - d.z()) > 2.0f * jump) continue;
      Eigen::Vector3f nrm = (r - l).cross(d - u);
      const float len = nrm.norm();
      if (!(len > 0.0f)) continue;
      nrm /= len;
      if (nrm.dot(c) > 0.0f) nrm = -nrm;  // towards the camera
      normal = nrm;
    }
  });
}

void model_from_view(const ModelView& view, const Camera& cam, ModelLevel& out) {
  out.cam = cam;
  out.point_vol = view.point_vol;
  out.normal_vol = view.normal_vol;
  out.intensity = view.intensity;
}

void model_pyr_down(const ModelLevel& fine, ModelLevel& coarse) {
  coarse.cam = half(fine.cam);
  const int w = coarse.cam.width;
  const int h = coarse.cam.height;
  const auto n = std::size_t(w) * std::size_t(h);
  coarse.point_vol.resize(n);
  coarse.normal_vol.resize(n);
  coarse.intensity.resize(n);
  const int fw = fine.cam.width;
  for_rows(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      Eigen::Vector3f p = Eigen::Vector3f::Zero();
      Eigen::Vector3f nrm = Eigen::Vector3f::Zero();
      float grey = 0.0f;
      int count = 0;
      Eigen::Vector3f first = Eigen::Vector3f::Zero();
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const auto i = std::size_t(2 * y + dy) * std::size_t(fw) + std::size_t(2 * x + dx);
          const auto& q = fine.point_vol[i];
          if (std::isnan(q.x())) continue;
          if (count == 0) first = q;
          if ((q - first).squaredNorm() > kBlockTolerance_m * kBlockTolerance_m) continue;
          p += q;
          nrm += fine.normal_vol[i];
          grey += fine.intensity[i];
          ++count;
        }
      }
      const auto o = std::size_t(y) * std::size_t(w) + std::size_t(x);
      if (count == 0 || nrm.norm() < 1e-6f) {
        coarse.point_vol[o] = Eigen::Vector3f(kNaN, kNaN, kNaN);
        coarse.intensity[o] = kNaN;
        continue;
      }
      coarse.point_vol[o] = p / float(count);
      coarse.normal_vol[o] = nrm.normalized();
      coarse.intensity[o] = grey / float(count);
    }
  });
}

void compute_gradients(ModelLevel& level) {
  const int w = level.cam.width;
  const int h = level.cam.height;
  const auto n = std::size_t(w) * std::size_t(h);
  level.grad_x.assign(n, kNaN);
  level.grad_y.assign(n, kNaN);
  for_rows(h, [&](int y) {
    if (y == 0 || y + 1 >= h) return;
    for (int x = 1; x + 1 < w; ++x) {
      const auto i = std::size_t(y) * std::size_t(w) + std::size_t(x);
      const float l = level.intensity[i - 1];
      const float r = level.intensity[i + 1];
      const float u = level.intensity[i - std::size_t(w)];
      const float d = level.intensity[i + std::size_t(w)];
      if (std::isnan(l) || std::isnan(r) || std::isnan(u) || std::isnan(d)) continue;
      level.grad_x[i] = 0.5f * (r - l);
      level.grad_y[i] = 0.5f * (d - u);
    }
  });
}

}  // namespace slamadapt::slam::detail
