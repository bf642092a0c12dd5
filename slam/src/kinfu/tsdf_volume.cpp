#include "tsdf_volume.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace slamadapt::slam::detail {
namespace {

constexpr float kTsdfScale = 32767.0f;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// Narrows [lo, hi] to the z for which c0 + z * c1 >= 0.
void clip_linear(float c0, float c1, float& lo, float& hi) {
  if (std::abs(c1) < 1e-12f) {
    if (c0 < 0.0f) hi = lo - 1.0f;  // empty
    return;
  }
  const float z = -c0 / c1;
  if (c1 > 0.0f) {
    lo = std::max(lo, z);
  } else {
    hi = std::min(hi, z);
  }
}

/// Normalised distance (clamped to -1..1) to the stored int16, rounded to nearest.
std::int16_t to_tsdf(float f) {
  const float x = std::clamp(f, -1.0f, 1.0f) * kTsdfScale;
  return std::int16_t(x >= 0.0f ? x + 0.5f : x - 0.5f);
}

}  // namespace

void ModelView::resize(int w, int h) {
  width = w;
  height = h;
  const auto n = std::size_t(w) * std::size_t(h);
  point_vol.resize(n);
  normal_vol.resize(n);
  intensity.resize(n);
  depth_m.resize(n);
}

void TsdfVolume::reset(int resolution, float size_m) {
  n_ = resolution;
  size_m_ = size_m;
  voxel_m_ = size_m / float(resolution);
  const auto count = std::size_t(n_) * std::size_t(n_) * std::size_t(n_);
  voxels_.assign(count, Voxel{});
}

bool TsdfVolume::sample(const Eigen::Vector3f& p_vol, float& tsdf, float& intensity,
                        Eigen::Vector3f* gradient) const {
  const float inv = 1.0f / voxel_m_;
  const float gx = p_vol.x() * inv - 0.5f;
  const float gy = p_vol.y() * inv - 0.5f;
  const float gz = p_vol.z() * inv - 0.5f;
  const int x0 = int(std::floor(gx));
  const int y0 = int(std::floor(gy));
  const int z0 = int(std::floor(gz));
  if (x0 < 0 || y0 < 0 || z0 < 0 || x0 + 1 >= n_ || y0 + 1 >= n_ || z0 + 1 >= n_) return false;
  const float fx = gx - float(x0);
  const float fy = gy - float(y0);
  const float fz = gz - float(z0);
  float f[2][2][2];
  float c[2][2][2];
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      const Voxel* v = &voxels_[index(x0 + i, y0 + j, z0)];
      for (int k = 0; k < 2; ++k) {
        if (v[k].weight == 0) return false;
        f[i][j][k] = float(v[k].tsdf) / kTsdfScale;
        c[i][j][k] = float(v[k].intensity);
      }
    }
  }
  const auto lerp = [](float a, float b, float t) { return a + (b - a) * t; };
  // Interpolate along z, then y, then x; keep the partial results for the gradient.
  float fyz[2][2], cyz[2][2];
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      fyz[i][j] = lerp(f[i][j][0], f[i][j][1], fz);
      cyz[i][j] = lerp(c[i][j][0], c[i][j][1], fz);
    }
  }
  const float fx0 = lerp(fyz[0][0], fyz[0][1], fy);
  const float fx1 = lerp(fyz[1][0], fyz[1][1], fy);
  tsdf = lerp(fx0, fx1, fx);
  intensity = lerp(lerp(cyz[0][0], cyz[0][1], fy), lerp(cyz[1][0], cyz[1][1], fy), fx);
  if (gradient != nullptr) {
    const float dfx = fx1 - fx0;
    const float dfy = lerp(fyz[0][1] - fyz[0][0], fyz[1][1] - fyz[1][0], fx);
    float dz[2][2];
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) dz[i][j] = f[i][j][1] - f[i][j][0];
    }
    const float dfz = lerp(lerp(dz[0][0], dz[0][1], fy), lerp(dz[1][0], dz[1][1], fy), fx);
    *gradient = Eigen::Vector3f(dfx, dfy, dfz);
  }
  return true;
}

