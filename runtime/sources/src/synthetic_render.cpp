// Synthetic rendering: procedural textures, lighting and the Kinect-like noise model, over the
// exact ray casting of the scene (synthetic_scene.cpp).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "synthetic_detail.hpp"

namespace slamadapt::runtime {
namespace {

using detail::cast;
using detail::Hit;
using detail::Material;
using detail::Pattern;
using Vec3 = Eigen::Vector3d;

// ---- procedural texture: value noise on an integer lattice, fBm, patterns ----------------------

inline float lattice(int x, int y, int z, std::uint32_t salt) {
  std::uint32_t h = std::uint32_t(x) * 0x8da6b343u ^ std::uint32_t(y) * 0xd8163841u ^
                    std::uint32_t(z) * 0xcb1ab31fu ^ salt;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return float(h & 0xffffu) * (1.0f / 65535.0f);
}

inline float smooth(float t) { return t * t * (3.0f - 2.0f * t); }

float value_noise(float x, float y, float z, std::uint32_t salt) {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int ix = int(fx), iy = int(fy), iz = int(fz);
  const float tx = smooth(x - fx), ty = smooth(y - fy), tz = smooth(z - fz);
  float c[2][2];
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      const float a = lattice(ix, iy + dy, iz + dz, salt);
      const float b = lattice(ix + 1, iy + dy, iz + dz, salt);
      c[dz][dy] = a + (b - a) * tx;
    }
  }
  const float c0 = c[0][0] + (c[0][1] - c[0][0]) * ty;
  const float c1 = c[1][0] + (c[1][1] - c[1][0]) * ty;
  return c0 + (c1 - c0) * tz;
}

// Three octaves, in [0, 1].
float fbm(float x, float y, float z, std::uint32_t salt) {
  return (value_noise(x, y, z, salt) * 0.5714f + value_noise(2.03f * x, 2.03f * y, 2.03f * z, salt + 1) * 0.2857f +
          value_noise(4.01f * x, 4.01f * y, 4.01f * z, salt + 2) * 0.1429f);
}

Eigen::Vector3f albedo(const Material& m, const Vec3& p, std::uint32_t salt) {
  const float f = m.frequency;
  const float x = float(p.x()) * f, y = float(p.y()) * f, z = float(p.z()) * f;
  float mix = 0.0f;
  switch (m.pattern) {
    case Pattern::kNoise:
      mix = fbm(x, y, z, salt);
      break;
    case Pattern::kStripes: {  // wood-like grain: stripes warped by noise
      const float warp = fbm(0.5f * x, 0.5f * y, 0.5f * z, salt);
      mix = 0.5f + 0.5f * std::sin(6.0f * (x + 0.6f * y) + 9.0f * warp);
      mix = 0.6f * mix + 0.4f * fbm(3.0f * x, 3.0f * y, 3.0f * z, salt + 7);
      break;
    }
    case Pattern::kTiles: {  // tiles with grout and grain
      const float gx = x - std::floor(x), gy = y - std::floor(y), gz = z - std::floor(z);
      const bool grout = gx < 0.05f || gy < 0.05f || gz < 0.05f;
      const int parity = (int(std::floor(x)) + int(std::floor(y)) + int(std::floor(z))) & 1;
      mix = grout ? 1.0f : (parity ? 0.25f : 0.0f) + 0.5f * fbm(4.0f * x, 4.0f * y, 4.0f * z, salt);
      break;
    }
    case Pattern::kPlain:
      mix = fbm(x, y, z, salt);
      break;
    case Pattern::kBlotches: {
      const float n = fbm(x, y, z, salt);
      mix = n > 0.55f ? 0.8f + 0.2f * n : 0.2f * n;
      break;
    }
  }
  mix *= m.amplitude;
  Eigen::Vector3f a = m.base + (m.alt - m.base) * mix;
  if (m.pattern != Pattern::kPlain) {
    // Fine grain on every textured surface (~4 cm cells), so that no patch is flat.
    a *= 0.88f + 0.24f * value_noise(25.0f * float(p.x()), 25.0f * float(p.y()), 25.0f * float(p.z()), salt + 11);
  }
  return a;
}

