// The command line's one grammar, end to end through the real binary: every number is read by the
// strict parser and a bad one is refused naming the option; -o/--out (with --output as the old
// spelling) everywhere; defaults in --help; an unknown sub-command named; a plain folder as a source.
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

struct Result {
  int exit_code = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Result run_program(const std::vector<std::string>& args, const fs::path& dir) {
  Result r;
  r.exit_code = slamadapt::test::wait_exit(slamadapt::test::spawn_program(kProgram, args, dir));
  r.out = slurp(dir / "stdout.txt");
  r.err = slurp(dir / "stderr.txt");
  return r;
}

struct BadNumber {
  std::vector<std::string> args;
  std::string must_say;  ///< the option and what it expected
};

// The "loose numbers" row of issue 15, plus one of each kind per sub-command. All of these were
// accepted (or silently ignored) before the strict parser.
const std::vector<BadNumber> kBadNumbers = {
    {{"run", "--tau-i", "0.1abc"}, "--tau-i '0.1abc'"},
    {{"run", "--gate", "fixed:2x"}, "K '2x': expected an integer"},
    {{"run", "--max-frames", "-5"}, "--max-frames '-5': expected an integer >= 0"},
    {{"run", "--kappa", "-1"}, "--kappa '-1': expected a number in (0, 1]"},
    {{"run", "--slam-queue", "0"}, "--slam-queue '0': expected an integer >= 1"},
    {{"run", "--input-queue", "-1"}, "--input-queue '-1': expected an integer >= 1"},
    {{"run", "--gamma", "nan"}, "--gamma 'nan': expected a number > 0"},
    {{"run", "--keep-fraction", "1.5"}, "--keep-fraction '1.5': expected a number in (0, 1]"},
    {{"run", "--speed", "2x"}, "--speed '2x'"},
    {{"run", "--threads", "-1"}, "--threads '-1': expected an integer in [0, 64]"},
    {{"run", "--cpu-affinity", "core=1"}, "--cpu-affinity: cpu affinity 'core=1': unknown key 'core'"},
    {{"run", "--cpu-affinity", "gate=0-x"}, "--cpu-affinity: CPU list 'gate=0-x': CPU 'x'"},
    {{"run", "--battery", "sim:capacity_j=1e3x"}, "capacity_j=1e3x"},
    {{"run", "--source", "synthetic:handheld?frames=-3"}, "key 'frames' '-3'"},
    {{"run", "--source", "synthetic:handheld?speed=fast"}, "key 'speed' 'fast': expected a number > 0"},
    {{"difficulty", "synthetic:handheld", "--max-frames", "-2"}, "--max-frames '-2'"},
    {{"difficulty", "synthetic:handheld", "--skips", "1,2x"}, "--skips '1,2x'"},
    {{"active-sim", "--r-step-deg", "nan", "-o", "x"}, "--r-step-deg 'nan': expected a number > 0"},
    {{"active-sim", "--seeds", "0", "-o", "x"}, "--seeds '0': expected an integer >= 1"},
    {{"divergence", "synthetic:handheld", "--rings", "1"}, "--rings '1': expected an integer in [2, 64]"},
    {{"eval", "--gt", "/dev/null", "--est", "/dev/null", "--rpe-delta", "1.5"}, "--rpe-delta '1.5'"},
    {{"gate-eval", "synthetic:handheld", "--keep", "1/0", "-o", "x"}, "denominator '0'"},
    {{"record", "synthetic:handheld", "x", "--frames", "-1"}, "--frames '-1': expected an integer >= 0"},
    {{"dse", "--space", "s", "--source", "t", "--budget", "0", "-o", "x"}, "--budget '0'"},
    // Domains are decimal, as ROS_DOMAIN_ID is in ROS 2 (CLI11 read 010 as 8 and 0x10 as 16).
    {{"run", "--domain", "0x10"}, "--domain '0x10': expected an integer in [0, 232]"},
    {{"echo", "state", "--domain", " 7"}, "--domain ' 7'"},
    {{"run", "--source", "dds:1.9"}, "key 'domain' '1.9'"},
    // Timeouts: no NaN (it compared false and never timed out) and none a clock overflows.
    {{"cmd", "pause", "--timeout", "1e300"}, "--timeout '1e300': expected a number in (0, 1e+06]"},
    {{"cmd", "pause", "--timeout", "nan"}, "--timeout 'nan'"},
    {{"echo", "state", "--timeout", "nan"}, "--timeout 'nan': expected a number in [0, 1e+06]"},
    {{"echo", "state", "--count", "1.5"}, "--count '1.5'"},
    {{"cmd", "targets", "--ate", " 0.05"}, "--ate ' 0.05'"},
    {{"cmd", "targets", "--ate", "0x1p-4"}, "--ate '0x1p-4'"},
};

TEST(CliGrammar, EveryLooseNumberIsRefusedNamingTheOption) {
  const fs::path dir = slamadapt::test::scratch_dir("numbers");
  for (const BadNumber& c : kBadNumbers) {
    const Result r = run_program(c.args, dir);
    std::string command;
    for (const auto& a : c.args) command.append(a).append(" ");
    EXPECT_NE(r.exit_code, 0) << command << "was accepted";
    EXPECT_NE(r.err.find(c.must_say), std::string::npos)
        << command << ": stderr does not say \"" << c.must_say << "\":\n" << r.err;
    EXPECT_FALSE(fs::exists(dir / "x")) << command << "wrote output";
  }
}

TEST(CliGrammar, HelpShowsTheDefaultOfEveryNumber) {
  const fs::path dir = slamadapt::test::scratch_dir("help");
  const Result run = run_program({"run", "--help"}, dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  for (const char* shown : {"--kappa NUMBER=0.5", "--gamma NUMBER=2", "--max-gap NUMBER=0.5",
                            "--slam-queue INT=2", "--input-queue INT=4", "--watchdog NUMBER=5",
                            "--speed NUMBER=1", "--tau-i TEXT=0.02:0.2", "--pipeline TEXT=kinfu",
                            "--battery TEXT=sim", "-o,--out,--output TEXT=none"}) {
    EXPECT_NE(run.out.find(shown), std::string::npos) << "run --help lacks " << shown << ":\n"
                                                      << run.out;
  }
  const Result sim = run_program({"active-sim", "--help"}, dir);
  EXPECT_NE(sim.out.find("--r-step-deg NUMBER=1.5"), std::string::npos) << sim.out;
  EXPECT_NE(sim.out.find("--steps INT=150"), std::string::npos) << sim.out;
}

TEST(CliGrammar, UnknownSubCommandIsNamed) {
  const fs::path dir = slamadapt::test::scratch_dir("unknown");
  const Result r = run_program({"rnu", "--out", "o"}, dir);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("unknown sub-command 'rnu'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("run"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("dse-worker"), std::string::npos) << "internal command listed: " << r.err;
}

TEST(CliGrammar, OutAndTheOldOutputSpellingWriteTheSameFile) {
  const fs::path dir = slamadapt::test::scratch_dir("out");
  const fs::path traj = dir / "t.txt";
  {
    std::ofstream out(traj);
    for (int k = 0; k < 10; ++k) out << 1.0 + 0.1 * k << ' ' << 0.1 * k << " 0 " << 0.01 * k * k << " 0 0 0 1\n";
  }
  const std::vector<std::string> eval = {"eval", "--gt", traj.string(), "--est", traj.string()};
  for (const char* spelling : {"-o", "--out", "--output"}) {
    std::vector<std::string> args = eval;
    const fs::path report = dir / (std::string("report") + spelling + ".txt");
    args.insert(args.end(), {spelling, report.string()});
    const Result r = run_program(args, dir);
    EXPECT_EQ(r.exit_code, 0) << spelling << ": " << r.err;
    EXPECT_NE(slurp(report).find("ATE"), std::string::npos) << spelling;
  }
}

TEST(CliGrammar, RunTakesAPlainFolderAsDivergenceDoes) {
  const fs::path dir = slamadapt::test::scratch_dir("folder");
  const fs::path folder = dir / "seq";
  ASSERT_EQ(run_program({"record", "synthetic:handheld?width=64&frames=4", "-o", folder.string()},
                        dir).exit_code, 0);
  const Result r = run_program({"run", "--source", folder.string(), "--battery", "fixed:1",
                                "--profiles", "none", "--quiet", "--set", "volume_resolution=32",
                                "--set", "compute_size_ratio=2"}, dir);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("4 in"), std::string::npos) << r.out;
  const Result missing = run_program({"run", "--source", (dir / "nothing").string()}, dir);
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("no such folder"), std::string::npos) << missing.err;
}

TEST(CliGrammar, ABuildTreeFindsTheShippedProfilesFromAnyWorkingDirectory) {
  const fs::path dir = slamadapt::test::scratch_dir("cwd");
  const fs::path elsewhere = fs::temp_directory_path() / ("slamadapt-cwd-" + std::to_string(getpid()));
  fs::create_directories(elsewhere);
  // Started from a folder outside the checkout, with no SLAMADAPT_PROFILES_DIR, as a user would.
  const std::string command = "cd '" + elsewhere.string() + "' && exec env -u SLAMADAPT_PROFILES_DIR '" +
                              kProgram + "' run --max-frames 2 --battery fixed:1 --quiet --no-plot " +
                              "--set volume_resolution=32 --set compute_size_ratio=4 -o out";
  const int code = slamadapt::test::wait_exit(
      slamadapt::test::spawn_program("/bin/sh", {"-c", command}, dir));
  const std::string out = slurp(dir / "stdout.txt");
  const std::string summary = slurp(elsewhere / "out" / "summary.json");
  fs::remove_all(elsewhere);
  ASSERT_EQ(code, 0) << slurp(dir / "stderr.txt");
  EXPECT_EQ(out.find("single profile 'default'"), std::string::npos) << out;
  // The build's own copy next to the program, as an installed tree has it (not the source tree).
  const std::string build_copy =
      std::string(SLAMADAPT_BINARY_DIR) + "/share/slamadapt/profiles/kinfu-synthetic-alternating.yaml";
  EXPECT_EQ(nlohmann::json::parse(summary)["profiles_file"].get<std::string>(), build_copy);
}


// Issue 14: a profile file whose bounds were measured in another measure, stride or statistic
// than the run compares is refused, naming both; the same file with a matching run is used.
TEST(CliGrammar, RunRefusesBoundsMeasuredInAnotherMeasureStrideOrStatistic) {
  const fs::path dir = slamadapt::test::scratch_dir("bounds");
  const fs::path file = dir / "window-bounds.yaml";
  std::ofstream(file) << R"(format: slamadapt-profiles/1
pipeline: kinfu
provenance: {dataset: "synthetic:handheld", method: hand-written for a test, date: 2026-12-17}
divergence: {intensity: intensity_kl, depth: depth_kl, stride: kept, statistic: window_quantile,
             window_frames: 5, quantile: 0.75, bound: {window_s: 1.0, quantile: 0.9}}
objectives: [ate_m, time_per_frame_ms]
profiles:
  - name: small
    params: {volume_resolution: 32, compute_size_ratio: 2}
    ms_bound: {intensity: 0.5, depth: 0.5}
    metrics: {ate_m: 0.01, time_per_frame_ms: 5}
)";
  const std::vector<std::string> base = {"run", "--source", "synthetic:handheld?width=64&frames=4",
                                         "--battery", "fixed:1", "--quiet", "--profiles",
                                         file.string()};
  const Result ok = run_program(base, dir);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  // A file in another statistic and stride is taken as it is when the run does not say otherwise.
  {
    std::string raw = slurp(file);
    const std::string window = "stride: kept, statistic: window_quantile,\n             window_frames: 5, quantile: 0.75,";
    ASSERT_NE(raw.find(window), std::string::npos);
    raw.replace(raw.find(window), window.size(), "stride: consecutive, statistic: raw,");
    std::ofstream(dir / "raw-bounds.yaml") << raw;
    std::vector<std::string> args = base;
    args.back() = (dir / "raw-bounds.yaml").string();
    const Result adopted = run_program(args, dir);
    EXPECT_EQ(adopted.exit_code, 0) << adopted.err;
    args.insert(args.end(), {"--switch-stride", "kept"});
    const Result told = run_program(args, dir);
    EXPECT_NE(told.exit_code, 0);
    EXPECT_NE(told.err.find("stride consecutive, statistic raw; this run compares "
                            "intensity_kl/depth_kl, stride kept, statistic raw (stride differ)"),
              std::string::npos)
        << told.err;
  }
  struct Case {
    std::vector<std::string> extra;
    std::string run_side;
    std::string differs;
  };
  const std::vector<Case> cases = {
      {{"--switch-statistic", "raw"}, "statistic raw", "(statistic differ)"},
      {{"--switch-window", "9"}, "statistic q0.75w9", "(statistic differ)"},
      {{"--switch-stride", "consecutive"}, "stride consecutive", "(stride differ)"},
      {{"--intensity-measure", "emd"}, "emd/depth_kl", "(measure differ)"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = base;
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const Result r = run_program(args, dir);
    EXPECT_NE(r.exit_code, 0) << c.extra[0] << " was accepted";
    EXPECT_NE(r.err.find("measured as intensity_kl/depth_kl, stride kept, statistic q0.75w5"),
              std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find(c.run_side), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.differs), std::string::npos) << r.err;
  }
}

