// The shared low-resolution level: grey and depth block means over f x f pixels.
//
// Cost: the level reads the whole frame once (0.3 MB grey, 1.2 MB depth at VGA), so that one pass
// is written to vectorise. Grey: per output row, the f input rows are summed column by column into
// 16-bit column sums (plain loops GCC vectorises at -O3), then the f columns of each block are
// added. Depth: each block is summed in registers with the validity test as a lane mask
// (depth_row_lanes). Measured in docs/divergence.md.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "motion.hpp"

namespace slamadapt::runtime::detail {

namespace {

/// Sums of `f` consecutive entries: out[i] = sum of in[i f .. i f + f). F > 0: a fixed block size
/// the compiler unrolls; F == 0: the run-time size `f`.
template <int F, typename In, typename Acc>
inline Acc block_sum(const In* in, int f) {
  Acc s = 0;
  if constexpr (F > 0) {
    for (int q = 0; q < F; ++q) s += Acc(in[q]);
  } else {
    for (int q = 0; q < f; ++q) s += Acc(in[q]);
  }
  return s;
}

/// Depth block means of one output row when f is a multiple of N: each block's f rows of f samples
/// are summed in registers, N lanes at a time, and reduced once. valid_depth() is a lane mask
/// (NaN compares false: no measurement) that selects the sample and, subtracted as -1, counts it,
/// so the loop has no branch. GCC/Clang vector extensions: N = 4 is one SSE2 register on x86-64
/// (NEON on AArch64); N = 8 is compiled for AVX2 and chosen at run time, like the normals kernel.
template <int N>
struct FloatLanes;
template <>
struct FloatLanes<4> {
  using F = float __attribute__((vector_size(16)));
  using I = std::int32_t __attribute__((vector_size(16)));
};
template <>
struct FloatLanes<8> {
  using F = float __attribute__((vector_size(32)));
  using I = std::int32_t __attribute__((vector_size(32)));
};

/// F is a compile-time block size: with it the compiler unrolls the block's rows, so that their
/// loads are issued together (on frames not in cache this was 2x faster than a run-time f).
template <int F, int N>
[[gnu::always_inline]] inline void depth_row_lanes(
    const float* rows, size_t stride, int w, float min_count, float* out) {
  using V = typename FloatLanes<N>::F;
  using M = typename FloatLanes<N>::I;
  static_assert(F % N == 0);
  constexpr int kChunks = F / N;
  for (int i = 0; i < w; ++i) {
    // One accumulator per N columns, so that column c's samples are always added row by row in
    // the same order and the columns are reduced in the order 0..F-1, whatever N is: the AVX2 and
    // the baseline kernels give the same bits (tested).
    V sum[kChunks] = {};
    M count[kChunks] = {};
    for (int r = 0; r < F; ++r) {
      const float* z = rows + size_t(r) * stride + size_t(i) * size_t(F);
      for (int k = 0; k < kChunks; ++k) {
        V zv;
        std::memcpy(&zv, z + k * N, sizeof(zv));
        const M valid = (zv > 0.0f) & (zv < 1e30f);
        sum[k] += valid ? zv : V{};
        count[k] -= valid;
      }
    }
    float s = 0.0f;
    std::int32_t n = 0;
    for (int k = 0; k < kChunks; ++k) {
      for (int q = 0; q < N; ++q) {
        s += sum[k][q];
        n += count[k][q];
      }
    }
    out[i] = float(n) >= min_count ? s / float(n) : 0.0f;
  }
}

using DepthRowKernel = void (*)(const float*, size_t, int, int, float, float*);

template <int F>
void depth_row_baseline(const float* rows, size_t stride, int, int w, float min_count, float* out) {
  depth_row_lanes<F, 4>(rows, stride, w, min_count, out);
}

#if defined(__x86_64__) && defined(__GNUC__)
#define SLAMADAPT_LOW_RES_AVX2 1
template <int F>
[[gnu::target("avx2")]] void depth_row_avx2(
    const float* rows, size_t stride, int, int w, float min_count, float* out) {
  depth_row_lanes<F, 8>(rows, stride, w, min_count, out);
}
#endif

/// Any f: the same means one sample at a time.
void depth_row_scalar(const float* rows, size_t stride, int f, int w, float min_count, float* out) {
  for (int i = 0; i < w; ++i) {
    float s = 0.0f;
    int n = 0;
    for (int r = 0; r < f; ++r) {
      const float* z = rows + size_t(r) * stride + size_t(i) * size_t(f);
      for (int c = 0; c < f; ++c) {
        if (valid_depth(z[c])) {
          s += z[c];
          ++n;
        }
      }
    }
    out[i] = float(n) >= min_count ? s / float(n) : 0.0f;
  }
}

DepthRowKernel pick_depth_kernel(int f, bool allow_avx2) {
#ifdef SLAMADAPT_LOW_RES_AVX2
  if (allow_avx2 && __builtin_cpu_supports("avx2")) {
    if (f == 8) return depth_row_avx2<8>;
    if (f == 16) return depth_row_avx2<16>;
  }
#else
  (void)allow_avx2;
#endif
  switch (f) {
    case 4:
      return depth_row_baseline<4>;
    case 8:
      return depth_row_baseline<8>;
    case 16:
      return depth_row_baseline<16>;
    default:
      return depth_row_scalar;
  }
}

template <int F>
void block_means(const IntensityImage& grey,
                 const DepthImage& depth,
                 int f,
                 bool allow_avx2,
                 std::vector<std::uint16_t>& grey_columns,
                 LowResLevel& out) {
  const int w = out.width, h = out.height, used = w * f;
  const bool has_depth = !depth.empty();
  std::uint16_t* const gcol = grey_columns.data();
  const float inv_area = 1.0f / float(f * f);
  // A block keeps a depth only when at least half of its samples are measurements: fewer are
  // usually the rim of a hole or of an object, where the mean would be a depth nothing has.
  const float min_count = 0.5f * float(f * f);
  const DepthRowKernel depth_row = pick_depth_kernel(f, allow_avx2);
  for (int j = 0; j < h; ++j) {
    // Grey: the f rows summed per column (GCC vectorises these loops: 16 bytes at a time), then
    // the f columns of each block.
    const std::uint8_t* g0 = grey.row(j * f);
    for (int u = 0; u < used; ++u) gcol[u] = g0[u];
    for (int r = 1; r < f; ++r) {
      const std::uint8_t* g = grey.row(j * f + r);
      for (int u = 0; u < used; ++u) gcol[u] = std::uint16_t(gcol[u] + g[u]);
    }
    float* const out_grey = out.grey.data() + size_t(j) * size_t(w);
    for (int i = 0; i < w; ++i) {
      out_grey[i] = float(block_sum<F, std::uint16_t, std::uint32_t>(gcol + i * f, f)) * inv_area;
    }
    float* const out_depth = out.depth_m.data() + size_t(j) * size_t(w);
    if (has_depth) {
      depth_row(depth.row(j * f), size_t(depth.width), f, w, min_count, out_depth);
    } else {
      std::fill(out_depth, out_depth + w, 0.0f);
    }
  }
}

}  // namespace

void build_low_res(const IntensityImage& grey,
                   const DepthImage& depth_m,
                   const Intrinsics& intrinsics,
                   int factor,
                   bool with_inverse_depth,
                   bool allow_avx2,
                   std::vector<std::uint16_t>& grey_columns,
                   LowResLevel& out) {
  const int f = factor;
  out.width = grey.width / f;
  out.height = grey.height / f;
  out.factor = f;
  out.intrinsics = intrinsics.scaled(1.0 / f);
  const size_t n = size_t(out.width) * size_t(out.height);
  out.grey.resize(n);
  out.depth_m.resize(n);
  grey_columns.resize(size_t(out.width) * size_t(f));
  switch (f) {
    case 4:
      block_means<4>(grey, depth_m, f, allow_avx2, grey_columns, out);
      break;
    case 8:
      block_means<8>(grey, depth_m, f, allow_avx2, grey_columns, out);
      break;
    case 16:
      block_means<16>(grey, depth_m, f, allow_avx2, grey_columns, out);
      break;
    default:
      block_means<0>(grey, depth_m, f, allow_avx2, grey_columns, out);
      break;
  }
  double sum = 0.0, sum_sq = 0.0;
  int depth_count = 0;
  for (size_t p = 0; p < n; ++p) {
    sum += out.grey[p];
    sum_sq += double(out.grey[p]) * double(out.grey[p]);
    depth_count += out.depth_m[p] > 0.0f ? 1 : 0;
  }
  out.grey_mean = n > 0 ? sum / double(n) : 0.0;
  out.grey_std =
      n > 0 ? std::sqrt(std::max(0.0, sum_sq / double(n) - out.grey_mean * out.grey_mean)) : 0.0;
  out.depth_count = depth_count;
  if (with_inverse_depth) {
    out.inverse_depth.resize(n);
    for (size_t p = 0; p < n; ++p) {
      const float z = out.depth_m[p];
      out.inverse_depth[p] = z > 0.0f ? 1.0f / z : 0.0f;
    }
  }
}

}  // namespace slamadapt::runtime::detail
