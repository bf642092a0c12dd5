#include "slamadapt/slam/factory.hpp"

#include <map>
#include <mutex>

#include "slamadapt/slam/kinfu.hpp"

namespace slamadapt::slam {
namespace {

struct Registered {
  PipelineFactory factory;
  std::string doc;
};

struct Registry {
  std::mutex mutex;
  std::map<std::string, Registered, std::less<>> entries;

  Registry() {
    entries["kinfu"] = {[](std::string_view) { return make_kinfu_pipeline(); },
                        "built-in KinectFusion-style dense RGB-D SLAM (CPU, TSDF, ICP + RGB)"};
  }
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void register_pipeline(const std::string& name, PipelineFactory factory, std::string doc) {
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  r.entries[name] = {std::move(factory), std::move(doc)};
}

std::unique_ptr<Pipeline> make_pipeline(std::string_view name) {
  auto& r = registry();
  PipelineFactory factory;
  std::string argument;
  {
    std::lock_guard lock(r.mutex);
    if (auto it = r.entries.find(name); it != r.entries.end()) {
      factory = it->second.factory;
    } else if (const auto colon = name.find(':'); colon != std::string_view::npos) {
      if (auto pit = r.entries.find(name.substr(0, colon + 1)); pit != r.entries.end()) {
        factory = pit->second.factory;
        argument = std::string(name.substr(colon + 1));
      }
    }
    if (!factory) {
      std::string known;
      for (const auto& [n, e] : r.entries) {
        if (!known.empty()) known += ", ";
        known += n;
      }
      throw UnknownPipelineError("unknown SLAM pipeline '" + std::string(name) + "' (known: " +
                                 known + "; a name ending in ':' takes an argument)");
    }
  }
  return factory(argument);
}

std::vector<PipelineEntry> registered_pipelines() {
  auto& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<PipelineEntry> out;
  for (const auto& [n, e] : r.entries) out.push_back({n, e.doc});
  return out;
}

}  // namespace slamadapt::slam
