// Creating SLAM pipelines by name: `make_pipeline("kinfu")`, `make_pipeline("plugin:/path/lib.so")`.
//
// A name is either an exact registered name ("kinfu") or `PREFIX:ARGUMENT`, where the factory
// registered for "PREFIX:" gets ARGUMENT (e.g. the plugin loader registers "plugin:" and receives
// the library path). The built-in pipeline is always registered. Registration is meant for start-up
// (static initialisers or main); lookups are thread-safe.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "slamadapt/slam/pipeline.hpp"

namespace slamadapt::slam {

/// Thrown by make_pipeline for a name nothing is registered for (the message lists what is).
class UnknownPipelineError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Makes a pipeline; receives the part of the name after the prefix ("" for exact names).
using PipelineFactory = std::function<std::unique_ptr<Pipeline>(std::string_view argument)>;

/// Registers `factory` for `name`: an exact name ("kinfu") or a prefix ending in ':' ("plugin:").
/// A later registration of the same name replaces the earlier one.
void register_pipeline(const std::string& name, PipelineFactory factory, std::string doc = {});

/// Creates the pipeline named `name`. Throws UnknownPipelineError; a factory may throw its own
/// errors (e.g. a plugin that cannot be loaded).
[[nodiscard]] std::unique_ptr<Pipeline> make_pipeline(std::string_view name);

struct PipelineEntry {
  std::string name;  ///< "kinfu" or "plugin:"
  std::string doc;   ///< one line
};
/// Everything registered, sorted by name (for --help and error messages).
[[nodiscard]] std::vector<PipelineEntry> registered_pipelines();

/// The built-in pipeline's name.
inline constexpr std::string_view kDefaultPipeline = "kinfu";

}  // namespace slamadapt::slam