// A profile file's run settings (the gate its profiles were measured with, the switch cost and
// settings) are the run's unless the command line says; the summary says which were used.
TEST(CliGrammar, RunTakesTheProfileFilesRunSettingsUnlessTold) {
  const fs::path dir = slamadapt::test::scratch_dir("run-settings");
  const fs::path file = dir / "run-settings.yaml";
  std::ofstream(file) << R"(format: slamadapt-profiles/1
pipeline: kinfu
provenance: {dataset: "synthetic:handheld", method: hand-written for a test, date: 2026-12-24}
run: {gate: "budget:photometric", switch_cost: energy, down_margin: 0.7, down_dwell_s: 1.5}
objectives: [ate_m, time_per_frame_ms]
profiles:
  - name: small
    params: {volume_resolution: 32, compute_size_ratio: 2}
    keep_fraction: 0.5
    ms_bound: {intensity: 0.5, depth: 0.5}
    metrics: {ate_m: 0.01, time_per_frame_ms: 5, energy_j_per_frame: 0.01}
)";
  const auto summary = [&](std::vector<std::string> extra, const std::string& out,
                           const std::string& profiles) {
    std::vector<std::string> args = {"run", "--source", "synthetic:handheld?width=64&frames=3",
                                     "--battery", "fixed:1", "--quiet", "--no-plot", "--profiles",
                                     profiles, "-o", (dir / out).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const Result r = run_program(args, dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(slurp(dir / out / "summary.json"));
  };
  const nlohmann::json from_file = summary({}, "file", file.string());
  EXPECT_EQ(from_file["gate"].get<std::string>(), "budget:photometric");
  EXPECT_EQ(from_file["switcher"]["cost"].get<std::string>(), "energy");
  EXPECT_EQ(from_file["switcher"]["down_margin"].get<double>(), 0.7);
  EXPECT_EQ(from_file["switcher"]["down_dwell_s"].get<double>(), 1.5);
  const nlohmann::json told =
      summary({"--down-margin", "0.6", "--switch-cost", "time", "--gate", "every"}, "told", file.string());
  EXPECT_EQ(told["gate"].get<std::string>(), "every");
  EXPECT_EQ(told["switcher"]["cost"].get<std::string>(), "time");
  EXPECT_EQ(told["switcher"]["down_margin"].get<double>(), 0.6);
  EXPECT_EQ(told["switcher"]["down_dwell_s"].get<double>(), 1.5);
  // Any gate option is a gate choice: --tau-i means the divergence gate, --keep-fraction the
  // default budget gate.
  EXPECT_EQ(summary({"--tau-i", "0.05"}, "tau", file.string())["gate"].get<std::string>(), "divergence");
  EXPECT_EQ(summary({"--keep-fraction", "0.5"}, "budget", file.string())["gate"].get<std::string>(),
            "budget:align@path");
  const nlohmann::json none = summary({"--set", "volume_resolution=32"}, "none", "none");
  EXPECT_EQ(none["gate"].get<std::string>(), "divergence");
  EXPECT_EQ(none["switcher"]["down_margin"].get<double>(), 0.5);
  EXPECT_EQ(none["switcher"]["down_dwell_s"].get<double>(), 3.0);
  // A gate in the file that is not a gate spec is refused naming the file.
  {
    std::string text = slurp(file);
    text.replace(text.find("budget:photometric"), std::string("budget:photometric").size(), "budget:nope");
    std::ofstream(dir / "bad-gate.yaml") << text;
    const Result bad = run_program({"run", "--source", "synthetic:handheld?width=64&frames=3",
                                    "--battery", "fixed:1", "--quiet", "--profiles",
                                    (dir / "bad-gate.yaml").string()},
                                   dir);
    EXPECT_NE(bad.exit_code, 0);
    EXPECT_NE(bad.err.find("bad-gate.yaml: run.gate 'budget:nope'"), std::string::npos) << bad.err;
  }
}

}  // namespace