void TsdfVolume::integrate(const slamadapt::DepthImage& depth_m, const std::vector<float>& intensity,
                           const Camera& cam, const Eigen::Isometry3f& T_vol_cam, float mu,
                           float depth_cutoff_m, int max_weight) {
  const Eigen::Isometry3f T_cam_vol = T_vol_cam.inverse();
  const Eigen::Matrix3f R = T_cam_vol.linear();
  const Eigen::Vector3f t = T_cam_vol.translation();
  const Eigen::Vector3f b = R.col(2) * voxel_m_;  // camera-frame step of one voxel along z
  const float near_m = 0.1f;
  // Voxels more than mu behind the farthest depth sample cannot be updated: the frustum ends there.
  float max_depth_m = 0.0f;
  for (const float d : depth_m.pixels) {
    if (d > max_depth_m && d <= depth_cutoff_m) max_depth_m = d;
  }
  const float far_m = max_depth_m + mu;
  const int w = cam.width;
  const int h = cam.height;
  const float* depth = depth_m.data();
  const float* grey = intensity.data();
  const int n = n_;
  const float vs = voxel_m_;
  const float inv_mu = 1.0f / mu;
  const auto wmax = float(max_weight);

  tbb::parallel_for(tbb::blocked_range<int>(0, n), [&](const tbb::blocked_range<int>& xs) {
    for (int x = xs.begin(); x != xs.end(); ++x) {
      for (int y = 0; y < n; ++y) {
        const Eigen::Vector3f a =
            R * Eigen::Vector3f((float(x) + 0.5f) * vs, (float(y) + 0.5f) * vs, 0.5f * vs) + t;
        // The voxels of this column that project into the image in front of the camera form one
        // interval of z: each image-border condition is linear in z once multiplied by depth > 0.
        float lo = 0.0f;
        float hi = float(n - 1);
        clip_linear(a.z() - near_m, b.z(), lo, hi);
        clip_linear(far_m - a.z(), -b.z(), lo, hi);
        clip_linear(cam.fx * a.x() + (cam.cx + 0.5f) * a.z(), cam.fx * b.x() + (cam.cx + 0.5f) * b.z(),
                    lo, hi);
        clip_linear(-(cam.fx * a.x() + (cam.cx - float(w) + 0.5f) * a.z()),
                    -(cam.fx * b.x() + (cam.cx - float(w) + 0.5f) * b.z()), lo, hi);
        clip_linear(cam.fy * a.y() + (cam.cy + 0.5f) * a.z(), cam.fy * b.y() + (cam.cy + 0.5f) * b.z(),
                    lo, hi);
        clip_linear(-(cam.fy * a.y() + (cam.cy - float(h) + 0.5f) * a.z()),
                    -(cam.fy * b.y() + (cam.cy - float(h) + 0.5f) * b.z()), lo, hi);
        if (hi < lo) continue;
        const int z0 = std::max(0, int(std::floor(lo)) - 1);
        const int z1 = std::min(n - 1, int(std::ceil(hi)) + 1);
        Voxel* column = &voxels_[index(x, y, 0)];
        for (int z = z0; z <= z1; ++z) {
          const Eigen::Vector3f pc = a + float(z) * b;
          if (pc.z() < near_m) continue;
          const float inv_z = 1.0f / pc.z();
          // Nearest pixel: +0.5 then truncation, after the bounds test (no libm lround here).
          const float fu = cam.fx * pc.x() * inv_z + cam.cx + 0.5f;
          const float fv = cam.fy * pc.y() * inv_z + cam.cy + 0.5f;
          if (!(fu >= 0.0f && fv >= 0.0f && fu < float(w) && fv < float(h))) continue;
          const int u = int(fu);
          const int v = int(fv);
          const std::size_t pix = std::size_t(v) * std::size_t(w) + std::size_t(u);
          const float d = depth[pix];
          if (!(d > 0.0f) || d > depth_cutoff_m) continue;
          const float sdf = d - pc.z();
          if (sdf < -mu) continue;
          const float f_new = std::min(1.0f, sdf * inv_mu);
          Voxel& vox = column[z];
          const float w_old = float(vox.weight);
          const float f_old = float(vox.tsdf) / kTsdfScale;
          const float f = (f_old * w_old + f_new) / (w_old + 1.0f);
          vox.tsdf = to_tsdf(f);
          if (sdf < mu && std::isfinite(grey[pix])) {
            const float c = (float(vox.intensity) * w_old + grey[pix]) / (w_old + 1.0f);
            vox.intensity = std::uint8_t(std::clamp(c, 0.0f, 255.0f) + 0.5f);
          }
          vox.weight = std::uint8_t(std::min(w_old + 1.0f, wmax));
        }
      }
    }
  });
}

