// Profile files: parsing, validation with every problem at once (line and key), Pareto warnings,
// validation against a pipeline's parameter descriptions, writing and round trips.
//
// The numbers in these files are examples for the parser, not measurements.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>

#include "slamadapt/profiles/profile_file.hpp"
#include "test_data.hpp"

namespace slamadapt::profiles {
namespace {

using Severity = Diagnostic::Severity;

constexpr const char* kValid = R"(format: slamadapt-profiles/1
pipeline: kinfu
provenance:
  dataset: example
  method: hand-written example for tests
  date: 2026-12-12
  command: none
divergence: {intensity: kl, depth: kl, statistic: p95}
objectives: [ate_m, time_per_frame_ms]
profiles:
  - name: fast
    params: {icp_iterations: 4, voxel_size_m: 0.02, integrate: true, mode: fast}
    ms_bound: {intensity: 0.2, depth: 0.15}
    metrics: {ate_m: 0.05, time_per_frame_ms: 12.5, memory_mb: 300, energy_j_per_frame: 0.1}
  - name: robust
    params:
      icp_iterations: 10
      voxel_size_m: 0.01
      pyramid_levels: 4
    ms_bound: {intensity: 0.8, depth: 0.6}
    metrics: {ate_m: 0.03, time_per_frame_ms: 40}
)";

PipelineInfo kinfu_like() {
  PipelineInfo info;
  info.name = "kinfu";
  auto add = [&](const char* name, slam::ParamType type, double lo, double hi,
                 slam::ParamValue def, slam::ApplyMode apply, std::vector<std::string> choices = {}) {
    slam::ParamDescription d;
    d.name = name;
    d.type = type;
    d.min = lo;
    d.max = hi;
    d.default_value = def;
    d.apply = apply;
    d.choices = std::move(choices);
    info.params.push_back(d);
  };
  add("icp_iterations", slam::ParamType::kInt, 1, 20, std::int64_t{6}, slam::ApplyMode::kLive);
  add("voxel_size_m", slam::ParamType::kReal, 0.005, 0.1, 0.02, slam::ApplyMode::kResample);
  add("integrate", slam::ParamType::kBool, 0, 0, true, slam::ApplyMode::kLive);
  add("pyramid_levels", slam::ParamType::kInt, 1, 4, std::int64_t{3}, slam::ApplyMode::kReinit,
      {"1", "2", "4"});
  add("mode", slam::ParamType::kChoice, 0, 0, std::string("fast"), slam::ApplyMode::kReinit,
      {"fast", "accurate"});
  return info;
}

const Diagnostic* find_diag(const LoadResult& r, const std::string& key_part,
                            const std::string& message_part = "") {
  for (const auto& d : r.diagnostics) {
    if (d.key.find(key_part) != std::string::npos &&
        d.message.find(message_part) != std::string::npos) {
      return &d;
    }
  }
  return nullptr;
}

TEST(ProfileFile, ParsesAValidFile) {
  const LoadResult r = parse_profile_text(kValid, "valid.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  const ProfileFile& f = *r.file;
  EXPECT_EQ(f.pipeline, "kinfu");
  EXPECT_EQ(f.provenance.dataset, "example");
  EXPECT_EQ(f.provenance.date, "2026-12-12");
  EXPECT_EQ(f.divergence.statistic, "p95");
  EXPECT_EQ(f.objectives, (std::vector<std::string>{"ate_m", "time_per_frame_ms"}));
  ASSERT_EQ(f.profiles.size(), 2u);
  const Profile& fast = f.profiles[0];
  EXPECT_EQ(fast.name, "fast");
  EXPECT_EQ(std::get<std::int64_t>(fast.params.at("icp_iterations")), 4);
  EXPECT_DOUBLE_EQ(std::get<double>(fast.params.at("voxel_size_m")), 0.02);
  EXPECT_EQ(std::get<bool>(fast.params.at("integrate")), true);
  EXPECT_EQ(std::get<std::string>(fast.params.at("mode")), "fast");
  EXPECT_DOUBLE_EQ(fast.ms_bound.depth, 0.15);
  EXPECT_DOUBLE_EQ(fast.metrics.time_per_frame_ms, 12.5);
  EXPECT_EQ(fast.metrics.memory_mb, 300.0);
  EXPECT_FALSE(f.profiles[1].metrics.memory_mb.has_value());
  EXPECT_DOUBLE_EQ(f.profiles[1].metrics.time_per_frame_ms, 40.0);  // integer literal for a real
  EXPECT_TRUE(r.diagnostics.empty()) << r.report();
}

TEST(ProfileFile, ValidatesAgainstThePipelinesParameters) {
  PipelineInfo info = kinfu_like();
  const LoadResult r = parse_profile_text(kValid, "valid.yaml", &info);
  EXPECT_TRUE(r.ok()) << r.report();
  info.name = "orbslam";
  const LoadResult other = parse_profile_text(kValid, "valid.yaml", &info);
  EXPECT_FALSE(other.ok());
  const Diagnostic* d = find_diag(other, "pipeline", "not 'orbslam'");
  ASSERT_NE(d, nullptr) << other.report();
  EXPECT_EQ(d->line, 2);
}

TEST(ProfileFile, ReportsEveryProblemAtOnceWithLineAndKey) {
  const std::string text = R"(format: slamadapt-profiles/1
pipeline: kinfu
colour: blue
provenance: {dataset: x, method: y, date: z}
objectives: [ate_m, time_per_frame_ms]
profiles:
  - name: a
    params: {icp_iterations: 2.5, voxel_size_m: 0.5, warp_drive: 9, mode: turbo, pyramid_levels: 3}
    ms_bound: {intensity: -0.1, depth: 0.2}
    metrics: {ate_m: 0.05, time_per_frame_ms: 0}
  - name: a
    params: {integrate: "yes"}
    ms_bound: {intensity: 0.1}
    metrics: {ate_m: fast, time_per_frame_ms: 10}
)";
  const PipelineInfo info = kinfu_like();
  const LoadResult r = parse_profile_text(text, "broken.yaml", &info);
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.file.has_value());  // never half-loaded
  struct Expected {
    const char* key;
    const char* message;
    int line;
  };
  const Expected expected[] = {
      {"colour", "unknown key", 3},
      {"profiles[0].params.icp_iterations", "expected an integer", 8},
      {"profiles[0].params.voxel_size_m", "out of range", 8},
      {"profiles[0].params.warp_drive", "has no parameter 'warp_drive'", 8},
      {"profiles[0].params.mode", "not one of: fast, accurate", 8},
      {"profiles[0].params.pyramid_levels", "not one of: 1, 2, 4", 8},
      {"profiles[0].ms_bound.intensity", "must be finite and >= 0", 9},
      {"profiles[0].metrics.time_per_frame_ms", "must be finite and > 0", 10},
      {"profiles[1].name", "duplicate profile name 'a'", 11},
      {"profiles[1].params.integrate", "expected true or false", 12},
      {"profiles[1].ms_bound.depth", "missing required key", 13},
      {"profiles[1].metrics.ate_m", "expected a number", 14},
  };
  for (const Expected& e : expected) {
    const Diagnostic* d = find_diag(r, e.key, e.message);
    ASSERT_NE(d, nullptr) << "missing: " << e.key << " / " << e.message << "\n" << r.report();
    EXPECT_EQ(d->line, e.line) << e.key;
    EXPECT_EQ(d->severity, Severity::kError) << e.key;
    EXPECT_EQ(d->file, "broken.yaml");
  }
  EXPECT_EQ(r.error_count(), std::size(expected)) << r.report();
}

