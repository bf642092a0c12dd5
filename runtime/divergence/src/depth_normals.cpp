// Depth KL of the fast engine: surface normals from the depth image, soft-binned on the sphere
// (eq. 6-10) through a cube-map lookup.
//
// Lookup table: a unit normal n is mapped to the cube face of its largest component and to a cell
// of a G x G grid on that face (gnomonic coordinates s, t in [-1, 1]). The cell is a spherical
// quadrilateral bounded by great circles; every direction in it lies within r_cell of the cell's
// centre direction c, where r_cell is the largest angle from c to a corner. So every bin within
// alpha of n lies within alpha + r_cell of c: those bins are the cell's candidates, and the exact
// weight (n.v - cos alpha)/(1 - cos alpha) is evaluated for them only (about 4 per normal by
// default, instead of ~200). The result equals the brute-force loop up to summation order.
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <numbers>
#include <vector>

#include "slamadapt/runtime/divergence/divergence.hpp"

namespace slamadapt::runtime {

namespace {

constexpr size_t kAccumulators = 4;

// --- cube map ---
struct FaceCoords {
  int face;
  double s;
  double t;
};

inline FaceCoords face_coords(double x, double y, double z) {
  const double ax = std::abs(x), ay = std::abs(y), az = std::abs(z);
  if (ax >= ay && ax >= az) return {x > 0 ? 0 : 1, y / ax, z / ax};
  if (ay >= az) return {y > 0 ? 2 : 3, x / ay, z / ay};
  return {z > 0 ? 4 : 5, x / az, y / az};
}

Eigen::Vector3d face_direction(int face, double s, double t) {
  Eigen::Vector3d d;
  switch (face) {
    case 0:
      d = {1.0, s, t};
      break;
    case 1:
      d = {-1.0, s, t};
      break;
    case 2:
      d = {s, 1.0, t};
      break;
    case 3:
      d = {s, -1.0, t};
      break;
    case 4:
      d = {s, t, 1.0};
      break;
    default:
      d = {s, t, -1.0};
      break;
  }
  return d.normalized();
}

inline int cell_index(double s, int cells) {
  return std::clamp(int((s + 1.0) * 0.5 * cells), 0, cells - 1);
}

// --- depth kernel -------------------------------------------------------------------------------
// N samples at a time in GCC/Clang vector extensions, in doubles (so the normals are the exact
// reference's to rounding). The baseline has N = 2: one SSE2 register on x86-64, one NEON register
// on AArch64, plain scalar code elsewhere; no -march flag is needed. On x86-64 CPUs with AVX2 the
// same code is also compiled with N = 4 for AVX2 and chosen at run time (same IEEE operations, no
// FMA contraction: bitwise the same results, tested). Comparisons give lane masks (-1 / 0) and
// `mask ? a : b` selects per lane, so the kernel has no branch that depends on the data.
template <int N>
struct Lanes;
template <>
struct Lanes<2> {
  using D = double __attribute__((vector_size(16)));
  using L = std::int64_t __attribute__((vector_size(16)));
};
template <>
struct Lanes<4> {
  using D = double __attribute__((vector_size(32)));
  using L = std::int64_t __attribute__((vector_size(32)));
};
constexpr int kMaxLanes = 4;
/// The four candidate bins of a lookup cell at once (two registers with SSE2).
using D4 = Lanes<4>::D;

/// One sampled image row of the depth pass: the three rows read, the column coordinates
/// (u - cx)/fx, the row coordinates and the sampling.
struct DepthRow {
  const float* up;    // row v - step
  const float* mid;   // row v
  const float* down;  // row v + step
  const double* xs;   // (u - cx)/fx per column
  double y, yu, yd;   // (v - cy)/fy for rows v, v - step, v + step
  int step, stride;
  int samples;  // columns u = step + i * stride, i < samples
};

/// Normals of one row, compacted: writes the camera-facing, not normalised normal and its cube-map
/// cell of every sample that has one into nx/ny/nz/cell[0..k) and returns k. The buffers need room
/// for samples + kMaxLanes entries. Same tests and arithmetic as the exact reference: depth valid,
/// no neighbour jump above max_jump * z, n != 0.
template <int N>
[[gnu::always_inline]] inline int row_normals_lanes(const DepthRow& r,
                                                    double max_jump,
                                                    int cells,
                                                    double* __restrict nx_out,
                                                    double* __restrict ny_out,
                                                    double* __restrict nz_out,
                                                    std::int32_t* __restrict cell_out) {
  using D = typename Lanes<N>::D;
  using L = typename Lanes<N>::L;
  const double half_cells = 0.5 * cells, last_cell = cells - 1;
  const int h = r.step;
  int k = 0;
  for (int i0 = 0; i0 < r.samples; i0 += N) {
    D zc, zl, zr, zu, zd, xl, xc, xr;
    L in_row;
    for (int j = 0; j < N; ++j) {
      const int u = r.step + std::min(i0 + j, r.samples - 1) * r.stride;
      zc[j] = r.mid[u];
      zl[j] = r.mid[u - h];
      zr[j] = r.mid[u + h];
      zu[j] = r.up[u];
      zd[j] = r.down[u];
      xl[j] = r.xs[u - h];
      xc[j] = r.xs[u];
      xr[j] = r.xs[u + h];
      in_row[j] = i0 + j < r.samples ? -1 : 0;
    }
    // (No helper functions taking vectors: they would not be compiled for AVX2.)
    const D dl = zl - zc, dr = zr - zc, du = zu - zc, dd = zd - zc;
    const D al = dl < 0.0 ? -dl : dl, ar = dr < 0.0 ? -dr : dr;
    const D au = du < 0.0 ? -du : du, ad = dd < 0.0 ? -dd : dd;
    const D jump_lr = al > ar ? al : ar, jump_ud = au > ad ? au : ad;
    const D jump = jump_lr > jump_ud ? jump_lr : jump_ud;
    // dx = P(u+h, v) - P(u-h, v), dy = P(u, v+h) - P(u, v-h); n = dx x dy.
    const D ax = xr * zr - xl * zl, ay = r.y * (zr - zl), az = zr - zl;
    const D bx = xc * (zd - zu), by = r.yd * zd - r.yu * zu, bz = zd - zu;
    D nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
    const D nn = nx * nx + ny * ny + nz * nz;
    // valid_depth() per lane (of floats widened to double; NaN compares false, hence is invalid).
    const double big = double(1e30f);
    const L valid = (zc > 0.0) & (zc < big) & (zl > 0.0) & (zl < big) & (zr > 0.0) & (zr < big) &
                    (zu > 0.0) & (zu < big) & (zd > 0.0) & (zd < big);
    const L ok = in_row & valid & (jump <= max_jump * zc) & (nn > 0.0);
    // Towards the camera: n . P(u, v) < 0, with P = zc (x, y, 1) and zc > 0.
    const D flip = nx * xc + ny * r.y + nz > 0.0 ? D{} - 1.0 : D{} + 1.0;
    nx *= flip;
    ny *= flip;
    nz *= flip;
    // Cube face of the largest component, gnomonic (s, t) on it: scale-free, so n need not be unit.
    const D anx = nx < 0.0 ? -nx : nx, any = ny < 0.0 ? -ny : ny, anz = nz < 0.0 ? -nz : nz;
    const L on_x = (anx >= any) & (anx >= anz);
    const L on_y = ~on_x & (any >= anz);
    const D major = on_x ? anx : (on_y ? any : anz);
    const D sign = on_x ? nx : (on_y ? ny : nz);
    const D s_num = on_x ? ny : nx;
    const D t_num = (on_x | on_y) ? nz : ny;
    const L face = (on_x ? L{} : (on_y ? L{} + 2 : L{} + 4)) + (sign > 0.0 ? L{} : L{} + 1);
    const D inv_major = 1.0 / (ok ? major : D{} + 1.0);
    // (s + 1)/2 * cells clamped to [0, cells - 1]; lanes without a normal get cell 0 (never read).
    const D s_raw = ok ? (s_num * inv_major + 1.0) * half_cells : D{};
    const D t_raw = ok ? (t_num * inv_major + 1.0) * half_cells : D{};
    const D s_pos = s_raw > 0.0 ? s_raw : D{}, t_pos = t_raw > 0.0 ? t_raw : D{};
    const D sc = s_pos < last_cell ? s_pos : D{} + last_cell;
    const D tc = t_pos < last_cell ? t_pos : D{} + last_cell;
    const L cell =
        (face * cells + __builtin_convertvector(tc, L)) * cells + __builtin_convertvector(sc, L);
    // Branch-free compaction: every lane is written, only lanes with a normal advance k.
    for (int j = 0; j < N; ++j) {
      nx_out[k] = nx[j];
      ny_out[k] = ny[j];
      nz_out[k] = nz[j];
      cell_out[k] = std::int32_t(cell[j]);
      k += int(ok[j] & 1);
    }
  }
  return k;
}

using RowKernel = int (*)(const DepthRow&, double, int, double*, double*, double*, std::int32_t*);

int row_normals_baseline(const DepthRow& r,
                         double max_jump,
                         int cells,
                         double* nx,
                         double* ny,
                         double* nz,
                         std::int32_t* cell) {
  return row_normals_lanes<2>(r, max_jump, cells, nx, ny, nz, cell);
}

#if defined(__x86_64__) && defined(__GNUC__)
#define SLAMADAPT_DIVERGENCE_AVX2 1
[[gnu::target("avx2")]] int row_normals_avx2(const DepthRow& r,
                                             double max_jump,
                                             int cells,
                                             double* nx,
                                             double* ny,
                                             double* nz,
                                             std::int32_t* cell) {
  return row_normals_lanes<4>(r, max_jump, cells, nx, ny, nz, cell);
}
#endif

RowKernel pick_row_kernel(bool allow_avx2) {
#ifdef SLAMADAPT_DIVERGENCE_AVX2
  if (allow_avx2 && __builtin_cpu_supports("avx2")) return row_normals_avx2;
#else
  (void)allow_avx2;
#endif
  return row_normals_baseline;
}

}  // namespace

SphereBinLayout SphereBinLayout::make(int rings) {
  SphereBinLayout l;
  l.rings = rings;
  for (int i = 1; i <= rings; ++i) {
    const double theta = std::numbers::pi * i / rings;
    const int m = int(std::floor(2.0 * rings * std::sin(theta) + 1e-9)) + 1;
    l.bins_per_ring.push_back(m);
    for (int j = 1; j <= m; ++j) {
      const double phi = 2.0 * std::numbers::pi * j / m;
      l.theta.push_back(theta);
      l.phi.push_back(phi);
      l.centres.emplace_back(
          std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    }
  }
  return l;
}

void DivergenceEngine::build_sphere_lookup() {
  const double alpha = options_.influence_angle();
  const int bins = layout_.size();
  centres_xyz_.resize(size_t(bins) * 3);
  for (int b = 0; b < bins; ++b) {
    for (int k = 0; k < 3; ++k)
      centres_xyz_[size_t(b) * 3 + size_t(k)] = layout_.centres[size_t(b)][k];
  }

  const int g = options_.lookup_cells_per_face;
  cell_offsets_.reserve(size_t(6) * size_t(g) * size_t(g) + 1);
  cell_offsets_.push_back(0);
  for (int face = 0; face < 6; ++face) {
    for (int ti = 0; ti < g; ++ti) {
      for (int si = 0; si < g; ++si) {
        const double s0 = -1.0 + 2.0 * si / g, s1 = -1.0 + 2.0 * (si + 1) / g;
        const double t0 = -1.0 + 2.0 * ti / g, t1 = -1.0 + 2.0 * (ti + 1) / g;
        const Eigen::Vector3d c = face_direction(face, 0.5 * (s0 + s1), 0.5 * (t0 + t1));
        double min_cos = 1.0;
        for (const auto& [s, t] : {std::pair{s0, t0}, {s0, t1}, {s1, t0}, {s1, t1}}) {
          min_cos = std::min(min_cos, c.dot(face_direction(face, s, t)));
        }
        // Margin 1e-6 rad covers rounding in the corner angles and in face_coords.
        const double radius = std::acos(std::clamp(min_cos, -1.0, 1.0)) + 1e-6;
        const double reach = alpha + radius;
        const double cos_reach = reach >= std::numbers::pi ? -1.0 : std::cos(reach);
        for (int b = 0; b < bins; ++b) {
          if (c.dot(layout_.centres[size_t(b)]) >= cos_reach) {
            cell_candidates_.push_back(std::uint16_t(b));
          }
        }
        cell_offsets_.push_back(std::uint32_t(cell_candidates_.size()));
      }
    }
  }
  // The frame path's view of the same table: each cell's first kCellLanes candidates, padded with
  // the spare bins `bins + k` (centre 0, so weight 0; one per lane, so padding adds no dependency
  // between lanes); the rest (about 6% of cells have more) stay in cell_candidates_.
  const size_t cells = cell_offsets_.size() - 1;
  cell_lanes_.resize(cells * kCellLanes);
  for (size_t c = 0; c < cells; ++c) {
    for (size_t k = 0; k < kCellLanes; ++k) {
      const std::uint32_t q = cell_offsets_[c] + std::uint32_t(k);
      cell_lanes_[c * kCellLanes + k] =
          q < cell_offsets_[c + 1] ? cell_candidates_[q] : std::uint16_t(size_t(bins) + k);
    }
  }
  for (auto* axis : {&centre_x_, &centre_y_, &centre_z_})
    axis->assign(size_t(bins) + kCellLanes, 0.0);
  for (int b = 0; b < bins; ++b) {
    centre_x_[size_t(b)] = layout_.centres[size_t(b)].x();
    centre_y_[size_t(b)] = layout_.centres[size_t(b)].y();
    centre_z_[size_t(b)] = layout_.centres[size_t(b)].z();
  }
}

double DivergenceEngine::mean_candidates_per_cell() const {
  return double(cell_candidates_.size()) / double(cell_offsets_.size() - 1);
}

inline void DivergenceEngine::bin_normal(double nx, double ny, double nz, double* histogram) const {
  const FaceCoords fc = face_coords(nx, ny, nz);
  const int g = options_.lookup_cells_per_face;
  const size_t cell = (size_t(fc.face) * size_t(g) + size_t(cell_index(fc.t, g))) * size_t(g) +
                      size_t(cell_index(fc.s, g));
  const std::uint32_t begin = cell_offsets_[cell], end = cell_offsets_[cell + 1];
  const double* v = centres_xyz_.data();
  for (std::uint32_t k = begin; k < end; ++k) {
    const size_t b = cell_candidates_[k];
    const double d = nx * v[3 * b] + ny * v[3 * b + 1] + nz * v[3 * b + 2];
    // Branch-free: whether a candidate is within alpha is unpredictable; adding 0 is cheaper.
    histogram[b] += std::max(0.0, d - cos_alpha_) * inv_one_minus_cos_alpha_;
  }
}

void DivergenceEngine::accumulate_normal(const Eigen::Vector3d& n,
                                         std::span<double> histogram) const {
  assert(histogram.size() == size_t(layout_.size()));
  bin_normal(n.x(), n.y(), n.z(), histogram.data());
}

void DivergenceEngine::compute_depth(const DepthImage& depth,
                                     const Intrinsics& k,
                                     FrameSignature& out) const {
  const int w = depth.width, h = depth.height;
  const int step = options_.difference_step_px;
  const int stride = options_.normal_stride_px;
  if (w <= 2 * step || h <= 2 * step) return;
  const int samples = (w - 2 * step + stride - 1) / stride;
  out.col_x_.resize(size_t(w));
  for (int u = 0; u < w; ++u) out.col_x_[size_t(u)] = (u - k.cx) / k.fx;
  for (auto* v : {&out.row_nx_, &out.row_ny_, &out.row_nz_}) v->resize(size_t(samples) + kMaxLanes);
  out.row_cell_.resize(size_t(samples) + kMaxLanes);
  // Neighbouring pixels mostly have the same normal, so consecutive normals add to the same bins;
  // rotating over kAccumulators copies of the histogram breaks that store-to-load dependency chain.
  // Each copy has kCellLanes spare bins at its end for the padding lanes of the lookup.
  const size_t bins = out.depth_hist_.size();
  const size_t copy = bins + kCellLanes;
  out.depth_scratch_.resize(copy * kAccumulators);
  std::fill(out.depth_scratch_.begin(), out.depth_scratch_.end(), 0.0);
  double* const scratch = out.depth_scratch_.data();
  const double* const cx = centre_x_.data();
  const double* const cy = centre_y_.data();
  const double* const cz = centre_z_.data();
  const double* const v = centres_xyz_.data();
  const auto row_y = [&](int row) { return (row - k.cy) / k.fy; };
  static const RowKernel fastest = pick_row_kernel(true);
  const RowKernel row_normals = options_.use_avx2 ? fastest : row_normals_baseline;
  int count = 0;
  for (int row = step; row < h - step; row += stride) {
    const DepthRow r{depth.row(row - step),
                     depth.row(row),
                     depth.row(row + step),
                     out.col_x_.data(),
                     row_y(row),
                     row_y(row - step),
                     row_y(row + step),
                     step,
                     stride,
                     samples};
    const int n = row_normals(r,
                              options_.max_relative_depth_jump,
                              options_.lookup_cells_per_face,
                              out.row_nx_.data(),
                              out.row_ny_.data(),
                              out.row_nz_.data(),
                              out.row_cell_.data());
    for (int i = 0; i < n; ++i) {
      const double fx = out.row_nx_[size_t(i)], fy = out.row_ny_[size_t(i)],
                   fz = out.row_nz_[size_t(i)];
      const double inv_norm = 1.0 / std::sqrt(fx * fx + fy * fy + fz * fz);
      const double nx = fx * inv_norm, ny = fy * inv_norm, nz = fz * inv_norm;
      const size_t cell = size_t(out.row_cell_[size_t(i)]);
      double* const hist = scratch + (size_t(count + i) % kAccumulators) * copy;
      const std::uint16_t* lane = cell_lanes_.data() + cell * kCellLanes;
      D4 vx, vy, vz;
      for (size_t q = 0; q < kCellLanes; ++q) {
        vx[q] = cx[lane[q]];
        vy[q] = cy[lane[q]];
        vz[q] = cz[lane[q]];
      }
      const D4 d = nx * vx + ny * vy + nz * vz - cos_alpha_;
      const D4 weight = (d > 0.0 ? d : D4{}) * inv_one_minus_cos_alpha_;
      for (size_t q = 0; q < kCellLanes; ++q) hist[lane[q]] += weight[q];
      for (std::uint32_t q = cell_offsets_[cell] + kCellLanes; q < cell_offsets_[cell + 1]; ++q) {
        const size_t b = cell_candidates_[q];
        const double e = nx * v[3 * b] + ny * v[3 * b + 1] + nz * v[3 * b + 2] - cos_alpha_;
        hist[b] += std::max(0.0, e) * inv_one_minus_cos_alpha_;
      }
    }
    count += n;
  }
  for (size_t a = 0; a < kAccumulators; ++a) {
    for (size_t b = 0; b < bins; ++b) out.depth_hist_[b] += scratch[a * copy + b];
  }
  out.normal_count_ = count;
}

}  // namespace slamadapt::runtime
