// README "Use it as a library" is a program that runs: examples/use_as_library (a camera callback,
// a profile file applied, DDS attached on loopback, the run's outputs) is started as a user would,
// a plain DDS reader hears its state, and README's code is the example's, line for line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

#include "dds_test_util.hpp"
#include "slamadapt/runtime/dds/dds_clients.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;
constexpr int kDomain = 172;  // this file's own domain

/// The lines between the "README begin" and "README end" markers (README: inside ```cpp).
std::string snippet(const fs::path& file, const std::string& begin, const std::string& end) {
  std::ifstream in(file);
  std::string line, out;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.find(end) != std::string::npos && inside) break;
    if (inside) out += line + "\n";
    if (line.find(begin) != std::string::npos) inside = true;
  }
  return out;
}

TEST(UseAsLibrary, TheReadmeProgramRunsAndWritesWhatRunWrites) {
  const fs::path dir = slamadapt::test::scratch_dir("run");
  setenv("CYCLONEDDS_URI", ("file://" + slamadapt::test::dds_loopback_file()).c_str(), 1);
  slamadapt::runtime::DdsMonitorOptions mo;
  mo.dds = slamadapt::test::loopback_options(kDomain);
  mo.state = true;
  slamadapt::runtime::DdsMonitor monitor(mo);
  int states = 0;
  monitor.on_state([&](const slamadapt::runtime::RuntimeState&) { ++states; });
  const std::string file =
      std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-synthetic-alternating.yaml";
  const pid_t pid = slamadapt::test::spawn_program(
      std::string(SLAMADAPT_BINARY_DIR) + "/examples/example_use_as_library",
      {file, (dir / "out").string(), std::to_string(kDomain)}, dir);
  int code = -1;
  ASSERT_TRUE(slamadapt::test::wait_until(
      [&] {
        monitor.poll(std::chrono::milliseconds(50));
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) != pid) return false;
        code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return true;
      },
      std::chrono::minutes(3)));
  unsetenv("CYCLONEDDS_URI");
  ASSERT_EQ(code, 0) << slamadapt::test::slurp(dir / "stderr.txt");
  EXPECT_GT(states, 0) << "no state sample heard on DDS";
  for (const char* f : {"trajectory.txt", "frames.csv", "events.jsonl", "summary.json", "plot.png"}) {
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
  }
  const auto summary = nlohmann::json::parse(slamadapt::test::slurp(dir / "out" / "summary.json"));
  EXPECT_GT(summary.at("frames").at("processed").get<int>(), 0);
  EXPECT_EQ(summary.at("source").get<std::string>(), "camera");
  // The file's divergence definition was applied (its measure, not the library's default).
  EXPECT_EQ(summary.at("divergence").get<std::string>().rfind("align/", 0), 0u) << summary.dump();

  const std::string code_in_example =
      snippet(fs::path(SLAMADAPT_SOURCE_DIR) / "examples/use_as_library.cpp", "README begin", "README end");
  const std::string code_in_readme =
      snippet(fs::path(SLAMADAPT_SOURCE_DIR) / "README.md", "<!-- use_as_library begin -->",
              "<!-- use_as_library end -->");
  ASSERT_FALSE(code_in_example.empty());
  EXPECT_NE(code_in_readme.find(code_in_example), std::string::npos)
      << "README's library section is not examples/use_as_library.cpp's code:\n" << code_in_example;
}

}  // namespace
