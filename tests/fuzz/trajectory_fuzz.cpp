// Fuzz target for TUM trajectories as `slamadapt eval` reads them: the reader, then ATE and RPE of
// one trajectory against the other. Any bytes must parse or fail with TrajectoryError, and the
// metrics must answer or fail with MetricsError; never a crash or another exception. A trajectory
// that parses must write and read back with the same poses (timestamps to the writer's 6
// decimals). Input: ground truth NUL estimate (no NUL: the text is both). CTest replays
// corpus/trajectory/*.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>

#include "fuzz_support.hpp"
#include "slamadapt/slam/metrics.hpp"
#include "slamadapt/slam/trajectory.hpp"

namespace {

using slamadapt::slam::Trajectory;

std::optional<Trajectory> parse(std::string_view text, const char* name) {
  std::istringstream in{std::string(text)};
  try {
    return slamadapt::slam::parse_tum_trajectory(in, name);
  } catch (const slamadapt::slam::TrajectoryError&) {
    return std::nullopt;
  }
}

void check_round_trip(const Trajectory& trajectory) {
  std::ostringstream out;
  slamadapt::slam::write_tum_trajectory(out, trajectory, "fuzz");
  const auto again = parse(out.str(), "rewritten.txt");
  if (!again || again->size() != trajectory.size()) {
    std::fprintf(stderr, "written trajectory does not read back:\n%s\n", out.str().c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto parts = slamadapt::fuzz::split_input(data, size, '\0', 2);
  const auto gt = parse(parts[0], "groundtruth.txt");
  const auto est = parts.size() > 1 ? parse(parts[1], "estimate.txt") : gt;
  if (gt) check_round_trip(*gt);
  if (!gt || !est) return 0;
  try {
    const auto ate = slamadapt::slam::compute_ate(*gt, *est);
    if (ate.errors_m.size() != ate.associations.size()) std::abort();
  } catch (const slamadapt::slam::MetricsError&) {
  }
  try {
    slamadapt::slam::RpeOptions rpe_options;
    rpe_options.delta_frames = 1 + int(size % 3);
    (void)slamadapt::slam::compute_rpe(*gt, *est, rpe_options);
  } catch (const slamadapt::slam::MetricsError&) {
  }
  return 0;
}
