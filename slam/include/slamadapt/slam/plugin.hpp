// External SLAM systems as plugins: a shared library with the C ABI of plugin_abi.h, loaded at run
// time and driven through the ordinary slam::Pipeline interface.
//
// `PluginPipeline::load(path)` dlopens the library, finds `slamadapt_plugin_entry`, checks the ABI
// version and the table, creates one instance and reads its parameter descriptions. Loading fails
// with PluginError naming the file and what is wrong: the file does not exist, dlopen's reason
// (missing dependency, not a shared object), the entry symbol is missing, the ABI version differs,
// a mandatory function is NULL, or a parameter description is malformed.
//
// After loading, the wrapper behaves like any pipeline: parameters are validated on the host side
// against the plugin's descriptions (ParamError names the parameter and its range) before the
// plugin sees them, apply_params() reports which names changed and the costliest apply mode among
// them, and process() converts the frame to plain arrays without copying or allocating.
// The library stays loaded while any instance made from it lives.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::slam {

/// Thrown when a plugin cannot be loaded or a plugin call fails; the message names the library.
class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class PluginPipeline final : public Pipeline {
 public:
  /// Loads the plugin at `library_path` and creates one instance. Throws PluginError.
  [[nodiscard]] static std::unique_ptr<PluginPipeline> load(const std::string& library_path);

  ~PluginPipeline() override;
  PluginPipeline(const PluginPipeline&) = delete;
  PluginPipeline& operator=(const PluginPipeline&) = delete;

  /// The plugin's own name (slamadapt_plugin_api::name).
  [[nodiscard]] std::string name() const override;
  /// One line from the plugin (slamadapt_plugin_api::description).
  [[nodiscard]] std::string description() const;
  [[nodiscard]] const std::string& library_path() const;

  [[nodiscard]] std::vector<ParamDescription> describe_params() const override;
  /// Throws ParamError for a bad parameter, PluginError when the plugin refuses to start.
  void start(const ParamSet& params, const Eigen::Isometry3d& T_world_cam0) override;
  /// Before start(), or after the plugin reported a broken instance, returns kLost with a note.
  /// Throws PluginError when the plugin's process() fails (non-zero: the instance is broken until
  /// start() again). A non-finite pose comes back as it is, kLost, with a note.
  [[nodiscard]] TrackResult process(const Frame& frame) override;
  ApplyResult apply_params(const ParamSet& params) override;
  [[nodiscard]] ParamSet params() const override;
  /// 0 when the plugin has no render function.
  double render(const Eigen::Isometry3d& T_world_cam, const Intrinsics& intrinsics,
                IntensityImage& intensity, DepthImage& depth_m) const override;
  /// Throws std::runtime_error when the plugin has no export function or the export fails.
  void export_map(const std::string& ply_path) const override;

 private:
  struct Impl;
  explicit PluginPipeline(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// `PluginPipeline::load(library_path)` as a Pipeline (what the factory's "plugin:" entry calls).
[[nodiscard]] std::unique_ptr<Pipeline> load_plugin_pipeline(const std::string& library_path);

}  // namespace slamadapt::slam
