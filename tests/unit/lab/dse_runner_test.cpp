// Running DSE samples: what one sample measures, failures recorded (not dropped), resume, and the
// command line (worker processes, bad input rejected before any work).
#include "slamadapt/runtime/lab/dse_runner.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/slam/kinfu.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

constexpr const char* kUri = "synthetic:handheld?frames=12&width=160&height=120&seed=2";

const char* kTinySpace = R"(format: slamadapt-space/1
pipeline: kinfu
params:
  icp_iterations_l0: {min: 2, max: 6}
  compute_size_ratio: {choices: [1, 2]}
fixed:
  volume_resolution: 64
  threads: 1
keep_every: [1, 3]
)";

const LoadedStream& stream() {
  static const LoadedStream s = load_stream(kUri);
  return s;
}

profiles::ParamSpace tiny_space() {
  return profiles::parse_param_space(kTinySpace, "tiny.yaml", slam::kinfu_param_descriptions(),
                                     "kinfu");
}

TEST(DseRunner, SampleMeasuresObjectivesAndTheDroppedStreamsDivergence) {
  const profiles::Sampler sampler(tiny_space(), {});
  const profiles::SamplePoint point = sampler.propose(1, 4, {});  // default params, keep 1 in 3
  ASSERT_EQ(point.keep_every, 3);
  const profiles::SampleRecord r = run_sample(stream(), point, {});
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.frames_in, 12);
  EXPECT_EQ(r.frames_processed, 4);  // frames 0, 3, 6, 9
  EXPECT_TRUE(std::isfinite(r.ate_m));
  EXPECT_GE(r.ate_m, 0.0);
  EXPECT_GT(r.time_per_frame_ms, 0.0);
  EXPECT_NEAR(r.time_per_input_frame_ms, r.time_per_frame_ms * 4.0 / 12.0, 1e-9);
  EXPECT_GT(r.cpu_s, 0.0);
  EXPECT_NEAR(r.energy_j_per_frame, r.cpu_s * 2.0 / 12.0, 1e-12);
  ASSERT_EQ(r.divergence.count("intensity_kl"), 1u);
  EXPECT_EQ(r.divergence.at("intensity_kl").count, 3u);  // 3 consecutive kept pairs
  EXPECT_EQ(r.divergence.size(), 5u);
}

TEST(DseRunner, DivergenceOfTheStreamGrowsWithTheDropRate) {
  const profiles::Sampler sampler(tiny_space(), {});
  const auto every = run_sample(stream(), sampler.propose(0, 4, {}), {});
  const auto third = run_sample(stream(), sampler.propose(1, 4, {}), {});
  EXPECT_GT(third.divergence.at("intensity_kl").mean, every.divergence.at("intensity_kl").mean);
}

TEST(DseRunner, AFailingRunIsRecordedWithItsReason) {
  profiles::SamplePoint point;
  point.id = 7;
  point.origin = "random";
  point.keep_every = 1;
  point.params["icp_iterations_l0"] = std::int64_t{999};  // outside the pipeline's range
  const profiles::SampleRecord r = run_sample(stream(), point, {});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("icp_iterations_l0"), std::string::npos) << r.error;
  EXPECT_EQ(r.point.id, 7);
}

TEST(DseRunner, InProcessRunAppendsEverySampleAndResumes) {
  const auto dir = test::scratch_dir("dse");
  const profiles::ParamSpace space = tiny_space();
  const auto measures = dse_measure_names(SampleRunOptions::all_divergence_measures());
  DseOptions options;
  options.budget = 3;
  options.progress = false;
  {
    profiles::ResultsFile results(dir / "samples.csv", space.descriptions, measures);
    const DseSummary s = run_dse(space, kUri, options, results, &stream());
    EXPECT_EQ(s.ran, 3);
    EXPECT_EQ(results.records().size(), 3u);
  }
  options.budget = 4;  // a larger budget later: only the new id runs
  profiles::ResultsFile results(dir / "samples.csv", space.descriptions, measures);
  const DseSummary s = run_dse(space, kUri, options, results, &stream());
  EXPECT_EQ(s.resumed, 3);
  EXPECT_EQ(s.ran, 1);
  EXPECT_EQ(profiles::read_results(dir / "samples.csv", space.descriptions).size(), 4u);
}

