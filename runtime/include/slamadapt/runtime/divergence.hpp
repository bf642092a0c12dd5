// Information divergence between RGB-D frames: how much new information a frame carries relative to
// a reference frame (Saeedi et al., ICRA 2017, eq. 5-10), plus the variants that real data needs.
//
// Measures (all KL divergences are KL(current || reference) in nats):
//  - intensity KL (eq. 5): 256-bin grey-level histograms, each smoothed with a pseudo-count s per
//  bin.
//  - depth KL (eq. 6-10): surface normals from the back-projected depth image, binned on the unit
//    sphere (rings theta_i = pi i/N, i = 1..N; M_i = floor(2N sin theta_i) + 1 bins at phi_j = 2 pi
//    j/M_i, j = 1..M_i); a normal n adds w = (n.v - cos a)/(1 - cos a) to every bin centre v within
//    angle a of it; smoothed like intensity.
//  - intensity EMD: earth mover's distance between the (unsmoothed) grey-level histograms, in grey
//    levels (1-D EMD = L1 distance of the cumulative histograms).
//  - windowed intensity KL: the image is cut into a grid of windows; the mean of the per-window
//    smoothed KL divergences.
//  - exposure-normalised intensity KL: each histogram is re-binned so that its mean (and, by
//  default,
//    its standard deviation) are fixed before the smoothed KL, which removes auto-exposure steps.
//
// Use on the frame path: a DivergenceEngine (immutable after construction, so one engine may serve
// several threads) computes a FrameSignature (all histograms, normalised, with their logarithms)
// once per frame into the signature's own buffers; the divergence of two signatures is then a few
// dot products. Keep the reference frame's signature while it is the reference; swap signatures
// (std::swap, no allocation) when the current frame becomes the reference. After the first frame of
// a given size neither call allocates. Failures on this path are values (DivergenceStatus), never
// exceptions. The exact brute-force reference implementation (the test oracle) is in
// divergence_exact.hpp.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/runtime/frame.hpp"

namespace slamadapt::runtime {

/// One selectable divergence measure. Names (to_string / parse_measure) are for configs and the
/// CLI.
enum class Measure : std::uint8_t {
  kIntensityKl = 0,          ///< "intensity_kl": eq. 5, nats
  kDepthKl = 1,              ///< "depth_kl": eq. 6-10, nats
  kIntensityEmd = 2,         ///< "emd": grey levels
  kIntensityWindowedKl = 3,  ///< "windowed": mean per-window KL, nats
  kIntensityExposureKl = 4,  ///< "exposure": KL of exposure-normalised histograms, nats
};
inline constexpr int kMeasureCount = 5;

[[nodiscard]] std::string_view to_string(Measure m);
/// Accepts the names above; nullopt for anything else.
[[nodiscard]] std::optional<Measure> parse_measure(std::string_view name);

/// A set of measures (bit i = Measure i).
struct MeasureSet {
  std::uint32_t bits = 0;

  MeasureSet() = default;
  MeasureSet(std::initializer_list<Measure> ms) {
    for (Measure m : ms) add(m);
  }
  MeasureSet& add(Measure m) {
    bits |= 1u << unsigned(m);
    return *this;
  }
  [[nodiscard]] bool has(Measure m) const { return (bits >> unsigned(m)) & 1u; }
  [[nodiscard]] bool any_intensity() const {
    return (bits & ~(1u << unsigned(Measure::kDepthKl))) != 0;
  }
  friend bool operator==(const MeasureSet&, const MeasureSet&) = default;
};

/// How the exposure-normalised histogram is formed (see docs/divergence.md for the measurement).
enum class ExposureNormalisation : std::uint8_t {
  kMean,     ///< shift grey levels so that the mean is 127.5
  kMeanStd,  ///< shift and scale so that mean = 127.5 and standard deviation = exposure_target_std
};

struct DivergenceOptions {
  /// Which measures are computed. Default: the paper's two (intensity KL and depth KL).
  MeasureSet measures{Measure::kIntensityKl, Measure::kDepthKl};

  // --- intensity ---
  /// Pseudo-count s added to every grey-level bin before normalising: p_u = (h_u + s)/(n + 256 s).
  /// Must be > 0 (without it KL is infinite where a reference bin is empty). Also used per window.
  double intensity_smoothing = 1.0;
  /// Window grid of the windowed measure (columns x rows), each 1..64 (clamped to the image size).
  int window_cols = 4;
  int window_rows = 4;
  /// Exposure normalisation mode and its parameters.
  ExposureNormalisation exposure_mode = ExposureNormalisation::kMeanStd;
  double exposure_target_std = 48.0;  ///< grey levels (kMeanStd); > 0
  double exposure_max_gain = 8.0;     ///< scale clamped to [1/g, g]; >= 1 (flat images stay sane)
  /// Bins of the exposure-normalised histogram (equal width over the grey range), 2..256. Coarser
  /// than 256 because re-binning a histogram with the comb-like gaps of 8-bit camera images by a
  /// fractional shift makes every bin change (docs/divergence.md).
  int exposure_bins = 64;

