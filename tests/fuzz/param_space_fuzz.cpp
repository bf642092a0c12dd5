// Fuzz target: parameter-space files (outside input) must parse or fail with DseError, never crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/slam/kinfu.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto descriptions = slamadapt::slam::kinfu_param_descriptions();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto space = slamadapt::profiles::parse_param_space(text, "fuzz.yaml", descriptions, "kinfu");
    // A space that parses must also sample without trouble.
    const slamadapt::profiles::Sampler sampler(space, {});
    for (std::int64_t id = 0; id < 8; ++id) (void)sampler.propose(id, 8, {});
  } catch (const slamadapt::profiles::DseError&) {
  }
  return 0;
}
