// `slamadapt run --cpu-affinity gate=A,slam=B --threads N`: the run's named threads are on their
// side's CPUs (read from /proc while it runs), summary.json records the spec and the peak RSS, and
// a CPU the process may not use is refused by name before anything runs (bad specs and thread
// counts: cli_grammar_test).
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "slamadapt/base/threads.hpp"
#include "spawn_program.hpp"
#include "thread_cpus.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

/// Thread name -> Cpus_allowed_list for every thread of `pid` (later names win); the main thread
/// (tid = pid) as "main", whatever its name.
std::map<std::string, std::string> thread_cpus(pid_t pid) {
  std::map<std::string, std::string> out;
  for (const auto& t : slamadapt::test::thread_cpus_of(std::to_string(pid))) {
    out[t.tid == std::to_string(pid) ? "main" : t.name] = t.cpus;
  }
  return out;
}

TEST(RunThreads, EachSidesThreadsRunOnItsCpusAndTheSummarySaysSo) {
  const std::vector<int> cpus = slamadapt::process_cpus();
  if (cpus.size() < 2) GTEST_SKIP() << "needs 2 CPUs";
  const std::string gate = std::to_string(cpus.front()), slam = std::to_string(cpus.back());
  const fs::path dir = slamadapt::test::scratch_dir("pinned");
  const fs::path out = dir / "out";
  const pid_t pid = slamadapt::test::spawn_program(
      kProgram,
      {"run", "--source", "synthetic:handheld?width=64&frames=3000", "--profiles", "none", "--set",
       "volume_resolution=32", "--threads", "1", "--cpu-affinity", "gate=" + gate + ",slam=" + slam,
       "--realtime", "--quiet", "--no-plot", "--out", out.string()},
      dir);
  ASSERT_GT(pid, 0);
  std::map<std::string, std::string> seen;
  ASSERT_TRUE(slamadapt::test::wait_until(
      [&] {
        seen = thread_cpus(pid);
        return seen.count("sa-slam") && seen.count("sa-gate") && seen.count("sa-notify") &&
               seen.count("sa-watchdog");
      },
      60s))
      << slamadapt::test::slurp(dir / "stderr.txt");
  EXPECT_EQ(seen["sa-slam"], slam);
  EXPECT_EQ(seen["sa-watchdog"], slam);
  EXPECT_EQ(seen["sa-gate"], gate);
  EXPECT_EQ(seen["sa-notify"], gate);
  EXPECT_EQ(seen["main"], gate) << "the main thread (it reads the source) is on the gate side";
  kill(pid, SIGINT);
  ASSERT_EQ(slamadapt::test::wait_exit_within(pid, 60s), 0) << slamadapt::test::slurp(dir / "stderr.txt");
  const auto summary = nlohmann::json::parse(slamadapt::test::slurp(out / "summary.json"));
  EXPECT_EQ(summary.at("cpu_affinity"), "gate=" + gate + ",slam=" + slam);
  EXPECT_GT(summary.at("memory").at("peak_rss_mb").get<double>(), 1.0);
}

TEST(RunThreads, ACpuTheProcessMayNotUseIsRefusedByName) {
  const fs::path dir = slamadapt::test::scratch_dir("refused");
  const int rc = slamadapt::test::wait_exit(slamadapt::test::spawn_program(
      kProgram, {"run", "--source", "synthetic:handheld?frames=4", "--cpu-affinity", "gate=0,slam=1000",
                 "--quiet", "--out", (dir / "out").string()},
      dir));
  EXPECT_NE(rc, 0);
  const std::string err = slamadapt::test::slurp(dir / "stderr.txt");
  EXPECT_NE(err.find("slam CPU 1000 is not one this process may run on"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));
}

}  // namespace
