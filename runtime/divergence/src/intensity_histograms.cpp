// Grey-level histogram measures of the fast engine: whole-image counts (intensity KL, EMD),
// per-window counts (windowed KL) and the exposure-normalised re-binning, all from one pass over
// the pixels.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "distribution.hpp"
#include "exposure_rebin.hpp"
#include "slamadapt/runtime/divergence/divergence.hpp"

namespace slamadapt::runtime {

namespace {

using detail::fill_distribution;
using detail::kGreyLevels;
constexpr int kSubHistograms = 8;

/// Grey-level counts with eight sub-histograms, one per byte of a 64-bit word. Neighbouring pixels
/// are often equal; with one counter per grey level, the increment of a pixel would wait for the
/// store of its neighbour's. Sub-histograms of one window (or the whole image) accumulate over all
/// its rows and are summed once (`add_to`), so per-row calls cost no clearing.
class GreyCounts {
 public:
  GreyCounts() { clear(); }
  void clear() { std::memset(h_, 0, sizeof(h_)); }
  void add(const std::uint8_t* px, size_t n) {
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      std::uint64_t w;
      std::memcpy(&w, px + i, 8);
      ++h_[0][w & 0xff];
      ++h_[1][(w >> 8) & 0xff];
      ++h_[2][(w >> 16) & 0xff];
      ++h_[3][(w >> 24) & 0xff];
      ++h_[4][(w >> 32) & 0xff];
      ++h_[5][(w >> 40) & 0xff];
      ++h_[6][(w >> 48) & 0xff];
      ++h_[7][(w >> 56) & 0xff];
    }
    for (; i < n; ++i) ++h_[0][px[i]];
  }
  /// out[u] += count of grey level u.
  void add_to(std::uint32_t* out) const {
    for (int u = 0; u < kGreyLevels; ++u) {
      std::uint32_t c = 0;
      for (const auto& sub : h_) c += sub[u];
      out[u] += c;
    }
  }

 private:
  std::uint32_t h_[kSubHistograms][kGreyLevels];
};

/// Counts the grey levels of each of the cols x rows windows that partition `img` into
/// `window_counts` (cols * rows * 256, zeroed, row-major by window): window (wx, wy) covers
/// columns [wx * width / cols, (wx + 1) * width / cols) and the same rule for rows.
inline void count_windows(const IntensityImage& img,
                          int cols,
                          int rows,
                          GreyCounts& counter,
                          std::uint32_t* window_counts) {
  for (int wy = 0; wy < rows; ++wy) {
    const int y0 = int(std::int64_t(wy) * img.height / rows);
    const int y1 = int(std::int64_t(wy + 1) * img.height / rows);
    for (int wx = 0; wx < cols; ++wx) {
      const int x0 = int(std::int64_t(wx) * img.width / cols);
      const int x1 = int(std::int64_t(wx + 1) * img.width / cols);
      std::uint32_t* h = window_counts + (size_t(wy) * size_t(cols) + size_t(wx)) * kGreyLevels;
      counter.clear();
      for (int y = y0; y < y1; ++y) counter.add(img.row(y) + x0, size_t(x1 - x0));
      counter.add_to(h);
    }
  }
}

/// cdf[u] = sum over v <= u of counts[v] / pixels (256 levels, unsmoothed), summed in level order.
inline void fill_cdf(const std::uint32_t* counts, size_t pixels, double* cdf) {
  const double inv_n = 1.0 / double(pixels);
  double c = 0.0;
  for (int u = 0; u < kGreyLevels; ++u) {
    c += double(counts[size_t(u)]) * inv_n;
    cdf[size_t(u)] = c;
  }
}

/// The exposure-normalised histogram: the 256 grey-level counts of `pixels` pixels re-binned
/// into options.exposure_bins bins about their mean with the gain of their standard deviation.
/// `hist` is resized to the bins (no allocation once it has held them).
inline void rebin_exposure(const std::uint32_t* counts,
                           size_t pixels,
                           const DivergenceOptions& options,
                           std::vector<double>& hist) {
  // Mean and variance from the counts are exact (integer sums below 2^53).
  double sum = 0.0, sum_sq = 0.0;
  for (int u = 0; u < kGreyLevels; ++u) {
    const double c = double(counts[size_t(u)]);
    sum += c * u;
    sum_sq += c * double(u) * double(u);
  }
  const double n = double(pixels);
  const double mean = sum / n;
  const double var = std::max(0.0, sum_sq / n - mean * mean);
  const double gain = detail::exposure_gain(std::sqrt(var), options);
  const int bins = options.exposure_bins;
  hist.resize(size_t(bins));
  std::fill(hist.begin(), hist.end(), 0.0);
  for (int u = 0; u < kGreyLevels; ++u) {
    if (counts[size_t(u)] != 0) {
      detail::rebin_grey_level(u, double(counts[size_t(u)]), mean, gain, bins, hist.data());
    }
  }
}

}  // namespace

void DivergenceEngine::compute_intensity(const IntensityImage& img, FrameSignature& out) const {
  const MeasureSet m = options_.measures;
  const double s = options_.intensity_smoothing;
  out.counts_.resize(kGreyLevels);
  std::fill(out.counts_.begin(), out.counts_.end(), 0u);
  GreyCounts counter;  // 8 KiB on the stack

  if (m.has(Measure::kIntensityWindowedKl)) {
    // Windows partition the image, so the whole-image counts are the sum of the window counts.
    const int cols = std::min(options_.window_cols, img.width);
    const int rows = std::min(options_.window_rows, img.height);
    const size_t windows = size_t(cols) * size_t(rows);
    out.window_counts_.resize(windows * kGreyLevels);
    std::fill(out.window_counts_.begin(), out.window_counts_.end(), 0u);
    out.windows_.resize(windows);
    count_windows(img, cols, rows, counter, out.window_counts_.data());
    for (size_t w = 0; w < windows; ++w) {
      const std::uint32_t* h = out.window_counts_.data() + w * kGreyLevels;
      for (int u = 0; u < kGreyLevels; ++u) out.counts_[size_t(u)] += h[u];
      FrameSignature::Distribution& d = out.windows_[w];
      d.p.resize(kGreyLevels);
      d.log_p.resize(kGreyLevels);
      fill_distribution(h, kGreyLevels, s, d.p, d.log_p, d.neg_entropy);
    }
  } else {
    counter.add(img.data(), img.size());
    counter.add_to(out.counts_.data());
  }

  if (m.has(Measure::kIntensityKl)) {
    out.intensity_.p.resize(kGreyLevels);
    out.intensity_.log_p.resize(kGreyLevels);
    fill_distribution(out.counts_.data(),
                      kGreyLevels,
                      s,
                      out.intensity_.p,
                      out.intensity_.log_p,
                      out.intensity_.neg_entropy);
  }
  if (m.has(Measure::kIntensityEmd)) {
    out.cdf_.resize(kGreyLevels);
    fill_cdf(out.counts_.data(), img.size(), out.cdf_.data());
  }
  if (m.has(Measure::kIntensityExposureKl)) {
    const int bins = options_.exposure_bins;
    rebin_exposure(out.counts_.data(), img.size(), options_, out.exposure_hist_);
    out.exposure_.p.resize(size_t(bins));
    out.exposure_.log_p.resize(size_t(bins));
    fill_distribution(out.exposure_hist_.data(),
                      bins,
                      s,
                      out.exposure_.p,
                      out.exposure_.log_p,
                      out.exposure_.neg_entropy);
  }
}

}  // namespace slamadapt::runtime