TEST(DseRunner, OptionsAreValidated) {
  DseOptions options;
  EXPECT_THROW(options.validate(), profiles::DseError);  // zero budget
  options.budget = 2;
  options.workers = 2;  // in-process with two workers
  EXPECT_THROW(options.validate(), profiles::DseError);
}

// ---- the command line ----

std::string binary() { return std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt"; }

struct CommandResult {
  int code = 0;
  std::string output;
};

CommandResult run_command(const std::string& args) {
  CommandResult run;
  FILE* pipe = popen((binary() + " " + args + " 2>&1").c_str(), "r");
  char buffer[4096];
  while (pipe != nullptr && std::fgets(buffer, sizeof buffer, pipe) != nullptr) run.output += buffer;
  run.code = pipe != nullptr ? pclose(pipe) : -1;
  return run;
}

#define SLAMADAPT_REQUIRE_BINARY()                                                     \
  do {                                                                                 \
    if (!std::filesystem::exists(binary())) {                                          \
      if (test::running_in_ci()) FAIL() << "missing " << binary();                     \
      GTEST_SKIP() << "build the slamadapt program first: " << binary();               \
    }                                                                                  \
  } while (0)

TEST(DseCli, BadInputIsRejectedBeforeAnyWork) {
  SLAMADAPT_REQUIRE_BINARY();
  const auto dir = test::scratch_dir("cli-bad");
  auto space = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const std::string good = space("good.yaml", kTinySpace);
  const std::string common = std::string(" --source '") + kUri + "' --out " + (dir / "o").string();
  struct Case {
    std::string args;
    std::string expected;
  } cases[] = {
      {"--space " + space("p.yaml", "format: slamadapt-space/1\nparams:\n  nope: {min: 1, max: 2}\n") +
           common + " --budget 2",
       "nope"},
      {"--space " + space("r.yaml", "format: slamadapt-space/1\nparams:\n  mu: {min: 0.3, max: 0.1}\n") +
           common + " --budget 2",
       "empty range"},
      {"--space " + good + common + " --budget 0", "--budget '0': expected an integer >= 1"},
      {"--space " + good + " --source tum:/nonexistent/dataset --out " + (dir / "o").string() +
           " --budget 2",
       "/nonexistent/dataset"},
  };
  for (const Case& c : cases) {
    const CommandResult r = run_command("dse " + c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "o" / "samples.csv")) << "no work started: " << c.args;
  }
}

TEST(DseCli, WorkerProcessesWriteSamplesFrontAndPlots) {
  SLAMADAPT_REQUIRE_BINARY();
  const auto dir = test::scratch_dir("cli-run");
  std::ofstream(dir / "space.yaml") << kTinySpace;
  const CommandResult r = run_command("dse --space " + (dir / "space.yaml").string() + " --source '" + kUri +
                            "' --budget 3 --workers 2 --no-progress --out " + (dir / "o").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto records =
      profiles::read_results(dir / "o" / "samples.csv", slam::kinfu_param_descriptions());
  ASSERT_EQ(records.size(), 3u);
  for (const auto& rec : records) {
    EXPECT_TRUE(rec.ok) << rec.error;
    EXPECT_TRUE(std::isfinite(rec.memory_mb));
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "o" / "front.yaml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "o" / "fig6_ate_vs_time.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "o" / "fig3_ate_vs_divergence_max.png"));
  // Merge of one shard is the identity on rows.
  const CommandResult m = run_command("dse-merge --out " + (dir / "all.csv").string() + " " +
                            (dir / "o" / "samples.csv").string());
  ASSERT_EQ(m.code, 0) << m.output;
  EXPECT_EQ(profiles::read_results(dir / "all.csv", slam::kinfu_param_descriptions()).size(), 3u);
}