void TsdfVolume::raycast(const Camera& cam, const Eigen::Isometry3f& T_vol_cam, float mu,
                         float near_m, float far_m, ModelView& out,
                         const slamadapt::DepthImage* depth_hint) const {
  out.resize(cam.width, cam.height);
  const Eigen::Matrix3f R = T_vol_cam.linear();
  const Eigen::Vector3f o = T_vol_cam.translation();
  const float vs = voxel_m_;
  const float inv_vs = 1.0f / vs;
  const float box_lo = 0.5f * vs;
  const float box_hi = (float(n_) - 0.5f) * vs - 1e-4f;
  const int n = n_;

  tbb::parallel_for(tbb::blocked_range<int>(0, cam.height), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      for (int u = 0; u < cam.width; ++u) {
        const std::size_t pix = std::size_t(v) * std::size_t(cam.width) + std::size_t(u);
        out.point_vol[pix].x() = kNaN;
        out.intensity[pix] = kNaN;
        out.depth_m[pix] = 0.0f;
        const Eigen::Vector3f ray_cam =
            Eigen::Vector3f((float(u) - cam.cx) / cam.fx, (float(v) - cam.cy) / cam.fy, 1.0f)
                .normalized();
        const Eigen::Vector3f dir = R * ray_cam;
        // Slab intersection with the box in which trilinear sampling is defined.
        float t0 = near_m;
        float t1 = far_m;
        for (int a = 0; a < 3; ++a) {
          if (std::abs(dir[a]) < 1e-9f) {
            if (o[a] < box_lo || o[a] > box_hi) t1 = -1.0f;
            continue;
          }
          float ta = (box_lo - o[a]) / dir[a];
          float tb = (box_hi - o[a]) / dir[a];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
        }
        if (depth_hint != nullptr) {
          const float d = depth_hint->pixels[pix];
          if (!(d > 0.0f)) continue;  // no live depth at this pixel: not predicted
          t0 = std::max(t0, (0.8f * d - 2.0f * mu) / ray_cam.z());
        }
        if (t1 <= t0) continue;
        float t = t0;
        float prev_t = 0.0f;
        float prev_f = 0.0f;
        bool have_prev = false;
        bool hit = false;
        while (t < t1) {
          const Eigen::Vector3f p = o + t * dir;
          const int ix = std::min(n - 1, int(p.x() * inv_vs));
          const int iy = std::min(n - 1, int(p.y() * inv_vs));
          const int iz = std::min(n - 1, int(p.z() * inv_vs));
          const Voxel& vox = voxels_[index(ix, iy, iz)];
          if (vox.weight == 0) {
            have_prev = false;
            t += 0.8f * mu;
            continue;
          }
          const float f = float(vox.tsdf) / kTsdfScale;
          if (have_prev && prev_f > 0.0f && f <= 0.0f) {
            hit = true;
            break;
          }
          if (have_prev && prev_f < 0.0f && f > 0.0f) break;  // left a surface from behind
          have_prev = true;
          prev_f = f;
          prev_t = t;
          t += f > 0.0f ? std::max(vs, 0.8f * f * mu) : vs;
        }
        if (!hit) continue;
        float f0 = 0.0f, f1 = 0.0f, c = 0.0f;
        if (!sample(o + prev_t * dir, f0, c, nullptr)) f0 = prev_f;
        if (!sample(o + t * dir, f1, c, nullptr)) f1 = 0.0f;
        float t_hit = t;
        if (f0 - f1 > 1e-6f) t_hit = prev_t + (t - prev_t) * f0 / (f0 - f1);
        const Eigen::Vector3f p_hit = o + t_hit * dir;
        float f_hit = 0.0f;
        float grey = 0.0f;
        Eigen::Vector3f gradient;
        if (!sample(p_hit, f_hit, grey, &gradient)) continue;
        const float norm = gradient.norm();
        if (!(norm > 1e-6f)) continue;
        out.point_vol[pix] = p_hit;
        out.normal_vol[pix] = gradient / norm;
        out.intensity[pix] = grey;
        out.depth_m[pix] = t_hit * ray_cam.z();
      }
    }
  });
}

void TsdfVolume::resample(int resolution, float size_m, float mu_old, float mu_new) {
  TsdfVolume next;
  next.reset(resolution, size_m);
  const float shift = 0.5f * (size_m_ - size_m);  // new frame origin in the old frame
  const float scale = mu_old / mu_new;
  tbb::parallel_for(tbb::blocked_range<int>(0, resolution), [&](const tbb::blocked_range<int>& xs) {
    for (int x = xs.begin(); x != xs.end(); ++x) {
      for (int y = 0; y < resolution; ++y) {
        for (int z = 0; z < resolution; ++z) {
          const Eigen::Vector3f p_old =
              Eigen::Vector3f((float(x) + 0.5f), (float(y) + 0.5f), (float(z) + 0.5f)) *
                  next.voxel_m_ +
              Eigen::Vector3f::Constant(shift);
          const int ix = int(std::floor(p_old.x() / voxel_m_));
          const int iy = int(std::floor(p_old.y() / voxel_m_));
          const int iz = int(std::floor(p_old.z() / voxel_m_));
          if (ix < 0 || iy < 0 || iz < 0 || ix >= n_ || iy >= n_ || iz >= n_) continue;
          const Voxel& nearest = voxels_[index(ix, iy, iz)];
          if (nearest.weight == 0) continue;
          float f = float(nearest.tsdf) / kTsdfScale;
          float c = float(nearest.intensity);
          float fi = 0.0f, ci = 0.0f;
          if (sample(p_old, fi, ci, nullptr)) {
            f = fi;
            c = ci;
          }
          Voxel& out = next.voxels_[next.index(x, y, z)];
          out.tsdf = std::int16_t(std::lround(std::clamp(f * scale, -1.0f, 1.0f) * kTsdfScale));
          out.intensity = std::uint8_t(std::lround(std::clamp(c, 0.0f, 255.0f)));
          out.weight = nearest.weight;
        }
      }
    }
  });
  *this = std::move(next);
}

