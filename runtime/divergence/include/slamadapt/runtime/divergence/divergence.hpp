// Information divergence between RGB-D frames: how much new information a frame carries relative
// to a reference frame (Saeedi et al., ICRA 2017, eq. 5-10), plus the variants real data needs.
// Measures (Measure; unit on each): KL(current || reference) in nats (intensity, depth, windowed,
// exposure-normalised), intensity EMD in grey levels, and motion-aware measures on one shared
// low-resolution level (photometric residual in grey levels, geometric residual as relative depth,
// expected flow of a MotionHint and coarse alignment in full-resolution pixels).
// Frame path: a DivergenceEngine is immutable after construction (one engine may serve several
// threads); it computes a FrameSignature once per frame into the signature's own buffers. Keep the
// reference's signature while it is the reference; std::swap signatures (no allocation) when the
// current frame becomes it. After the first frame of a given size neither call allocates; failures
// are values (DivergenceStatus), never exceptions. The brute-force test oracle is
// divergence_exact.hpp. Method and measurements: docs/divergence.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/base/frame.hpp"

namespace slamadapt::runtime {

/// One selectable divergence measure. Names (to_string / parse_measure) are for configs and the
/// CLI.
enum class Measure : std::uint8_t {
  kIntensityKl = 0,          ///< "intensity_kl": eq. 5, nats
  kDepthKl = 1,              ///< "depth_kl": eq. 6-10, nats
  kIntensityEmd = 2,         ///< "emd": grey levels
  kIntensityWindowedKl = 3,  ///< "windowed": mean per-window KL, nats
  kIntensityExposureKl = 4,  ///< "exposure": KL of exposure-normalised histograms, nats
  kPhotometric = 5,          ///< "photometric": gain/offset-fitted grey residual, grey levels
  kGeometric = 6,            ///< "geometric": mean relative depth change (dimensionless)
  kFlow = 7,                 ///< "flow": expected optical flow of a MotionHint, full-res pixels
  kAlign = 8,                ///< "align": flow of the coarse alignment's estimate, full-res pixels
};
inline constexpr int kMeasureCount = 9;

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
  /// Any of the grey-level histogram measures (intensity KL, EMD, windowed, exposure).
  [[nodiscard]] bool any_histogram() const {
    return (bits &
            ((1u << unsigned(Measure::kIntensityKl)) | (1u << unsigned(Measure::kIntensityEmd)) |
             (1u << unsigned(Measure::kIntensityWindowedKl)) |
             (1u << unsigned(Measure::kIntensityExposureKl)))) != 0;
  }
  /// Any of the measures on the shared low-resolution level (photometric, geometric, flow, align).
  [[nodiscard]] bool any_motion() const {
    return (bits &
            ((1u << unsigned(Measure::kPhotometric)) | (1u << unsigned(Measure::kGeometric)) |
             (1u << unsigned(Measure::kFlow)) | (1u << unsigned(Measure::kAlign)))) != 0;
  }
  /// The measures in both sets.
  [[nodiscard]] friend MeasureSet operator&(MeasureSet a, MeasureSet b) {
    a.bits &= b.bits;
    return a;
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
  /// The default keeps delta_D within its 1 ms budget at 640x480 (docs/BENCHMARKS.md; its effect
  /// on delta_D: docs/divergence.md). The exact reference uses the same sampling.
  int normal_stride_px = 4;
  /// Depth KL is reported (depth_valid) only when both frames have at least this many normals.
  int min_valid_normals = 50;
  /// Resolution (cells per cube face edge) of the direction -> candidate-bins lookup of the fast
  /// path. Affects speed only, never the result. 4..512.
  int lookup_cells_per_face = 64;
  /// On x86-64 CPUs with AVX2, compute normals 4 at a time with AVX2 instead of 2 at a time with
  /// the baseline instruction set, and the low-res level's depth means 8 floats at a time instead
  /// of 4 (chosen at run time). Affects speed only, never the result (bitwise; tested). false
  /// forces the baseline everywhere.
  bool use_avx2 = true;

  // --- motion measures (photometric, geometric, flow, align) ---
  /// Block size of the shared low-resolution level: floor(W/f) x floor(H/f) block means (640x480 ->
  /// 80x60 at the default 8; pixels beyond the last whole block are not used). 1..64.
  int lowres_factor = 8;
  /// A low-res pixel is left out of the photometric fit when its block mean in either frame is
  /// within this many grey levels of 0 or 255: a clipped pixel does not follow a gain change.
  /// Grey levels, in [0, 64).
  double photometric_saturation_margin = 5.0;
  /// The fitted photometric gain a is clamped to [1/g, g] (g >= 1): a flat or unrelated reference
  /// must not explain the current image away with a ~ 0.
  double photometric_max_gain = 4.0;
  /// A low-res pixel counts as "moved" (geometric) when |z_cur - z_ref| > this * z_ref. > 0.
  double geometric_moved_threshold = 0.05;
  /// Photometric and geometric need at least this many low-res pixels valid in both frames, align
  /// at least this many reference pixels with depth and texture at its finest level; otherwise the
  /// measure is left out of Divergence::computed. >= 1.
  int motion_min_valid_pixels = 50;
  /// Coarse alignment: at most this many Gauss-Newton iterations per pyramid level (a level stops
  /// earlier when a step is below 1e-4 rad and 1e-4 of the mean depth). 1..50.
  int align_iterations = 6;
  /// Coarse alignment level: true = the low-res level halved by 2x2 block means (40x30 at VGA),
  /// false = the low-res level itself (80x60: ~4x the cost, docs/divergence.md).
  bool align_half_resolution = true;
  /// Levels of the alignment's pyramid, each half the one before (3: 10x7, 20x15, then 40x30 at
  /// VGA). The coarser levels, which estimate the rotation only, widen the motion it recovers
  /// (docs/divergence.md). 1..3.
  int align_pyramid_levels = 3;

  /// alpha as used (resolves the 0 default).
  [[nodiscard]] double influence_angle() const;
  /// Throws std::invalid_argument naming every broken field and the rule it broke.
  void validate() const;
};

/// What the engine may know about the motion since the reference frame (for the flow measure, and
/// as the starting point of the coarse alignment). Empty: flow is not computed, align starts at the
/// identity.
struct MotionHint {
  /// Pose of the current camera in the reference camera's frame (SLAM's constant-velocity
  /// prediction): a point P_ref maps to P_cur = T_ref_cur^-1 P_ref. Takes precedence over the rate.
  std::optional<Eigen::Isometry3d> T_ref_cur;
  /// Angular rate of the camera (a gyro's reading rotated into the camera frame), rad/s, taken as
  /// constant over dt: T_ref_cur = (exp([w] dt), 0), a rotation only.
  std::optional<Eigen::Vector3d> angular_rate_rad_s;
  /// Seconds over which the rate acts; <= 0 means current.t_s() - reference.t_s().
  double dt_s = 0.0;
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

