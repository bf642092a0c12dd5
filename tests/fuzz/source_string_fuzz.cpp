// Fuzz target for source strings (`--source`): scheme, target and the ?key=value&... options that
// open_source parses (common keys, synthetic keys, tum/icl folders). Any string must open or fail
// with SourceError naming what was wrong, never crash or throw anything else. openni2: is left out
// (it opens devices); dds: is not registered here (the dds library is not linked). A synthetic
// source that opens small enough to render quickly must also deliver its first frame.
// CTest replays corpus/source_string/*.
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "slamadapt/runtime/sources/sources.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string uri(reinterpret_cast<const char*>(data), size);
  std::string scheme = uri.substr(0, uri.find(':'));
  for (char& c : scheme) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (scheme == "openni2") return 0;
  try {
    const auto source = slamadapt::runtime::open_source(uri, {});
    const auto& info = source->info();
    if (scheme == "synthetic" && std::int64_t(info.width) * info.height <= 160 * 120 &&
        info.frame_count.value_or(1) > 0) {
      slamadapt::Frame frame;
      const auto result = source->next(frame);
      if (result.status != slamadapt::runtime::PullStatus::kFrame) {
        std::fprintf(stderr, "%s: first pull gave no frame: %s\n", uri.c_str(),
                     result.reason.c_str());
        std::abort();
      }
    }
  } catch (const slamadapt::runtime::SourceError&) {
  }
  return 0;
}