  // --- depth ---
  int sphere_rings = 12;             ///< N in eq. 6-9; 2..64
  double influence_angle_rad = 0.0;  ///< alpha; 0 means pi/N; else in (0, pi/2]
  double depth_smoothing = 1.0;      ///< pseudo-weight per sphere bin; > 0
  /// A pixel gets no normal when a neighbour's depth differs from its own by more than this
  /// fraction of its own depth (a depth jump: object boundary). > 0.
  double max_relative_depth_jump = 0.05;
  /// Central differences use neighbours this many pixels away (1 = the immediate neighbours). >= 1.
  int difference_step_px = 1;
  /// Normals are computed on every stride-th pixel in x and in y (1 = every pixel). >= 1.
  /// The default keeps delta_D within the 1 ms budget at 640x480, stride 2 does not
  /// (docs/BENCHMARKS.md); docs/divergence.md measures what it does to delta_D against stride 1
  /// (same ordering of frame pairs, a positive offset). The exact reference uses the same sampling.
  int normal_stride_px = 4;
  /// Depth KL is reported (depth_valid) only when both frames have at least this many normals.
  int min_valid_normals = 50;
  /// Resolution (cells per cube face edge) of the direction -> candidate-bins lookup of the fast
  /// path. Affects speed only, never the result. 4..512.
  int lookup_cells_per_face = 64;
  /// On x86-64 CPUs with AVX2, compute normals 4 at a time with AVX2 instead of 2 at a time with
  /// the baseline instruction set (chosen at run time). Affects speed only, never the result
  /// (bitwise; tested). false forces the baseline everywhere.
  bool use_avx2 = true;

  /// alpha as used (resolves the 0 default).
  [[nodiscard]] double influence_angle() const;
  /// Throws std::invalid_argument naming the field and the rule it broke.
  void validate() const;
};

/// Per-frame outcome. Everything but kOk means the divergence fields are 0 and must not be used.
enum class DivergenceStatus : std::uint8_t {
  kOk = 0,
  kEmptyImage,         ///< the intensity image has no pixels
  kDepthSizeMismatch,  ///< depth is neither empty nor the size of the intensity image
  kFrameSizeMismatch,  ///< current and reference frames have different image sizes
  kNoSignature,        ///< a signature was never computed successfully
  kOptionsMismatch,    ///< signatures come from engines with different bin layouts / measures
};
[[nodiscard]] std::string_view describe(DivergenceStatus s);

/// The result of comparing a frame with its reference. Fields of measures that were not requested
/// (see `computed`) are 0. A frame pair without enough depth normals has depth_valid == false and
/// depth == 0 (not NaN): depth gives no evidence either way.
struct Divergence {
  DivergenceStatus status = DivergenceStatus::kNoSignature;
  MeasureSet computed;              ///< measures that hold a value
  double intensity = 0.0;           ///< delta_I, KL nats (>= 0)
  double depth = 0.0;               ///< delta_D, KL nats (>= 0); 0 when !depth_valid
  bool depth_valid = false;         ///< both frames had >= min_valid_normals normals
  double intensity_emd = 0.0;       ///< grey levels, in [0, 255]
  double intensity_windowed = 0.0;  ///< nats
  double intensity_exposure = 0.0;  ///< nats

  [[nodiscard]] bool ok() const { return status == DivergenceStatus::kOk; }
  /// The value of one measure; nullopt when not ok, not computed, or depth not valid.
  [[nodiscard]] std::optional<double> value(Measure m) const;
};

/// The sphere bins of eq. 6-9 in a flat order (ring i = 1..N, then j = 1..M_i).
struct SphereBinLayout {
  int rings = 0;                         ///< N
  std::vector<int> bins_per_ring;        ///< M_i, i = 1..N
  std::vector<Eigen::Vector3d> centres;  ///< unit vectors v_ij
  std::vector<double> theta;             ///< polar angle of each bin
  std::vector<double> phi;               ///< azimuth of each bin

