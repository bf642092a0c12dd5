// OpenNI2 live camera / .oni playback source (implementation follows).
#include "source_factories.hpp"

namespace slamadapt::runtime::detail {

std::unique_ptr<FrameSource> open_openni2(const std::string& uri, const std::string&, const SourceOptions&) {
  throw SourceError(uri + ": OpenNI2 support is not built yet");
}

}  // namespace slamadapt::runtime::detail
