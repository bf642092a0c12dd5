// The default `slamadapt run` (no --source: the demo, docs/runtime.md "The default run"), end to
// end with the real runtime, the real synthetic source and the built-in SLAM: profile switches up
// at the fast stretches of synthetic:alternating and down in the slow ones, within the dwell
// times and without thrashing; the small simulated battery runs low and the budget follows it;
// the timeline plot shows the bands, the bound and each switch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "slamadapt/runtime/report/run_traces.hpp"
#include "spawn_program.hpp"
#include "test_data.hpp"

namespace {

namespace fs = std::filesystem;

const std::string kProgram = std::string(SLAMADAPT_BINARY_DIR) + "/runtime/slamadapt";

using slamadapt::test::slurp;

struct Switch {
  double t_s = 0.0;
  std::string from, to, reason;
};

std::vector<Switch> switches_of(const fs::path& events_jsonl) {
  std::vector<Switch> out;
  std::ifstream in(events_jsonl);
  std::string line;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    if (j.at("kind") != "profile_switch") continue;
    const std::string reason = j.at("reason").get<std::string>();
    out.push_back({j.at("t_s").get<double>(), j.at("from_profile").get<std::string>(),
                   j.at("to_profile").get<std::string>(), reason.substr(0, reason.find(':'))});
  }
  return out;
}

// synthetic:alternating: slow on [6k, 6k + 4) s, 5x faster on [6k + 4, 6k + 6) s.
bool in_fast_stretch(double t_s) { return std::fmod(t_s, 6.0) >= 4.0; }
/// The start of the last fast stretch at or before t_s (negative before the first).
double fast_start_before(double t_s) {
  const double start = 6.0 * std::floor(t_s / 6.0) + 4.0;
  return start <= t_s ? start : start - 6.0;
}

constexpr double kMinDwellS = 1.0;   // RuntimeOptions' default
constexpr double kDownDwellS = 2.0;  // the demo's --down-dwell

// One run of the demo serves every check (CTest runs each TEST in its own process, and the run
// takes about a minute here): each check is a function, called under its own SCOPED_TRACE.
void check_says_what_it_runs_and_uses_the_alternating_profiles([[maybe_unused]] const fs::path& dir, const fs::path& out) {
  const std::string stdout_text = slurp(dir / "stdout.txt");
  EXPECT_NE(stdout_text.find("no --source: the demo, i.e. slamadapt run --source "
                             "'synthetic:alternating?frames=600'"),
            std::string::npos)
      << stdout_text;
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_NE(summary.at("profiles_file").get<std::string>().find("kinfu-synthetic-alternating.yaml"),
            std::string::npos);
  EXPECT_EQ(summary.at("frames").at("in").get<int>(), 600);
  // This machine has no powercap: the energy is the battery model's, and the summary says so.
  const std::string source = summary.at("energy_source").get<std::string>();
  EXPECT_TRUE(source == "rapl" || source == "modelled") << source;
  if (!fs::exists("/sys/class/powercap")) {
    EXPECT_EQ(source, "modelled");
  }
}

void check_switches_up_in_fast_and_down_in_slow_stretches([[maybe_unused]] const fs::path& dir, const fs::path& out) {
  const std::vector<Switch> sw = switches_of(out / "events.jsonl");
  int up = 0, down = 0;
  for (const Switch& s : sw) {
    if (s.reason == "bound_exceeded") {
      ++up;
      EXPECT_EQ(s.from, "light");
      EXPECT_EQ(s.to, "robust");
      // Up at a fast stretch: within the minimum dwell of its start (the statistic needs a few
      // kept frames), so never in a slow stretch.
      const double since_fast = s.t_s - fast_start_before(s.t_s);
      EXPECT_TRUE(in_fast_stretch(s.t_s)) << "up at " << s.t_s;
      EXPECT_LE(since_fast, kMinDwellS) << "up at " << s.t_s << " s, " << since_fast
                                        << " s after the fast stretch began";
    } else if (s.reason == "calm") {
      ++down;
      EXPECT_EQ(s.from, "robust");
      EXPECT_EQ(s.to, "light");
      EXPECT_FALSE(in_fast_stretch(s.t_s)) << "down at " << s.t_s << " s, in a fast stretch";
    } else {
      ADD_FAILURE() << "unexpected switch reason '" << s.reason << "' at " << s.t_s;
    }
  }
  EXPECT_GE(up, 1);
  EXPECT_GE(down, 1);
  // Down only after the calm dwell since the switch up.
  for (std::size_t i = 1; i < sw.size(); ++i) {
    if (sw[i].reason == "calm") {
      EXPECT_GE(sw[i].t_s - sw[i - 1].t_s, kDownDwellS) << sw[i].t_s;
    }
  }
}