// ---- rendering ---------------------------------------------------------------------------------

// Approximately standard normal from one 64-bit hash: Irwin-Hall sum of four 16-bit uniforms
// (variance 4/12, so scale by sqrt(3)); bounded at +-3.46 sigma, which is fine for sensor noise.
inline float gaussian(std::uint64_t h) {
  const float sum = float(h & 0xffff) + float((h >> 16) & 0xffff) + float((h >> 32) & 0xffff) + float(h >> 48);
  return (sum * (1.0f / 65535.0f) - 2.0f) * 1.7320508f;
}
inline float uniform01(std::uint64_t h) { return float(h >> 40) * (1.0f / 16777216.0f); }

inline std::uint8_t to_u8(float v) { return std::uint8_t(std::clamp(v, 0.0f, 255.0f) + 0.5f); }

// OpenCV 4's fixed-point COLOR_RGB2GRAY for 8-bit (BT.601 in 15-bit fixed point; checked equal on all
// 2^24 colours), so that a saved-and-reloaded frame has exactly the same grey.
inline std::uint8_t grey_of(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  return std::uint8_t((r * 9798 + g * 19235 + b * 3735 + (1 << 14)) >> 15);
}

}  // namespace

void NoiseModel::validate() const {
  const auto require = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("NoiseModel::") + what);
  };
  require(sigma_z_base_m >= 0.0 && sigma_z_quad_per_m >= 0.0, "sigma_z_* must be >= 0");
  require(inverse_depth_step_per_m >= 0.0, "inverse_depth_step_per_m must be >= 0");
  require(min_range_m >= 0.0 && max_range_m > min_range_m, "need 0 <= min_range_m < max_range_m");
  require(grazing_start_deg >= 0.0 && grazing_drop_deg >= grazing_start_deg && grazing_drop_deg <= 90.0,
          "need 0 <= grazing_start_deg <= grazing_drop_deg <= 90");
  require(edge_relative_jump > 0.0, "edge_relative_jump must be > 0");
  require(intensity_sigma >= 0.0, "intensity_sigma must be >= 0");
}

