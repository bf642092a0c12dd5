// Bad TUM input, each case built in a scratch folder from a few real fr1_rpy frames, then damaged.
// Each must give a message naming the file and what is wrong; a bad frame is skipped and counted,
// the good ones around it still arrive.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "slamadapt/runtime/sources/sources.hpp"
#include "test_data.hpp"

namespace slamadapt::runtime {
namespace {

namespace fs = std::filesystem;

// Copies the first `n` colour and depth entries (and all ground truth) of fr1_rpy into `dir`.
struct Fixture {
  fs::path dir;
  std::vector<std::string> rgb_lines, depth_lines;  // "stamp rgb/stamp.png"

  Fixture(const std::string& name, int n) : dir(test::scratch_dir(name)) {
    const fs::path src = test::data_path("tum_fr1_rpy");
    fs::create_directories(dir / "rgb");
    fs::create_directories(dir / "depth");
    copy_list(src, "rgb.txt", n, rgb_lines);
    copy_list(src, "depth.txt", n, depth_lines);
    fs::copy_file(src / "groundtruth.txt", dir / "groundtruth.txt");
    write_lists();
  }

  void copy_list(const fs::path& src, const std::string& list, int n, std::vector<std::string>& lines) {
    std::ifstream in(src / list);
    std::string line;
    while (std::getline(in, line) && int(lines.size()) < n) {
      if (line.empty() || line[0] == '#') continue;
      lines.push_back(line);
      const std::string file = line.substr(line.find(' ') + 1);
      fs::copy_file(src / file, dir / file);
    }
  }

  void write_lists() const {
    for (const auto& [name, lines] : {std::pair{"rgb.txt", &rgb_lines}, std::pair{"depth.txt", &depth_lines}}) {
      std::ofstream out(dir / name);
      out << "# test fixture\n# timestamp filename\n";
      for (const auto& l : *lines) out << l << "\n";
    }
  }

  [[nodiscard]] fs::path file_of(const std::string& line) const { return dir / line.substr(line.find(' ') + 1); }
  [[nodiscard]] std::string uri() const { return "tum:" + dir.string(); }
};

struct Pulled {
  int frames = 0;
  std::vector<std::string> skip_reasons;
};

Pulled pull_all(FrameSource& source) {
  Pulled p;
  Frame frame;
  for (;;) {
    const PullResult r = source.next(frame);
    if (r.status == PullStatus::kEnd) break;
    EXPECT_NE(r.status, PullStatus::kFailed) << r.reason;
    if (r.status == PullStatus::kFailed) break;
    if (r.status == PullStatus::kSkipped) p.skip_reasons.push_back(r.reason);
    if (r.status == PullStatus::kFrame) ++p.frames;
  }
  return p;
}

std::string open_error(const std::string& uri, const SourceOptions& options = {}) {
  try {
    (void)open_source(uri, options);
  } catch (const SourceError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no SourceError for " << uri;
  return {};
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(TumBadInput, MissingImageFileIsSkippedAndCounted) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("missing", 5);
  const fs::path victim = fx.file_of(fx.rgb_lines[2]);
  fs::remove(victim);
  auto source = open_source(fx.uri());
  const Pulled p = pull_all(*source);
  EXPECT_EQ(p.frames, 4);
  ASSERT_EQ(p.skip_reasons.size(), 1u);
  EXPECT_TRUE(contains(p.skip_reasons[0], victim.string())) << p.skip_reasons[0];
  EXPECT_TRUE(contains(p.skip_reasons[0], "missing")) << p.skip_reasons[0];
  EXPECT_EQ(source->counters().skipped, 1);
  EXPECT_EQ(source->counters().delivered, 4);
}

TEST(TumBadInput, CorruptPngIsSkippedAndCounted) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("corrupt", 4);
  const fs::path victim = fx.file_of(fx.depth_lines[1]);
  {
    // Overwrite the header and the start of the image data with garbage.
    std::fstream f(victim, std::ios::in | std::ios::out | std::ios::binary);
    const std::string garbage(4096, '\x5a');
    f.seekp(0);
    f.write(garbage.data(), std::streamsize(garbage.size()));
  }
  auto source = open_source(fx.uri());
  const Pulled p = pull_all(*source);
  EXPECT_EQ(p.frames, 3);
  ASSERT_EQ(p.skip_reasons.size(), 1u);
  EXPECT_TRUE(contains(p.skip_reasons[0], victim.string())) << p.skip_reasons[0];
  EXPECT_TRUE(contains(p.skip_reasons[0], "corrupt or truncated")) << p.skip_reasons[0];
}

TEST(TumBadInput, TruncatedPngIsSkippedAndCounted) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("truncated", 4);
  const fs::path victim = fx.file_of(fx.rgb_lines[3]);
  fs::resize_file(victim, fs::file_size(victim) / 3);
  auto source = open_source(fx.uri());
  const Pulled p = pull_all(*source);
  EXPECT_EQ(p.frames, 3);
  ASSERT_EQ(p.skip_reasons.size(), 1u);
  EXPECT_TRUE(contains(p.skip_reasons[0], victim.string())) << p.skip_reasons[0];
  EXPECT_TRUE(contains(p.skip_reasons[0], "corrupt or truncated")) << p.skip_reasons[0];
  EXPECT_EQ(source->counters().skipped, 1);
}

TEST(TumBadInput, EightBitDepthImageIsSkippedWithTheReason) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("depth8", 3);
  const fs::path victim = fx.file_of(fx.depth_lines[0]);
  cv::Mat d16 = cv::imread(victim.string(), cv::IMREAD_UNCHANGED), d8;
  d16.convertTo(d8, CV_8U, 1.0 / 256.0);
  ASSERT_TRUE(cv::imwrite(victim.string(), d8));
  auto source = open_source(fx.uri());
  const Pulled p = pull_all(*source);
  EXPECT_EQ(p.frames, 2);
  ASSERT_EQ(p.skip_reasons.size(), 1u);
  EXPECT_TRUE(contains(p.skip_reasons[0], victim.string())) << p.skip_reasons[0];
  EXPECT_TRUE(contains(p.skip_reasons[0], "8-bit")) << p.skip_reasons[0];
  EXPECT_TRUE(contains(p.skip_reasons[0], "expected 16-bit")) << p.skip_reasons[0];
}