TEST(ProfileFile, WithoutPipelineTypesComeFromTheScalars) {
  const std::string text = R"(format: slamadapt-profiles/1
pipeline: any
provenance: {dataset: x, method: y, date: z}
objectives: [ate_m]
profiles:
  - name: p
    params: {a: true, b: -7, c: 2.5e-3, d: hello, e: "12", f: +3}
    ms_bound: {intensity: 1, depth: 1}
    metrics: {ate_m: 0.1, time_per_frame_ms: 5}
)";
  const LoadResult r = parse_profile_text(text, "t.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  const slam::ParamSet& p = r.file->profiles[0].params;
  EXPECT_EQ(std::get<bool>(p.at("a")), true);
  EXPECT_EQ(std::get<std::int64_t>(p.at("b")), -7);
  EXPECT_DOUBLE_EQ(std::get<double>(p.at("c")), 2.5e-3);
  EXPECT_EQ(std::get<std::string>(p.at("d")), "hello");
  EXPECT_EQ(std::get<std::string>(p.at("e")), "12");  // quoted: a string
  EXPECT_EQ(std::get<std::int64_t>(p.at("f")), 3);
}

TEST(ProfileFile, FormatVersionIsChecked) {
  std::string text = kValid;
  text.replace(text.find("profiles/1"), 10, "profiles/2");
  const LoadResult r = parse_profile_text(text, "v2.yaml");
  ASSERT_FALSE(r.ok());
  const Diagnostic* d = find_diag(r, "format", "version this program does not read");
  ASSERT_NE(d, nullptr) << r.report();
  EXPECT_EQ(d->line, 1);
  const LoadResult missing = parse_profile_text("pipeline: kinfu\n", "m.yaml");
  EXPECT_NE(find_diag(missing, "format", "missing required key"), nullptr) << missing.report();
  EXPECT_NE(find_diag(missing, "profiles", "missing required key"), nullptr);
}