void check_no_thrashing([[maybe_unused]] const fs::path& dir, const fs::path& out) {
  const std::vector<Switch> sw = switches_of(out / "events.jsonl");
  // No more than one switch per minimum dwell ...
  for (std::size_t i = 1; i < sw.size(); ++i) {
    EXPECT_GE(sw[i].t_s - sw[i - 1].t_s, kMinDwellS) << sw[i - 1].t_s << " then " << sw[i].t_s;
  }
  // ... and no more switches than the stream has changes of pace (at 4, 6, 10, 12, 16, 18 s).
  EXPECT_LE(sw.size(), 6u);
  // Alternating directions: up, down, up, ...
  for (std::size_t i = 0; i < sw.size(); ++i) {
    EXPECT_EQ(sw[i].reason, i % 2 == 0 ? "bound_exceeded" : "calm") << "switch " << i;
  }
}

void check_battery_runs_low_and_budget_follows([[maybe_unused]] const fs::path& dir, const fs::path& out) {
  const auto rows = slamadapt::runtime::read_frame_rows((out / "frames.csv").string());
  ASSERT_EQ(rows.size(), 600u);
  EXPECT_GT(rows.front().battery_soc, 0.95);
  EXPECT_LT(rows.back().battery_soc, 0.3);  // below the budget's knee (0.3) before the end
  // Above the knee the budget is the keep fraction asked for; below it the battery cuts it.
  EXPECT_NEAR(rows.front().keep_fraction, 0.5, 1e-9);
  EXPECT_LT(rows.back().keep_fraction, 0.5 - 0.05);
  const auto summary = nlohmann::json::parse(slurp(out / "summary.json"));
  EXPECT_LT(summary.at("energy").at("final_state_of_charge").get<double>(), 0.3) << summary.dump(2);
}

void check_plot_shows_the_bound_and_every_switch([[maybe_unused]] const fs::path& dir, const fs::path& out) {
  const cv::Mat plot = cv::imread((out / "plot.png").string());
  ASSERT_EQ(plot.cols, 1400);
  ASSERT_EQ(plot.rows, 800);
  const auto count = [&](cv::Vec3b bgr, int x0, int x1, int y0, int y1) {
    int n = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = std::max(0, x0); x < std::min(plot.cols, x1); ++x) n += plot.at<cv::Vec3b>(y, x) == bgr;
    }
    return n;
  };
  // The active bound (red steps, plot.cpp kBoundRed) is drawn in both divergence panels.
  EXPECT_GT(count({40, 40, 190}, 0, plot.cols, 88, 400), 200);
  EXPECT_GT(count({40, 40, 190}, 0, plot.cols, 400, 650), 200);
  // Each switch is a vertical line at its time (left margin 90 px, 1280 px of plot width over the
  // stream from the first to the last frame): red for up, green for down.
  const auto rows = slamadapt::runtime::read_frame_rows((out / "frames.csv").string());
  const double t0 = rows.front().t_s, t1 = rows.back().t_s;
  for (const Switch& s : switches_of(out / "events.jsonl")) {
    const int x = 90 + int(std::lround((s.t_s - t0) / (t1 - t0) * 1280));
    const cv::Vec3b colour = s.reason == "calm" ? cv::Vec3b(40, 160, 40) : cv::Vec3b(30, 30, 220);
    EXPECT_GT(count(colour, x - 1, x + 2, 88, 780), 40) << "no line for the switch at " << s.t_s;
  }
}

TEST(DemoRun, SwitchesEachWayAtTheStretchesWithoutThrashingAndShowsBatteryAndPlot) {
  const fs::path dir = slamadapt::test::scratch_dir("demo");
  const fs::path out = dir / "out";
  ASSERT_EQ(slamadapt::test::wait_exit(slamadapt::test::spawn_program(
                kProgram, {"run", "--quiet", "--out", out.string()}, dir)),
            0)
      << slurp(dir / "stderr.txt");
  const auto check = [&](const char* name, void (*f)(const fs::path&, const fs::path&)) {
    SCOPED_TRACE(name);
    f(dir, out);
  };
  check("what it runs", check_says_what_it_runs_and_uses_the_alternating_profiles);
  check("switches", check_switches_up_in_fast_and_down_in_slow_stretches);
  check("no thrashing", check_no_thrashing);
  check("battery and budget", check_battery_runs_low_and_budget_follows);
  check("plot", check_plot_shows_the_bound_and_every_switch);
}

}  // namespace
