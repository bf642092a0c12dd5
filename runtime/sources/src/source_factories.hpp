// Internal: the factories open_source dispatches to, and the query-string type they share.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "slamadapt/runtime/sources/sources.hpp"

namespace slamadapt::runtime::detail {

/// Keys of the `?key=value&...` part that are specific to a scheme (common keys are already
/// applied to SourceOptions and removed). A factory erases the keys it uses; any left is an error.
using QueryParams = std::map<std::string, std::string>;

enum class DatasetKind { kTum, kIclNuim };

std::unique_ptr<FrameSource> open_tum_folder(const std::string& uri,
                                             const std::filesystem::path& folder,
                                             DatasetKind kind,
                                             const SourceOptions& options);

std::unique_ptr<FrameSource> open_synthetic(const std::string& uri,
                                            const std::string& preset,
                                            QueryParams& params,
                                            const SourceOptions& options);

std::unique_ptr<FrameSource> open_openni2(const std::string& uri,
                                          const std::string& target,
                                          const SourceOptions& options);

/// `concat:SRC1,SRC2,...` (`list` is what follows "concat:"); see concat_source.cpp.
std::unique_ptr<FrameSource> open_concat(const std::string& uri,
                                         const std::string& list,
                                         const SourceOptions& options);

/// `loop:SRC` (`part` is what follows "loop:"); see loop_source.cpp.
std::unique_ptr<FrameSource> open_loop(const std::string& uri,
                                       const std::string& part,
                                       const SourceOptions& options);

}  // namespace slamadapt::runtime::detail
