// Synthetic scene source (renderer lands in the next commit).
#include "source_factories.hpp"

namespace slamadapt::runtime::detail {

std::unique_ptr<FrameSource> open_synthetic(const std::string& uri, const std::string&, QueryParams&,
                                            const SourceOptions&) {
  throw SourceError(uri + ": the synthetic renderer is not built yet");
}

}  // namespace slamadapt::runtime::detail