void RenderOptions::validate() const {
  if (width < 8 || height < 8 || width > 8192 || height > 8192) {
    throw std::invalid_argument("RenderOptions: width and height must be in [8, 8192], got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  noise_model.validate();
}

void SyntheticScene::render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& K, Frame& out,
                            const RenderOptions& options) const {
  const Impl& s = *impl_;
  const int w = options.width, h = options.height;
  if (w < 8 || h < 8) options.validate();
  out.intensity.resize(w, h);
  out.depth_m.resize(w, h);
  if (options.colour) out.colour.resize(w, h); else out.colour.resize(0, 0);
  out.intrinsics = K;
  out.T_world_cam_gt = T_world_cam;

  // Per-call scratch for the noise pass, owned by the calling thread, grown once.
  thread_local std::vector<float> exact_depth, cos_incidence;
  if (options.noise) {
    exact_depth.resize(std::size_t(w) * std::size_t(h));
    cos_incidence.resize(std::size_t(w) * std::size_t(h));
  }
  float* exact = options.noise ? exact_depth.data() : out.depth_m.data();
  float* cosines = options.noise ? cos_incidence.data() : nullptr;

  const Eigen::Matrix3d Rm = T_world_cam.linear();
  const Vec3 o = T_world_cam.translation();
  const std::uint64_t seed = options.noise_seed;
  const float sigma_i = options.noise ? float(options.noise_model.intensity_sigma) : 0.0f;

  const auto shade_rows = [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      const double yn = (y - K.cy) / K.fy;
      for (int x = 0; x < w; ++x) {
        const std::size_t i = std::size_t(y) * std::size_t(w) + std::size_t(x);
        const Vec3 d = Rm * Vec3((x - K.cx) / K.fx, yn, 1.0);  // camera z = 1: t is the depth
        const Hit hit = cast(s, o, d);
        Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
        if (hit.material < 0) {
          exact[i] = 0.0f;
          if (cosines) cosines[i] = 0.0f;
        } else {
          const Vec3 p = o + hit.t * d;
          exact[i] = float(hit.t);
          const double dn = d.norm();
          if (cosines) cosines[i] = float(std::abs(hit.normal.dot(d)) / dn);
          const Eigen::Vector3f a = albedo(s.materials[std::size_t(hit.material)], p, std::uint32_t(hit.material) * 977u);
          const Vec3 to_light = s.light - p;
          const double dist2 = to_light.squaredNorm();
          const double lambert = std::max(0.0, hit.normal.dot(to_light)) / std::sqrt(dist2);
          const float shade = float(0.3 + 0.85 * lambert / (1.0 + 0.04 * dist2));
          rgb = 255.0f * shade * a;
        }
        std::uint8_t r8 = to_u8(rgb.x()), g8 = to_u8(rgb.y()), b8 = to_u8(rgb.z());
        if (sigma_i > 0.0f) {
          const std::uint64_t hash = detail::mix64(seed ^ (std::uint64_t(i) * 0x9E3779B97F4A7C15ull));
          r8 = to_u8(rgb.x() + sigma_i * gaussian(detail::mix64(hash + 1)));
          g8 = to_u8(rgb.y() + sigma_i * gaussian(detail::mix64(hash + 2)));
          b8 = to_u8(rgb.z() + sigma_i * gaussian(detail::mix64(hash + 3)));
        }
        out.intensity.pixels[i] = grey_of(r8, g8, b8);
        if (options.colour) out.colour.pixels[i] = Rgb8{r8, g8, b8};
      }
    }
  };
  const auto for_rows = [&](const auto& body) {
    if (options.parallel) {
      tbb::parallel_for(tbb::blocked_range<int>(0, h, 8),
                        [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
    } else {
      body(0, h);
    }
  };
  for_rows(shade_rows);
  if (!options.noise) return;

  const NoiseModel& nm = options.noise_model;
  const float cos_drop = float(std::cos(nm.grazing_drop_deg * std::numbers::pi / 180.0));
  const float cos_start = float(std::cos(nm.grazing_start_deg * std::numbers::pi / 180.0));
  const auto noise_rows = [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t i = std::size_t(y) * std::size_t(w) + std::size_t(x);
        const float z = exact[i];
        float& outz = out.depth_m.pixels[i];
        outz = 0.0f;
        if (!(z >= nm.min_range_m && z <= nm.max_range_m)) continue;
        // Edges: a depth jump to any 4-neighbour (the Kinect loses depth beside occluding edges).
        const float jump = float(nm.edge_relative_jump) * z;
        if ((x > 0 && std::abs(exact[i - 1] - z) > jump) || (x + 1 < w && std::abs(exact[i + 1] - z) > jump) ||
            (y > 0 && std::abs(exact[i - std::size_t(w)] - z) > jump) ||
            (y + 1 < h && std::abs(exact[i + std::size_t(w)] - z) > jump)) {
          continue;
        }
        const std::uint64_t hash = detail::mix64(~seed ^ (std::uint64_t(i) * 0xD1B54A32D192ED03ull));
        const float c = cosines[i];
        if (c < cos_drop) continue;
        if (c < cos_start && uniform01(hash) < (cos_start - c) / (cos_start - cos_drop)) continue;
        const double sigma = nm.sigma_z_base_m + nm.sigma_z_quad_per_m * (z - 0.4) * (z - 0.4);
        double noisy = z + sigma * double(gaussian(detail::mix64(hash + 5)));
        if (nm.inverse_depth_step_per_m > 0.0 && noisy > 0.0) {
          const double q = nm.inverse_depth_step_per_m;
          noisy = 1.0 / (std::round((1.0 / noisy) / q) * q);
        }
        outz = float(noisy);
      }
    }
  };
  for_rows(noise_rows);
}

}  // namespace slamadapt::runtime