  /// The layout for N rings. M_i uses floor(2N sin(theta_i) + 1e-9) so that values that are
  /// integers in exact arithmetic (N sin = 0.5 N...) are not lost to rounding.
  [[nodiscard]] static SphereBinLayout make(int rings);
  [[nodiscard]] int size() const { return int(centres.size()); }
};

class DivergenceEngine;

/// Everything divergence() needs to know about one frame. Computed by DivergenceEngine; buffers are
/// sized at the first computation and reused afterwards.
class FrameSignature {
 public:
  [[nodiscard]] DivergenceStatus status() const { return status_; }
  [[nodiscard]] bool ok() const { return status_ == DivergenceStatus::kOk; }
  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] double t_s() const { return t_s_; }
  /// Normals that were binned (pixels sampled with valid depth, no jump, non-degenerate).
  [[nodiscard]] int normal_count() const { return normal_count_; }
  /// Raw sphere histogram (sum of soft weights per bin, before smoothing).
  [[nodiscard]] std::span<const double> depth_histogram() const { return depth_hist_; }
  /// Raw grey-level counts of the whole image.
  [[nodiscard]] std::span<const std::uint32_t> intensity_counts() const { return counts_; }
  /// Smoothed, normalised distributions.
  [[nodiscard]] std::span<const double> intensity_distribution() const { return intensity_.p; }
  [[nodiscard]] std::span<const double> depth_distribution() const { return depth_.p; }
  [[nodiscard]] std::span<const double> exposure_distribution() const { return exposure_.p; }

 private:
  friend class DivergenceEngine;
  /// A smoothed distribution with what KL needs: p, log p and sum p log p.
  struct Distribution {
    std::vector<double> p;
    std::vector<double> log_p;
    double neg_entropy = 0.0;
  };

  DivergenceStatus status_ = DivergenceStatus::kNoSignature;
  MeasureSet measures_;
  int bin_count_ = 0;
  int width_ = 0;
  int height_ = 0;
  double t_s_ = 0.0;
  int normal_count_ = 0;
  std::vector<std::uint32_t> counts_;         // 256
  std::vector<std::uint32_t> window_counts_;  // windows * 256
  Distribution intensity_;
  std::vector<double> cdf_;  // 256, unsmoothed
  std::vector<Distribution> windows_;
  std::vector<double> exposure_hist_;  // 256, re-binned counts
  Distribution exposure_;
  std::vector<double> depth_hist_;
  std::vector<double> depth_scratch_;  // partial histograms of the depth pass
  Distribution depth_;
  std::vector<double> col_x_;  // (u - cx)/fx per column
  // One row's normals (not normalised) and lookup cells, compacted (see compute_depth).
  std::vector<double> row_nx_, row_ny_, row_nz_;
  std::vector<std::int32_t> row_cell_;
};

/// Computes signatures and divergences (the fast implementation).
class DivergenceEngine {
 public:
  /// Validates `options` (throws std::invalid_argument) and builds the bin layout and lookup table.
  explicit DivergenceEngine(const DivergenceOptions& options = {});

  /// Fills `out` with the signature of one frame. Allocates only when `out` is new or the image
  /// size changes. Empty depth (a source without depth) is allowed: the signature has no normals.
  [[nodiscard]] DivergenceStatus compute_signature(const Frame& frame, FrameSignature& out) const;
  [[nodiscard]] DivergenceStatus compute_signature(const IntensityImage& intensity,
                                                   const DepthImage& depth_m,
                                                   const Intrinsics& intrinsics,
                                                   double t_s,
                                                   FrameSignature& out) const;

  /// Divergence of `current` from `reference`. Never allocates.
  [[nodiscard]] Divergence divergence(const FrameSignature& current,
                                      const FrameSignature& reference) const;

  /// Adds the soft weights of one unit normal to `histogram` (size bins().size()) using the lookup
  /// table; equal to the brute-force loop over all bins up to summation order.
  void accumulate_normal(const Eigen::Vector3d& unit_normal, std::span<double> histogram) const;

  [[nodiscard]] const DivergenceOptions& options() const { return options_; }
  [[nodiscard]] const SphereBinLayout& bins() const { return layout_; }
  /// Mean number of candidate bins per lookup cell (for docs and benchmarks).
  [[nodiscard]] double mean_candidates_per_cell() const;

 private:
  void compute_intensity(const IntensityImage& intensity, FrameSignature& out) const;
  void bin_normal(double nx, double ny, double nz, double* histogram) const;
  void compute_depth(const DepthImage& depth_m, const Intrinsics& k, FrameSignature& out) const;

  DivergenceOptions options_;
  SphereBinLayout layout_;
  double cos_alpha_ = 0.0;
  double inv_one_minus_cos_alpha_ = 0.0;
  std::vector<double> centres_xyz_;             // 3 per bin, contiguous
  std::vector<std::uint32_t> cell_offsets_;     // 6 * cells^2 + 1
  std::vector<std::uint16_t> cell_candidates_;  // bin indices
  // Frame path: the first kCellLanes candidates of each cell, padded with spare bins
  // (bins + lane), and the bin centres per axis with kCellLanes zero centres for the spare bins.
  static constexpr std::uint32_t kCellLanes = 4;
  std::vector<std::uint16_t> cell_lanes_;
  std::vector<double> centre_x_, centre_y_, centre_z_;
};

}  // namespace slamadapt::runtime