TEST(ProfileFile, DuplicateKeysAreErrors) {
  std::string text = kValid;
  text.replace(text.find("pipeline: kinfu"), 15, "pipeline: kinfu\npipeline: other");
  const LoadResult r = parse_profile_text(text, "dup.yaml");
  ASSERT_FALSE(r.ok());
  const Diagnostic* d = find_diag(r, "pipeline", "duplicate key");
  ASSERT_NE(d, nullptr) << r.report();
  EXPECT_EQ(d->line, 3);
}

TEST(ProfileFile, ASecondYamlDocumentIsAnErrorNotIgnored) {
  const std::string text = std::string(kValid) + "---\nformat: slamadapt-profiles/1\n";
  const LoadResult r = parse_profile_text(text, "two.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.report().find("the file holds 2 YAML documents; a profile file is one"),
            std::string::npos)
      << r.report();
}

TEST(ProfileFile, DominatedProfileIsAWarningAndTheFileLoads) {
  std::string text = kValid;
  text += R"(  - name: worse
    params: {}
    ms_bound: {intensity: 0.1, depth: 0.1}
    metrics: {ate_m: 0.06, time_per_frame_ms: 13}
)";
  const LoadResult r = parse_profile_text(text, "dominated.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  ASSERT_EQ(r.warning_count(), 1u) << r.report();
  const Diagnostic& w = r.diagnostics[0];
  EXPECT_EQ(w.severity, Severity::kWarning);
  EXPECT_EQ(w.key, "profiles[2]");
  EXPECT_NE(w.message.find("dominated by 'fast'"), std::string::npos) << w.message;
  EXPECT_EQ(w.line, 22);
}

TEST(ProfileFile, LargerBoundKeepsACostlierProfileOnTheFront) {
  // robust is slower but has the larger MS bound and lower ATE: not dominated. A profile slower and
  // less accurate but with a larger bound is not dominated either.
  std::string text = kValid;
  text += R"(  - name: widest
    ms_bound: {intensity: 2.0, depth: 2.0}
    metrics: {ate_m: 0.07, time_per_frame_ms: 60}
)";
  const LoadResult r = parse_profile_text(text, "front.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  EXPECT_EQ(r.warning_count(), 0u) << r.report();
}

TEST(ProfileFile, UnknownMetricIsAWarningAndIsKept) {
  std::string text = kValid;
  text.replace(text.find("memory_mb: 300"), 14, "memory_mb: 300, gpu_w: 3.5");
  const LoadResult r = parse_profile_text(text, "extra.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  EXPECT_NE(find_diag(r, "profiles[0].metrics.gpu_w", "unknown key"), nullptr) << r.report();
  EXPECT_DOUBLE_EQ(r.file->profiles[0].metrics.extra.at("gpu_w"), 3.5);
}

TEST(ProfileFile, ObjectiveWithoutValueIsAnError) {
  std::string text = kValid;
  text.replace(text.find("[ate_m, time_per_frame_ms]"), 26, "[ate_m, memory_mb]");
  const LoadResult r = parse_profile_text(text, "obj.yaml");
  ASSERT_FALSE(r.ok());
  const Diagnostic* d = find_diag(r, "profiles[1].metrics", "no value for objective 'memory_mb'");
  ASSERT_NE(d, nullptr) << r.report();
}

TEST(ProfileFile, GarbageIsReportedNotThrown) {
  for (const char* text : {"", "   \n", "[1, 2", "profiles: [", "- just\n- a list\n", "42",
                           "format: {a: [}", "\t\tfoo: bar\n", "? [a]\n: b\n", "*alias\n",
                           "format: slamadapt-profiles/1\nprofiles: 3\n",
                           "profiles:\n  - 7\n  - [1]\n  - {name: [x]}\n"}) {
    LoadResult r;
    ASSERT_NO_THROW(r = parse_profile_text(text, "g.yaml")) << text;
    EXPECT_FALSE(r.ok()) << text;
    EXPECT_GT(r.error_count(), 0u) << text;
  }
  const LoadResult syntax = parse_profile_text("format: a\npipeline: [b\n", "s.yaml");
  ASSERT_EQ(syntax.error_count(), 1u);
  EXPECT_NE(syntax.diagnostics[0].message.find("not valid YAML"), std::string::npos);
  EXPECT_GT(syntax.diagnostics[0].line, 0);
}

TEST(ProfileFile, MoreProfilesThanTheLimitIsOneClearErrorBeforeAnyIsParsed) {
  std::string text = kValid;
  // Profiles past the limit that would each be an error of their own if they were parsed.
  for (std::size_t i = 0; i + 1 < kMaxProfiles; ++i) text += "  - {name: bad" + std::to_string(i) + "}\n";
  const LoadResult r = parse_profile_text(text, "big.yaml");
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.error_count(), 1u) << r.report().substr(0, 400);
  const Diagnostic& d = r.diagnostics.front();
  EXPECT_EQ(d.key, "profiles");
  EXPECT_EQ(d.line, 11);
  EXPECT_NE(d.message.find(std::to_string(kMaxProfiles + 1) + " profiles: at most " +
                           std::to_string(kMaxProfiles)),
            std::string::npos)
      << d.message;
}