TEST(TumBadInput, MalformedListLineNamesFileAndLine) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("malformed", 5);
  fx.rgb_lines[2] = "12x4.5 " + fx.rgb_lines[2].substr(fx.rgb_lines[2].find(' ') + 1);
  fx.depth_lines[3] = fx.depth_lines[3].substr(0, fx.depth_lines[3].find(' '));  // no file name
  fx.write_lists();
  const std::string message = open_error(fx.uri());
  // Two comment lines, then entries: the bad rgb entry is on line 5.
  EXPECT_TRUE(contains(message, (fx.dir / "rgb.txt").string() + ":5:")) << message;
  EXPECT_TRUE(contains(message, "'12x4.5' is not a number")) << message;

  // Going on: the bad lines are skipped, reported, and the other frames still arrive.
  SourceOptions lenient;
  lenient.skip_bad_list_lines = true;
  auto source = open_source(fx.uri(), lenient);
  ASSERT_EQ(source->info().warnings.size(), 2u);
  EXPECT_TRUE(contains(source->info().warnings[1], (fx.dir / "depth.txt").string() + ":6:"))
      << source->info().warnings[1];
  EXPECT_TRUE(contains(source->info().warnings[1], "found 0")) << source->info().warnings[1];
  EXPECT_EQ(pull_all(*source).frames, 3);  // 4 colour x 4 depth entries, of which 3 pair up
}

TEST(TumBadInput, TimestampsOutOfOrderNameFileAndLine) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("order", 5);
  std::swap(fx.depth_lines[1], fx.depth_lines[2]);
  fx.write_lists();
  const std::string message = open_error(fx.uri());
  EXPECT_TRUE(contains(message, (fx.dir / "depth.txt").string() + ":5:")) << message;
  EXPECT_TRUE(contains(message, "out of order")) << message;
  SourceOptions lenient;
  lenient.skip_bad_list_lines = true;
  auto source = open_source(fx.uri(), lenient);
  EXPECT_EQ(source->info().warnings.size(), 1u);
  EXPECT_EQ(pull_all(*source).frames, 4);
}

TEST(TumBadInput, EmptyFolderSaysSo) {
  const fs::path dir = test::scratch_dir("empty");
  const std::string message = open_error("tum:" + dir.string());
  EXPECT_TRUE(contains(message, dir.string())) << message;
  EXPECT_TRUE(contains(message, "empty")) << message;
  EXPECT_TRUE(contains(message, "rgb.txt")) << message;
}

TEST(TumBadInput, ListsWithoutEntriesSaySo) {
  const fs::path dir = test::scratch_dir("nolines");
  std::ofstream(dir / "rgb.txt") << "# color images\n";
  std::ofstream(dir / "depth.txt") << "# depth maps\n";
  const std::string message = open_error("tum:" + dir.string());
  EXPECT_TRUE(contains(message, (dir / "rgb.txt").string())) << message;
  EXPECT_TRUE(contains(message, "lists no images")) << message;
}

TEST(TumBadInput, WrongSourceStringsSayWhatIsWrong) {
  EXPECT_TRUE(contains(open_error("fr1_rpy"), "expected SCHEME:TARGET"));
  EXPECT_TRUE(contains(open_error("kinect:/dev/video0"), "unknown scheme 'kinect'"));
  EXPECT_TRUE(contains(open_error("tum:/no/such/folder"), "/no/such/folder does not exist"));
  EXPECT_TRUE(contains(open_error("tum:"), "no folder given"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?intrinsics=fr9"), "bad value 'fr9' for 'intrinsics'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?seed=3"), "unknown option 'seed'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?playback"), "malformed option 'playback'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?speed=-1"), "bad value '-1' for 'speed'"));
}

}  // namespace
}  // namespace slamadapt::runtime
