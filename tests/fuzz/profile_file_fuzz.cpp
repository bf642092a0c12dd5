// Fuzz target for the profile file parser: any bytes must give diagnostics, never a crash, a hang
// or an exception; a text that loads must write and re-load to the same file (round trip).
// CTest replays corpus/profile_file/* (valid files, broken files, garbage).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "slamadapt/profiles/profile_file.hpp"

namespace {

const slamadapt::profiles::PipelineInfo& pipeline() {
  static const slamadapt::profiles::PipelineInfo info = [] {
    slamadapt::profiles::PipelineInfo p;
    p.name = "kinfu";
    slamadapt::slam::ParamDescription d;
    d.name = "icp_iterations";
    d.type = slamadapt::slam::ParamType::kInt;
    d.min = 1;
    d.max = 20;
    d.default_value = std::int64_t{6};
    p.params.push_back(d);
    d.name = "voxel_size_m";
    d.type = slamadapt::slam::ParamType::kReal;
    d.min = 0.005;
    d.max = 0.1;
    d.default_value = 0.02;
    p.params.push_back(d);
    d.name = "mode";
    d.type = slamadapt::slam::ParamType::kChoice;
    d.choices = {"fast", "accurate"};
    d.default_value = std::string("fast");
    p.params.push_back(d);
    return p;
  }();
  return info;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  using slamadapt::profiles::parse_profile_text;
  for (const slamadapt::profiles::PipelineInfo* info : {static_cast<decltype(&pipeline())>(nullptr),
                                                        &pipeline()}) {
    const auto result = parse_profile_text(text, "fuzz.yaml", info);
    if (result.ok() != (result.error_count() == 0)) std::abort();
    if (!result.ok()) continue;
    const std::string written = slamadapt::profiles::write_profile_text(*result.file);
    const auto again = parse_profile_text(written, "rewritten.yaml", info);
    if (!again.ok() || !(*again.file == *result.file)) {
      std::fprintf(stderr, "round trip failed:\n%s\n%s\n", written.c_str(), again.report().c_str());
      std::abort();
    }
  }
  return 0;
}