TEST(ProfileFile, AFileBeyondTheSizeLimitIsRefusedBeforeItIsParsed) {
  const auto path = test::scratch_dir("big") / "big.yaml";
  {
    std::ofstream out(path);
    out << kValid;
    const std::string comment = "# " + std::string(1000, 'x') + "\n";
    while (std::size_t(out.tellp()) <= kMaxProfileFileBytes) out << comment;
  }
  const LoadResult r = load_profile_file(path.string());
  ASSERT_FALSE(r.ok());
  ASSERT_EQ(r.error_count(), 1u);
  EXPECT_EQ(r.diagnostics.front().file, path.string());
  EXPECT_NE(r.diagnostics.front().message.find("a profile file may have at most"), std::string::npos)
      << r.diagnostics.front().message;
}

TEST(ProfileFile, ADeviceOrAFolderIsRefusedByWhatItIsNotReadToTheEnd) {
  // /dev/zero has size 0 by stat and no end: it must be refused, not read until memory runs out.
  for (const auto& [path, kind] : {std::pair{std::string("/dev/zero"), "a character device"},
                                   std::pair{test::scratch_dir("folder").string(), "a folder"}}) {
    const LoadResult r = load_profile_file(path);
    ASSERT_FALSE(r.ok()) << path;
    EXPECT_NE(
        r.diagnostics.front().message.find(std::string("it is ") + kind + ", not a regular file"),
        std::string::npos)
        << r.diagnostics.front().message;
  }
}

TEST(ProfileFile, DiagnosticReadsLikeACompilerMessage) {
  Diagnostic d;
  d.file = "p.yaml";
  d.line = 4;
  d.column = 7;
  d.key = "profiles[0].name";
  d.message = "must not be empty";
  EXPECT_EQ(d.to_string(), "p.yaml:4:7: error: profiles[0].name: must not be empty");
}

TEST(ProfileFile, WriteThenParseReproducesTheFile) {
  const LoadResult r = parse_profile_text(kValid, "valid.yaml");
  ASSERT_TRUE(r.ok());
  const std::string text = write_profile_text(*r.file);
  const LoadResult back = parse_profile_text(text, "written.yaml");
  ASSERT_TRUE(back.ok()) << back.report() << "\n" << text;
  EXPECT_EQ(*back.file, *r.file) << text;
  EXPECT_EQ(text.rfind("format: slamadapt-profiles/1", 0), 0u) << text;
}

TEST(ProfileFile, EnergySourceIsRaplOrModelled) {
  std::string text = kValid;
  text.insert(text.find("divergence:"), "  energy_source: rapl\n");
  const LoadResult ok = parse_profile_text(text, "rapl.yaml");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ok.file->provenance.energy_source, "rapl");
  EXPECT_EQ(parse_profile_text(kValid, "none.yaml").file->provenance.energy_source, "");

  std::string bad = kValid;
  bad.insert(bad.find("divergence:"), "  energy_source: measured\n");
  const LoadResult r = parse_profile_text(bad, "bad.yaml");
  EXPECT_FALSE(r.ok());
  const Diagnostic* d = find_diag(r, "provenance.energy_source", "expected rapl or modelled");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->line, 8);
}