/// The pids whose parent is `parent` (from /proc/<pid>/stat's fourth field).
std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line) || line.rfind(')') == std::string::npos) continue;
    std::istringstream rest(line.substr(line.rfind(')') + 2));
    char state = 0;
    pid_t ppid = 0;
    if (rest >> state >> ppid && ppid == parent) out.push_back(pid_t(std::stoi(name)));
  }
  return out;
}

/// true when `pid` is gone or a zombie (dead, waiting for whoever reaps orphans here).
bool ended(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line) || line.rfind(')') == std::string::npos) return true;
  return line[line.rfind(')') + 2] == 'Z';
}

TEST(DseCli, WorkersEndWithTheirParentHoweverItIsStopped) {
  SLAMADAPT_REQUIRE_BINARY();
  const auto dir = test::scratch_dir("cli-stop");
  std::ofstream(dir / "space.yaml") << kTinySpace;
  const pid_t dse =
      test::spawn_program(binary(),
                          {"dse",
                           "--space",
                           (dir / "space.yaml").string(),
                           "--source",
                           "synthetic:handheld?frames=400&width=160&height=120&seed=2",
                           "--budget",
                           "40",
                           "--workers",
                           "2",
                           "--no-progress",
                           "--out",
                           (dir / "o").string()},
                          dir);
  std::vector<pid_t> workers;
  EXPECT_TRUE(test::wait_until([&] { return (workers = children_of(dse)).size() == 2; },
                               std::chrono::seconds(120)))
      << "workers seen: " << workers.size() << "\n"
      << test::slurp(dir / "stderr.txt");
  kill(dse, SIGTERM);
  EXPECT_EQ(test::wait_exit_within(dse, std::chrono::seconds(30)), 128 + SIGTERM);
  for (const pid_t w : workers) {
    EXPECT_TRUE(test::wait_until([&] { return ended(w); }, std::chrono::seconds(10)))
        << "worker " << w << " outlived its parent";
  }
}

// The gate in the loop: the runtime's budget gate picks the frames, and the windows hold the
// run-time statistic (the max over the windows of the raw statistic is the stream's max).
TEST(DseRunner, GatedSampleRunsTheRuntimesBudgetGateAndMeasuresWindows) {
  static const LoadedStream gated_stream =
      load_stream("synthetic:handheld?frames=60&width=160&height=120&seed=2");
  const profiles::Sampler sampler(tiny_space(), {});
  const profiles::SamplePoint point = sampler.propose(1, 4, {});  // default params, keep_every 3
  SampleRunOptions options;
  options.gate = "budget";
  options.window_s = 0.5;
  const profiles::SampleRecord r = run_sample(gated_stream, point, options);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.frames_in, 60);
  EXPECT_NEAR(r.keep_fraction, 1.0 / 3.0, 1e-12);
  // The budget's controller starts from the first measure and follows the scene's speed-up with a
  // lag (keep_budget.hpp), so the fraction is near, not at, 1/3; a fixed rate would give 20.
  EXPECT_GT(r.frames_processed, 10);
  EXPECT_LT(r.frames_processed, 45);
  EXPECT_GT(r.time_per_frame_ms, 0.0);
  ASSERT_GE(r.windows.size(), 3u);  // 2 s of stream in 0.5 s windows
  std::int64_t in = 0, kept = 0;
  double raw_max = 0.0;
  for (const auto& w : r.windows) {
    in += w.frames_in;
    kept += w.kept;
    EXPECT_EQ(w.statistic.size(), 2 * 5 * profiles::window_statistic_candidates().size());
    const double v = w.statistic.at("intensity_kl/raw");
    if (std::isfinite(v)) raw_max = std::max(raw_max, v);
    if (w.kept >= 2) {
      EXPECT_TRUE(std::isfinite(w.rpe_m));
      EXPECT_GE(w.rpe_deg, 0.0);
    }
  }
  EXPECT_LE(in, 60);
  EXPECT_GE(in, 45);
  EXPECT_LE(kept, r.frames_processed);
  EXPECT_DOUBLE_EQ(raw_max, r.divergence.at("intensity_kl").max);
  SampleRunOptions bad = options;
  bad.gate = "fixed:3";
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace slamadapt::runtime
