// The built-in pipeline's parameters: one table, from which KinfuConfig's defaults, its reading
// from and writing to a ParamSet, and kinfu_param_descriptions() are derived.
#include <cstdint>
#include <iterator>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "kinfu_config.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "slamadapt/slam/params.hpp"

namespace slamadapt::slam {
namespace {

using detail::KinfuConfig;

/// The member that holds a parameter; its type gives the parameter's type (bool -> kBool,
/// int -> kInt, double -> kReal).
using Field = std::variant<bool KinfuConfig::*, int KinfuConfig::*, double KinfuConfig::*>;

/// One parameter. Made by int_param / real_param / bool_param, which take the default in the
/// member's own type.
struct Entry {
  std::string_view name;
  Field field;
  double default_value = 0.0;  ///< a bool as 0 or 1; an int exactly
  double min = 0.0;            ///< inclusive bounds (a bool: 0 and 1)
  double max = 0.0;
  ApplyMode apply = ApplyMode::kLive;
  std::string_view unit;
  std::string_view doc;
  std::span<const std::string_view> choices;  ///< an int's only allowed values, as decimal text
};

constexpr Entry int_param(std::string_view name, int KinfuConfig::*field, int default_value,
                          int min, int max, ApplyMode apply, std::string_view unit,
                          std::string_view doc, std::span<const std::string_view> choices = {}) {
  return {name, field, double(default_value), double(min), double(max), apply, unit, doc, choices};
}

constexpr Entry real_param(std::string_view name, double KinfuConfig::*field, double default_value,
                           double min, double max, ApplyMode apply, std::string_view unit,
                           std::string_view doc) {
  return {name, field, default_value, min, max, apply, unit, doc, {}};
}

constexpr Entry bool_param(std::string_view name, bool KinfuConfig::*field, bool default_value,
                           ApplyMode apply, std::string_view doc) {
  return {name, field, default_value ? 1.0 : 0.0, 0.0, 1.0, apply, "", doc, {}};
}

constexpr std::string_view kSizeRatios[] = {"1", "2", "4", "8"};

using enum ApplyMode;
using K = KinfuConfig;

// The design space of the DSE. Order matters: it is the order of kinfu_param_descriptions() (and
// so of help texts and "known:" lists in messages).
constexpr Entry kParams[] = {
    int_param("compute_size_ratio", &K::compute_size_ratio, 2, 1, 8, kLive, "",
              "input downsampling factor before processing (640x480 / 2 = 320x240); the map is "
              "kept",
              kSizeRatios),
    int_param("volume_resolution", &K::volume_resolution, 256, 32, 512, kResample, "voxels",
              "TSDF voxels per side (memory 4 B/voxel)"),
    real_param("volume_size", &K::volume_size_m, 4.0, 0.5, 10.0, kResample, "m",
               "side of the TSDF cube; the camera starts at its centre in x/y, 1/8 in z"),
    real_param("mu", &K::mu_m, 0.04, 0.005, 0.5, kResample, "m",
               "truncation distance of the TSDF (stored distances are re-normalised)"),
    real_param("icp_threshold", &K::icp_threshold, 1e-5, 1e-9, 1e-1, kLive, "",
               "ICP stops at a level when the norm of the pose update (rad, m) is below"),
    int_param("icp_iterations_l0", &K::icp_iterations_l0, 10, 0, 50, kLive, "iterations",
              "ICP iterations at the finest pyramid level"),
    int_param("icp_iterations_l1", &K::icp_iterations_l1, 5, 0, 50, kLive, "iterations",
              "ICP iterations at the middle pyramid level (1/2 resolution)"),
    int_param("icp_iterations_l2", &K::icp_iterations_l2, 4, 0, 50, kLive, "iterations",
              "ICP iterations at the coarsest pyramid level (1/4 resolution)"),
    int_param("tracking_rate", &K::tracking_rate, 1, 1, 30, kLive, "frames",
              "track every k-th frame; the others return the last pose"),
    int_param("integration_rate", &K::integration_rate, 1, 1, 30, kLive, "frames",
              "fuse every k-th tracked frame into the TSDF"),
    real_param("depth_cutoff", &K::depth_cutoff_m, 4.0, 0.3, 10.0, kLive, "m",
               "depth beyond this is ignored (tracking and fusion)"),
    bool_param("photometric", &K::photometric, true, kLive,
               "add the photometric (intensity) term to ICP, as ElasticFusion"),
    real_param("icp_rgb_weight", &K::icp_rgb_weight, 10.0, 0.01, 10000.0, kLive, "",
               "relative weight of ICP vs RGB: cost = w * E_icp[m^2] + E_rgb[(I/255)^2] "
               "(ElasticFusion's -i)"),
    bool_param("bilateral_filter", &K::bilateral_filter, true, kLive,
               "bilateral filter of depth before ICP"),
    real_param("icp_distance_threshold", &K::icp_distance_threshold_m, 0.1, 0.01, 0.5, kLive, "m",
               "largest point distance of an ICP correspondence"),
    int_param("max_weight", &K::max_weight, 64, 1, 255, kLive, "",
              "cap of the TSDF fusion weight (lower adapts faster to change)"),
    int_param("threads", &K::threads, 0, 0, 64, kLive, "threads", "worker threads (0 = all cores)"),
    real_param("degraded_inlier_ratio", &K::degraded_inlier_ratio, 0.3, 0.0, 1.0, kLive, "",
               "below this ICP inlier ratio a frame is kDegraded (still fused)"),
    real_param("lost_inlier_ratio", &K::lost_inlier_ratio, 0.1, 0.0, 1.0, kLive, "",
               "below this ICP inlier ratio a frame is kLost (pose kept)"),
    real_param("max_pose_jump", &K::max_pose_jump_m, 0.15, 0.01, 10.0, kLive, "m",
               "a larger translation between two tracked frames is kLost"),
    real_param("max_pose_jump_deg", &K::max_pose_jump_deg, 20.0, 0.5, 180.0, kLive, "deg",
               "a larger rotation between two tracked frames is kLost"),
    int_param("lost_frames_before_restart", &K::lost_frames_before_restart, 5, 1, 10000, kLive,
              "frames",
              "after this many kLost frames in a row, a new map starts at the last good pose"),
    bool_param("volume_shift", &K::volume_shift, true, kLive,
               "the volume follows the camera: when the point 3/8 of volume_size ahead of the "
               "camera is more than 1/8 of it from the volume's centre, the TSDF shifts by whole "
               "voxels to centre it (as Kintinuous); what leaves is forgotten"),
};

/// Checked at compile time: names are unique, defaults lie in their range (and among the
/// choices), bounds are ordered.
consteval bool table_is_consistent() {
  for (std::size_t i = 0; i < std::size(kParams); ++i) {
    const Entry& e = kParams[i];
    if (e.name.empty() || !(e.min <= e.default_value && e.default_value <= e.max)) return false;
    if (!e.choices.empty()) {
      bool listed = false;
      for (const std::string_view c : e.choices) {
        int v = 0;
        for (const char digit : c) v = 10 * v + (digit - '0');
        listed = listed || double(v) == e.default_value;
      }
      if (!listed) return false;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (kParams[j].name == e.name) return false;
    }
  }
  return true;
}
static_assert(table_is_consistent(), "kinfu parameter table: duplicate name or bad default");

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
// C++20 deduces this for aggregates; clang 14 (the fuzz build) does not yet.
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace

namespace detail {

KinfuConfig KinfuConfig::defaults() {
  KinfuConfig c;
  for (const Entry& e : kParams) {
    std::visit(Overloaded{[&](bool K::*f) { c.*f = e.default_value != 0.0; },
                          [&](int K::*f) { c.*f = int(e.default_value); },
                          [&](double K::*f) { c.*f = e.default_value; }},
               e.field);
  }
  return c;
}

KinfuConfig KinfuConfig::from(const ParamSet& params) {
  KinfuConfig c;
  for (const Entry& e : kParams) {
    const std::string name(e.name);
    std::visit(Overloaded{[&](bool K::*f) { c.*f = get_bool(params, name); },
                          [&](int K::*f) { c.*f = int(get_int(params, name)); },
                          [&](double K::*f) { c.*f = get_real(params, name); }},
               e.field);
  }
  return c;
}

ParamSet KinfuConfig::to_params() const {
  ParamSet set;
  for (const Entry& e : kParams) {
    std::visit(Overloaded{[&](bool K::*f) { set[std::string(e.name)] = this->*f; },
                          [&](int K::*f) { set[std::string(e.name)] = std::int64_t{this->*f}; },
                          [&](double K::*f) { set[std::string(e.name)] = this->*f; }},
               e.field);
  }
  return set;
}

}  // namespace detail

std::vector<ParamDescription> kinfu_param_descriptions() {
  std::vector<ParamDescription> out;
  out.reserve(std::size(kParams));
  for (const Entry& e : kParams) {
    ParamDescription d;
    d.name = e.name;
    d.min = e.min;
    d.max = e.max;
    for (const std::string_view c : e.choices) d.choices.emplace_back(c);
    d.apply = e.apply;
    d.unit = e.unit;
    d.doc = e.doc;
    std::visit(Overloaded{[&](bool K::*) {
                            d.type = ParamType::kBool;
                            d.default_value = e.default_value != 0.0;
                          },
                          [&](int K::*) {
                            d.type = ParamType::kInt;
                            d.default_value = std::int64_t(e.default_value);
                          },
                          [&](double K::*) {
                            d.type = ParamType::kReal;
                            d.default_value = e.default_value;
                          }},
               e.field);
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace slamadapt::slam