TEST(ProfileFile, RoundTripIsExactForSeededRandomFiles) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> small(1, 6);
  const std::vector<std::string> awkward = {"true", "007", "null", "a: b", "- x", "#hash", "",
                                            "quote\"d", "multi\nline", "1e5", "ünïcode"};
  for (int trial = 0; trial < 50; ++trial) {
    ProfileFile f;
    // (Built with append: gcc 12 -O3 gives a false -Wrestrict on "literal" + std::string.)
    f.pipeline = awkward[rng() % awkward.size()];
    f.pipeline.append("p");
    f.provenance.dataset = "d";
    f.provenance.dataset.append(awkward[rng() % awkward.size()]);
    f.provenance.method = "m";
    f.provenance.date = "2026";
    f.provenance.command = awkward[rng() % awkward.size()];
    if (trial % 4 == 0) {
      f.divergence.intensity = "kl";
      f.divergence.depth = "emd";
      f.divergence.statistic = "max";
    } else if (trial % 4 == 1) {
      policies::StatisticSpec spec;
      spec.window_frames = small(rng);
      spec.quantile = 0.5 + 0.5 * unit(rng);
      f.divergence = DivergenceInfo::for_window_bounds("intensity_kl", "depth_kl",
                                                       policies::DivergenceStride::kKept, spec);
      f.divergence.bound_window_s = 0.5 + unit(rng);
      f.divergence.bound_quantile = 0.9;
    }
    if (trial % 3 == 1) f.provenance.energy_source = trial % 2 ? "rapl" : "modelled";
    if (trial % 5 == 2) f.run.down_margin = 0.5 + 0.5 * unit(rng);
    if (trial % 5 >= 2) f.run.down_dwell_s = 3.0 * unit(rng);
    if (trial % 5 == 3) f.run.gate = std::string("g").append(awkward[rng() % awkward.size()]);
    if (trial % 5 == 4) f.run.switch_cost = trial % 2 ? "energy" : "time";
    f.objectives = {"ate_m", "time_per_frame_ms"};
    const int n = small(rng);
    for (int i = 0; i < n; ++i) {
      Profile p;
      p.name = std::to_string(i);
      p.name.insert(p.name.begin(), 'p');
      p.params["int"] = static_cast<std::int64_t>(rng() % 2000) - 1000;
      p.params["real"] = (unit(rng) - 0.5) * std::pow(10.0, small(rng) * 20 - 70);
      p.params["whole_real"] = 3.0;
      p.params["flag"] = trial % 3 == 0;
      p.params["text"] = awkward[rng() % awkward.size()];
      // A front: time grows and ATE falls with the bound, so nothing is dominated.
      p.ms_bound = {0.1 * (i + 1) + unit(rng) * 0.01, 0.1 * (i + 1)};
      p.metrics.ate_m = 0.1 / (i + 1) + unit(rng) * 1e-3;
      p.metrics.time_per_frame_ms = 10.0 * (i + 1) + unit(rng);
      if (i % 2 == 0) p.metrics.memory_mb = unit(rng) * 1000;
      if (i % 3 == 0) p.metrics.energy_j_per_frame = unit(rng);
      if (i % 4 == 0) p.metrics.rpe_m = unit(rng);
      if (i % 2 == 1) p.keep_fraction = 0.1 + 0.9 * unit(rng);
      f.profiles.push_back(p);
    }
    const std::string text = write_profile_text(f);
    const LoadResult back = parse_profile_text(text, "random.yaml");
    ASSERT_TRUE(back.ok()) << back.report() << "\n" << text;
    EXPECT_EQ(*back.file, f) << text;
  }
}

TEST(ProfileFile, LoadsFromDiskAndThrowsWithTheFullReport) {
  const auto dir = test::scratch_dir("disk");
  const std::string good = (dir / "good.yaml").string();
  const std::string bad = (dir / "bad.yaml").string();
  ProfileFile f = *parse_profile_text(kValid, "valid.yaml").file;
  write_profile_file(good, f);
  std::vector<Diagnostic> warnings;
  EXPECT_EQ(load_profile_file_or_throw(good, nullptr, &warnings), f);
  EXPECT_TRUE(warnings.empty());
  {
    std::ofstream out(bad);
    out << "format: slamadapt-profiles/1\npipeline: \"\"\nprofiles: []\n";
  }
  try {
    (void)load_profile_file_or_throw(bad);
    FAIL() << "expected ProfileFileError";
  } catch (const ProfileFileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml:2:"), std::string::npos) << what;
    EXPECT_NE(what.find("profiles: must hold at least one profile"), std::string::npos) << what;
    EXPECT_GE(e.diagnostics().size(), 3u);  // empty pipeline, no provenance/objectives, no profiles
  }
  const LoadResult missing = load_profile_file((dir / "nope.yaml").string());
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.report().find("cannot open"), std::string::npos);
  EXPECT_THROW(write_profile_file((dir / "no_dir" / "x.yaml").string(), f), std::runtime_error);
}

TEST(ProfileFile, SwitchCostIsTheMostExpensiveChangedParameter) {
  const PipelineInfo info = kinfu_like();
  const slam::ParamSet a = {{"icp_iterations", std::int64_t{4}}, {"voxel_size_m", 0.02}};
  slam::ParamSet b = a;
  EXPECT_EQ(switch_cost(a, b, info.params), slam::ApplyMode::kLive);
  b["icp_iterations"] = std::int64_t{8};
  EXPECT_EQ(switch_cost(a, b, info.params), slam::ApplyMode::kLive);
  b["voxel_size_m"] = 0.01;
  EXPECT_EQ(switch_cost(a, b, info.params), slam::ApplyMode::kResample);
  b["mode"] = std::string("fast");  // the default: no change
  EXPECT_EQ(switch_cost(a, b, info.params), slam::ApplyMode::kResample);
  b["mode"] = std::string("accurate");
  EXPECT_EQ(switch_cost(a, b, info.params), slam::ApplyMode::kReinit);
  EXPECT_EQ(switch_cost(a, {{"unknown", 1.0}}, info.params), slam::ApplyMode::kReinit);
}

}  // namespace
}  // namespace slamadapt::profiles