void TsdfVolume::shift(const Eigen::Vector3i& by) {
  const int n = n_;
  if (by.cwiseAbs().maxCoeff() >= n) {
    std::fill(voxels_.begin(), voxels_.end(), Voxel{});
    return;
  }
  // Row (x, y) is the z-run at index(x, y, 0). Destination row (x, y) reads source row
  // (x + bx, y + by); walking rows in the direction of the source keeps every source row unread
  // until it is copied, so one pass in place is enough (memmove handles the row-on-itself case).
  const int row_step = by.x() * n + by.y();
  const int rows = n * n;
  const int dz = by.z();
  const std::size_t run = std::size_t(n - std::abs(dz));
  for (int k = 0; k < rows; ++k) {
    const int r = row_step >= 0 ? k : rows - 1 - k;
    const int x = r / n;
    const int y = r % n;
    Voxel* dst = &voxels_[index(x, y, 0)];
    const int sx = x + by.x();
    const int sy = y + by.y();
    if (sx < 0 || sy < 0 || sx >= n || sy >= n) {
      std::fill(dst, dst + n, Voxel{});
      continue;
    }
    const Voxel* src = &voxels_[index(sx, sy, 0)];
    if (dz >= 0) {
      std::memmove(dst, src + dz, run * sizeof(Voxel));
      std::fill(dst + run, dst + n, Voxel{});
    } else {
      std::memmove(dst - dz, src, run * sizeof(Voxel));
      std::fill(dst, dst - dz, Voxel{});
    }
  }
}

void TsdfVolume::extract_surface(std::vector<Eigen::Vector3f>& points,
                                 std::vector<std::uint8_t>& grey,
                                 std::vector<Eigen::Vector3f>& normals) const {
  points.clear();
  grey.clear();
  normals.clear();
  const float vs = voxel_m_;
  for (int x = 0; x + 1 < n_; ++x) {
    for (int y = 0; y + 1 < n_; ++y) {
      for (int z = 0; z + 1 < n_; ++z) {
        const Voxel& v0 = voxels_[index(x, y, z)];
        if (v0.weight == 0) continue;
        const float f0 = float(v0.tsdf) / kTsdfScale;
        const Voxel* next[3] = {&voxels_[index(x + 1, y, z)], &voxels_[index(x, y + 1, z)],
                                &voxels_[index(x, y, z + 1)]};
        for (int a = 0; a < 3; ++a) {
          if (next[a]->weight == 0) continue;
          const float f1 = float(next[a]->tsdf) / kTsdfScale;
          if ((f0 > 0.0f) == (f1 > 0.0f) || std::abs(f0) >= 1.0f || std::abs(f1) >= 1.0f) {
            continue;
          }
          const float s = f0 / (f0 - f1);
          Eigen::Vector3f p((float(x) + 0.5f) * vs, (float(y) + 0.5f) * vs, (float(z) + 0.5f) * vs);
          p[a] += s * vs;
          float f = 0.0f, c = 0.0f;
          Eigen::Vector3f gradient = Eigen::Vector3f::Zero();
          if (!sample(p, f, c, &gradient) || gradient.norm() < 1e-6f) {
            c = float(v0.intensity);
            gradient = Eigen::Vector3f::UnitZ();
          }
          points.push_back(p);
          grey.push_back(std::uint8_t(std::lround(std::clamp(c, 0.0f, 255.0f))));
          normals.push_back(gradient.normalized());
        }
      }
    }
  }
}

std::int64_t TsdfVolume::observed_voxels() const {
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, voxels_.size()), std::int64_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::int64_t count) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) count += voxels_[i].weight > 0 ? 1 : 0;
        return count;
      },
      [](std::int64_t a, std::int64_t b) { return a + b; });
}

}  // namespace slamadapt::slam::detail
