// The library path against the program: examples/run_with_profiles (load_profiles, resolve_run,
// Runtime, RunReport) and `slamadapt run` on the same profile file and source must keep the same
// frames, switch at the same frames and end on the same profile. Both write frames.csv; the rows are
// compared in order on the columns that say what was decided (timings differ from run to run).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "slamadapt/runtime/report/run_traces.hpp"
#include "spawn_program.hpp"

namespace slamadapt::test {

inline void expect_library_path_equals_cli(const std::string& profiles, const std::string& source,
                                           const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const std::string cli = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";
  const std::string example = std::string(SLAMADAPT_BINARY_DIR) + "/examples/example_run_with_profiles";
  fs::create_directories(dir / "cli");
  fs::create_directories(dir / "lib");
  ASSERT_EQ(wait_exit(spawn_program(cli, {"run", "--source", source, "--profiles", profiles, "--quiet",
                                          "--no-plot", "-o", (dir / "cli").string()},
                                    dir / "cli")),
            0)
      << slurp(dir / "cli" / "stderr.txt");
  ASSERT_EQ(wait_exit(spawn_program(example, {profiles, source, (dir / "lib").string()}, dir / "lib")), 0)
      << slurp(dir / "lib" / "stderr.txt");
  const auto a = runtime::read_frame_rows((dir / "cli" / "frames.csv").string());
  const auto b = runtime::read_frame_rows((dir / "lib" / "frames.csv").string());
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 0u);
  std::size_t kept = 0, differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool same = a[i].t_s == b[i].t_s && a[i].decision == b[i].decision &&
                      a[i].reason == b[i].reason && a[i].profile == b[i].profile;
    if (!same && differing++ < 5) {
      ADD_FAILURE() << "row " << i << " t " << a[i].t_s << ": cli " << a[i].decision << "/"
                    << a[i].reason << "/" << a[i].profile << ", library " << b[i].decision << "/"
                    << b[i].reason << "/" << b[i].profile;
    }
    kept += a[i].processed();
  }
  EXPECT_EQ(differing, 0u) << "of " << a.size() << " rows";
  EXPECT_GT(kept, 0u);
  EXPECT_EQ(a.back().profile, b.back().profile);
}

}  // namespace slamadapt::test