namespace slamadapt::profiles {
namespace {

std::string with_divergence(const std::string& section) {
  std::string text = kValid;
  const std::string old = "divergence: {intensity: kl, depth: kl, statistic: p95}";
  text.replace(text.find(old), old.size(), section);
  return text;
}

TEST(ProfileFile, ReadsWindowBoundsAndKeepFraction) {
  std::string text = with_divergence(
      "divergence: {intensity: intensity_kl, depth: depth_kl, stride: kept, statistic: "
      "window_quantile, window_frames: 5, quantile: 0.75, bound: {window_s: 1.0, quantile: 0.9}}");
  text.replace(text.find("    ms_bound: {intensity: 0.2"), 0, "    keep_fraction: 0.5\n");
  const LoadResult r = parse_profile_text(text, "w.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  const DivergenceInfo& d = r.file->divergence;
  EXPECT_TRUE(d.window_bounds());
  EXPECT_EQ(d.stride, "kept");
  EXPECT_EQ(d.window_frames, 5);
  EXPECT_EQ(d.quantile, 0.75);
  EXPECT_EQ(d.bound_window_s, 1.0);
  EXPECT_EQ(d.bound_quantile, 0.9);
  ASSERT_TRUE(d.statistic_spec());
  EXPECT_TRUE(d.statistic_spec()->same_as(policies::StatisticSpec{}));
  EXPECT_EQ(r.file->profiles[0].keep_fraction, 0.5);
  EXPECT_FALSE(r.file->profiles[1].keep_fraction);
  const LoadResult back = parse_profile_text(write_profile_text(*r.file), "back.yaml");
  ASSERT_TRUE(back.ok()) << back.report();
  EXPECT_EQ(*back.file, *r.file);
}

TEST(ProfileFile, ReportsEveryProblemOfAWindowBoundSection) {
  const LoadResult r = parse_profile_text(
      with_divergence("divergence: {intensity: intensity_kl, depth: depth_kl, statistic: "
                      "window_quantile, quantile: 1.5, bound: {window_s: 0}}"),
      "bad.yaml");
  EXPECT_FALSE(r.ok());
  EXPECT_NE(find_diag(r, "divergence.stride", "missing"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "divergence.window_frames", "missing"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "divergence.quantile", "(0, 1]"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "divergence.bound.window_s", "> 0"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "divergence.bound", "quantile"), nullptr) << r.report();
  const LoadResult stride = parse_profile_text(
      with_divergence("divergence: {intensity: kl, depth: kl, stride: every, statistic: raw}"),
      "s.yaml");
  EXPECT_NE(find_diag(stride, "divergence.stride", "kept or consecutive"), nullptr)
      << stride.report();
  const LoadResult window_on_max = parse_profile_text(
      with_divergence("divergence: {intensity: kl, depth: kl, statistic: max, window_frames: 5}"),
      "m.yaml");
  EXPECT_NE(find_diag(window_on_max, "divergence.window_frames", "only with"), nullptr)
      << window_on_max.report();
  std::string keep = kValid;
  keep.replace(keep.find("    ms_bound: {intensity: 0.2"), 0, "    keep_fraction: 0\n");
  const LoadResult k = parse_profile_text(keep, "k.yaml");
  EXPECT_NE(find_diag(k, "profiles[0].keep_fraction", "(0, 1]"), nullptr) << k.report();
}

TEST(ProfileFile, ReadsAndWritesHowARunShouldUseItsProfiles) {
  const std::string section = "divergence: {intensity: kl, depth: kl, statistic: p95}";
  const LoadResult none = parse_profile_text(kValid, "none.yaml");
  ASSERT_TRUE(none.ok()) << none.report();
  EXPECT_TRUE(none.file->run.empty());
  const LoadResult r = parse_profile_text(
      with_divergence(section + "\nrun: {gate: \"budget:photometric\", switch_cost: energy, "
                                "down_margin: 0.8, down_dwell_s: 1.0}"),
      "s.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  EXPECT_EQ(r.file->run.gate, "budget:photometric");
  EXPECT_EQ(r.file->run.switch_cost, "energy");
  EXPECT_EQ(r.file->run.down_margin, 0.8);
  EXPECT_EQ(r.file->run.down_dwell_s, 1.0);
  const std::string text = write_profile_text(*r.file);
  EXPECT_NE(text.find("run:"), std::string::npos) << text;
  const LoadResult back = parse_profile_text(text, "back.yaml");
  ASSERT_TRUE(back.ok()) << back.report();
  EXPECT_EQ(*back.file, *r.file);
  // One of the two alone is fine; bad values and unknown keys are errors naming the key.
  const LoadResult one = parse_profile_text(with_divergence(section + "\nrun: {down_dwell_s: 2}"), "o.yaml");
  ASSERT_TRUE(one.ok()) << one.report();
  EXPECT_FALSE(one.file->run.down_margin);
  EXPECT_TRUE(one.file->run.gate.empty());
  const LoadResult bad = parse_profile_text(
      with_divergence(section + "\nrun: {gate: \"\", switch_cost: money, down_margin: 1.5, "
                                "down_dwell_s: -1, min_dwell: 2}"),
      "bad.yaml");
  EXPECT_FALSE(bad.ok());
  EXPECT_NE(find_diag(bad, "run.gate", ""), nullptr) << bad.report();
  EXPECT_NE(find_diag(bad, "run.switch_cost", "expected time or energy"), nullptr) << bad.report();
  EXPECT_NE(find_diag(bad, "run.down_margin", "(0, 1]"), nullptr) << bad.report();
  EXPECT_NE(find_diag(bad, "run.down_dwell_s", ">= 0"), nullptr) << bad.report();
  EXPECT_NE(find_diag(bad, "run", "min_dwell"), nullptr) << bad.report();
}

TEST(DivergenceMismatch, NamesBothWhenMeasureStrideOrStatisticDiffer) {
  const DivergenceInfo file = DivergenceInfo::for_window_bounds(
      "intensity_kl", "depth_kl", policies::DivergenceStride::kKept, policies::StatisticSpec{});
  RunDivergence run{"intensity_kl", "depth_kl", policies::DivergenceStride::kKept, {}};
  EXPECT_EQ(divergence_mismatch(file, run, "f.yaml"), "");

  RunDivergence other_measure = run;
  other_measure.intensity = "emd";
  const std::string m = divergence_mismatch(file, other_measure, "f.yaml");
  EXPECT_NE(m.find("f.yaml: the bounds were measured as intensity_kl/depth_kl, stride kept, "
                   "statistic q0.75w5; this run compares emd/depth_kl"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find("(measure differ)"), std::string::npos) << m;

  RunDivergence other_stride = run;
  other_stride.stride = policies::DivergenceStride::kConsecutive;
  const std::string s = divergence_mismatch(file, other_stride, "f.yaml");
  EXPECT_NE(s.find("stride consecutive"), std::string::npos) << s;
  EXPECT_NE(s.find("(stride differ)"), std::string::npos) << s;

  RunDivergence other_statistic = run;
  other_statistic.statistic.statistic = policies::DivergenceStatistic::kRaw;
  const std::string q = divergence_mismatch(file, other_statistic, "f.yaml");
  EXPECT_NE(q.find("statistic q0.75w5"), std::string::npos) << q;
  EXPECT_NE(q.find("statistic raw"), std::string::npos) << q;
  other_statistic.statistic = {policies::DivergenceStatistic::kWindowQuantile, 9, 0.75};
  EXPECT_NE(divergence_mismatch(file, other_statistic, "f.yaml"), "");

  // Whole-stream bounds (older files): compared by measure only; no section: nothing to compare.
  DivergenceInfo old;
  old.intensity = "intensity_kl";
  old.depth = "depth_kl";
  old.statistic = "max";
  EXPECT_EQ(divergence_mismatch(old, other_statistic, "old.yaml"), "");
  EXPECT_NE(divergence_mismatch(old, other_measure, "old.yaml"), "");
  EXPECT_EQ(divergence_mismatch(DivergenceInfo{}, other_measure, "none.yaml"), "");
}

}  // namespace
}  // namespace slamadapt::profiles

#include "slamadapt/profiles/profile_loader.hpp"

namespace slamadapt::profiles {
namespace {

TEST(ProfileLoader, APlaylistMatchesAsItsFirstPart) {
  const std::string tum = "tum:/work/shared/data/tum_fr1_rpy (TUM RGB-D folder ...)";
  for (const std::string first : {"tum:/work/shared/data/tum_fr1_rpy", "synthetic:handheld"}) {
    std::string playlist = "concat:";
    playlist.append(first).append(",tum:/x/tum_fr1_rpy_b");
    EXPECT_EQ(provenance_match(tum, playlist),
              provenance_match(tum, first))
        << first;
  }
  EXPECT_GT(provenance_match(tum, "concat:tum:/a,tum:/b"), 0);
  EXPECT_EQ(provenance_match("synthetic:handheld", "concat:tum:/a,tum:/b"), 0);
}

}  // namespace
}  // namespace slamadapt::profiles

namespace slamadapt::profiles {
namespace {

std::string with_camera(const std::string& camera_line) {
  std::string text = kValid;
  text.replace(text.find("divergence:"), 0, camera_line + "\n");
  return text;
}

TEST(ProfileFileCamera, TheCameraSectionRoundTrips) {
  const LoadResult r = parse_profile_text(
      with_camera("camera: {width: 640, height: 480, fx: 525, fy: 524.5, cx: 319.5, cy: 239.5}"),
      "cam.yaml", nullptr);
  ASSERT_TRUE(r.ok()) << r.report();
  const CameraInfo expected{640, 480, 525, 524.5, 319.5, 239.5};
  EXPECT_EQ(r.file->camera, expected);
  const LoadResult back = parse_profile_text(write_profile_text(*r.file), "back.yaml", nullptr);
  ASSERT_TRUE(back.ok()) << back.report();
  EXPECT_EQ(back.file->camera, expected);
}

TEST(ProfileFileCamera, ABadCameraIsRefusedNamingTheKey) {
  const LoadResult missing = parse_profile_text(
      with_camera("camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5}"), "c.yaml", nullptr);
  EXPECT_NE(find_diag(missing, "camera"), nullptr) << missing.report();
  const LoadResult zero = parse_profile_text(
      with_camera("camera: {width: 0, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5}"), "c.yaml",
      nullptr);
  EXPECT_NE(find_diag(zero, "camera.width"), nullptr) << zero.report();
  const LoadResult half = parse_profile_text(
      with_camera("camera: {width: 640.5, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5}"),
      "c.yaml", nullptr);
  EXPECT_NE(find_diag(half, "camera.width", "whole number"), nullptr) << half.report();
}

}  // namespace
}  // namespace slamadapt::profiles

namespace slamadapt::profiles {
namespace {

std::string with_difficulty(const std::string& section) {
  std::string text = kValid;
  text.replace(text.find("divergence:"), 0, section + "\n");
  return text;
}

TEST(ProfileFile, ReadsAndWritesTheRecordingsDifficulty) {
  const LoadResult r = parse_profile_text(
      with_difficulty("difficulty: {frames: 240, intensity: {p50: 0.1, p95: 0.4, max: 0.9}, "
                      "depth: {p50: 0.01, p95: 0.02, max: 0.05}}"),
      "d.yaml");
  ASSERT_TRUE(r.ok()) << r.report();
  const DifficultyInfo& d = r.file->difficulty;
  EXPECT_EQ(d.frames, 240);
  EXPECT_EQ(d.intensity, (DifficultyRange{0.1, 0.4, 0.9}));
  EXPECT_EQ(d.depth, (DifficultyRange{0.01, 0.02, 0.05}));
  const std::string text = write_profile_text(*r.file);
  const LoadResult back = parse_profile_text(text, "back.yaml");
  ASSERT_TRUE(back.ok()) << back.report() << text;
  EXPECT_EQ(*back.file, *r.file) << text;
  // A file without the section has none, and writes none.
  const LoadResult plain = parse_profile_text(kValid, "plain.yaml");
  ASSERT_TRUE(plain.ok());
  EXPECT_TRUE(plain.file->difficulty.empty());
  EXPECT_EQ(write_profile_text(*plain.file).find("difficulty"), std::string::npos);
}

TEST(ProfileFile, ReportsEveryProblemOfADifficultySection) {
  const LoadResult r = parse_profile_text(
      with_difficulty("difficulty: {frames: 2.5, intensity: {p50: 0.5, p95: 0.4, max: 0.9}, "
                      "depth: {p50: -1, p95: .nan}}"),
      "bad.yaml");
  EXPECT_FALSE(r.ok());
  EXPECT_NE(find_diag(r, "difficulty.frames", "whole number"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "difficulty.intensity", "p50 <= p95 <= max"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "difficulty.depth.p50", ">= 0"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "difficulty.depth.p95", ">= 0"), nullptr) << r.report();
  EXPECT_NE(find_diag(r, "difficulty.depth", "max"), nullptr) << r.report();
  const LoadResult unknown = parse_profile_text(
      with_difficulty("difficulty: {frames: 3, intensity: {p50: 0, p95: 0, max: 0}, "
                      "depth: {p50: 0, p95: 0, max: 0}, speed: 1}"),
      "u.yaml");
  EXPECT_NE(find_diag(unknown, "difficulty.speed"), nullptr) << unknown.report();
}

}  // namespace
}  // namespace slamadapt::profiles