  // Motion measures: each is in `computed` only when it holds a value (requested, and flow: a
  // MotionHint was given; photometric, geometric, align: enough valid pixels).
  double photometric = 0.0;         ///< mean |cur - (a ref + b)| at the low-res level, grey levels
  double photometric_gain = 1.0;    ///< a of the fit
  double photometric_offset = 0.0;  ///< b of the fit, grey levels
  double geometric = 0.0;           ///< mean |z_cur - z_ref| / z_ref at the low-res level (>= 0)
  double geometric_moved_fraction = 0.0;  ///< share of pixels with a change > threshold, [0, 1]
  double flow = 0.0;                      ///< mean expected flow of the hint, full-res pixels
  double align = 0.0;  ///< mean expected flow of align_T_ref_cur, full-res pixels
  /// The coarse alignment's estimate of the current camera's pose in the reference frame
  /// (identity when align was not computed).
  Eigen::Isometry3d align_T_ref_cur = Eigen::Isometry3d::Identity();
  int align_iterations = 0;  ///< Gauss-Newton iterations run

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

/// The shared low-resolution level of one frame (computed only when a motion measure is
/// requested). Pixel (i, j) is the mean of full-resolution pixels [i f, i f + f) x [j f, j f + f),
/// f = factor, so its centre sits at full-resolution ((i + 0.5) f - 0.5, (j + 0.5) f - 0.5) and its
/// intrinsics are the full-resolution ones scaled by 1/f (Intrinsics::scaled).
struct LowResLevel {
  int width = 0;            ///< floor(W / f)
  int height = 0;           ///< floor(H / f)
  int factor = 0;           ///< f
  Intrinsics intrinsics;    ///< of this level
  std::vector<float> grey;  ///< block means, grey levels, row-major
  /// Mean of the block's valid depth samples where at least half of them are valid, else 0; m.
  std::vector<float> depth_m;
  /// 1 / depth_m, 0 where there is no depth (a point at infinity for the flow measures); 1/m.
  std::vector<float> inverse_depth;
  int depth_count = 0;     ///< pixels with depth
  double grey_mean = 0.0;  ///< mean of `grey`, grey levels
  double grey_std = 0.0;   ///< standard deviation of `grey`, grey levels
};

namespace detail {
/// The coarse alignment's view of a frame at its level (internal; see coarse_align.cpp). As the
/// current frame it offers its exposure-normalised grey image; as the reference, the points with
/// depth and texture, with the Jacobians and Hessian of the inverse-compositional formulation.
struct AlignLevel {
  int width = 0;
  int height = 0;
  Intrinsics intrinsics;
  std::vector<float> grey;     ///< (g - grey_mean) / grey_std, row-major
  std::vector<float> depth_m;  ///< block means of the low-res depth (0: none), row-major
  int points = 0;  ///< selected reference pixels; the arrays below hold `points` entries
  /// The pixel's point in the camera frame as ray (x, y, 1) and inverse depth rho (P = ray / rho),
  /// and its pixel coordinates: with these, the identity warp is exact in float.
  std::vector<float> ray_x, ray_y, rho, u, v;
  std::vector<float> value;     ///< normalised grey at the pixel
  std::vector<float> jacobian;  ///< 6 per point: d residual / d (translation, rotation)
  /// Sum of J^T J over all points (row-major 6 x 6).
  std::array<double, 36> hessian{};
  double mean_depth_m = 0.0;
};
}  // namespace detail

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
  /// The shared low-resolution level (empty unless a motion measure is requested).
  [[nodiscard]] const LowResLevel& low_res() const { return low_res_; }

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
  // Motion measures: the low-res level, the alignment's pyramid and the grey block sums' scratch.
  LowResLevel low_res_;
  std::vector<detail::AlignLevel> align_;  // finest first
  std::vector<std::uint16_t> grey_columns_;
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

  /// Divergence of `current` from `reference`. Never allocates. Without a hint the flow measure is
  /// not computed and the coarse alignment starts at the identity.
  [[nodiscard]] Divergence divergence(const FrameSignature& current,
                                      const FrameSignature& reference) const;
  /// The same with what is known of the motion since the reference (flow; align's start).
  [[nodiscard]] Divergence divergence(const FrameSignature& current,
                                      const FrameSignature& reference,
                                      const MotionHint& hint) const;
  /// The same for the engine's measures that are also in `only` (a caller that compares a frame
  /// with two references and needs different measures from each does each measure once).
  [[nodiscard]] Divergence divergence(const FrameSignature& current,
                                      const FrameSignature& reference,
                                      const MotionHint& hint,
                                      MeasureSet only) const;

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
  void build_sphere_lookup();
  void motion_divergence(const FrameSignature& c,
                         const FrameSignature& r,
                         const MotionHint& hint,
                         MeasureSet m,
                         Divergence& d) const;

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
