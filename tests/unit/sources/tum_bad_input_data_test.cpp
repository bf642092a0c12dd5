// Bad TUM input, each case built in a scratch folder from a few real fr1_rpy frames, then damaged.
// Each must give a message naming the file and what is wrong; a bad frame is skipped and counted,
// the good ones around it still arrive.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "slamadapt/runtime/sources/sources.hpp"
#include "source_pull.hpp"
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

using test::pull_all;
using test::Pulled;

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

TEST(TumBadInput, AFifoOrADeviceWhereAnImageShouldBeIsSkippedNeverWaitedOn) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("fifo", 6);
  const fs::path fifo = fx.file_of(fx.rgb_lines[0]);  // the first: the size probe reads it too
  const fs::path device = fx.file_of(fx.depth_lines[3]);
  fs::remove(fifo);
  fs::remove(device);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink("/dev/zero", device);
  auto source = open_source(fx.uri());
  const Pulled p = pull_all(*source);
  EXPECT_EQ(p.frames, 4);
  ASSERT_EQ(p.skip_reasons.size(), 2u);
  EXPECT_TRUE(contains(p.skip_reasons[0], fifo.string() + ": image file is a FIFO"))
      << p.skip_reasons[0];
  EXPECT_TRUE(contains(p.skip_reasons[1], device.string() + ": image file is a character device"))
      << p.skip_reasons[1];
  EXPECT_EQ(source->counters().skipped, 2);
  EXPECT_EQ(source->info().width, 640) << "the size comes from the first image that decodes";
}

TEST(TumBadInput, AListThatIsADeviceOrAFifoIsRefusedByWhatItIs) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  Fixture fx("fifo_list", 3);
  fs::remove(fx.dir / "depth.txt");
  ASSERT_EQ(::mkfifo((fx.dir / "depth.txt").c_str(), 0600), 0);
  EXPECT_TRUE(contains(open_error(fx.uri()), "depth.txt: cannot open list file: it is a FIFO"))
      << open_error(fx.uri());
  fs::remove(fx.dir / "depth.txt");
  fs::create_symlink("/dev/zero", fx.dir / "depth.txt");
  EXPECT_TRUE(contains(open_error(fx.uri()), "it is a character device, not a regular file"))
      << open_error(fx.uri());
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
  EXPECT_TRUE(contains(open_error("fr1_rpy"), "no such folder; expected a folder or SCHEME:TARGET"));
  EXPECT_TRUE(contains(open_error("kinect:/dev/video0"), "unknown scheme 'kinect'"));
  EXPECT_TRUE(contains(open_error("tum:/no/such/folder"), "/no/such/folder does not exist"));
  EXPECT_TRUE(contains(open_error("tum:"), "no folder given"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?intrinsics=fr9"), "bad value 'fr9' for 'intrinsics'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?seed=3"), "unknown option 'seed'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?playback"), "malformed option 'playback'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?speed=-1"), "key 'speed' '-1': expected a number > 0"));
}

TEST(TumBadInput, EveryNumberOfASourceStringIsStrict) {
  // Each was read by strtod/from_chars before (trailing text, nan) or not a key at all.
  EXPECT_TRUE(contains(open_error("tum:/tmp?speed=2x"), "key 'speed' '2x': expected a number > 0"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?speed=nan"), "key 'speed' 'nan'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?max_frames=-1"), "key 'max_frames' '-1': expected an integer >= 0"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?max_frames=1.5"), "key 'max_frames' '1.5'"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?depth_scale=1000mm"), "key 'depth_scale' '1000mm': expected a number > 0"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?fx=585&fy=585&cx=320"), "key 'cy' missing"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?fx=0&fy=585&cx=320&cy=240"), "key 'fx' '0': expected a number > 0"));
  EXPECT_TRUE(contains(open_error("tum:/tmp?cx=inf&fx=1&fy=1&cy=1"), "key 'cx' 'inf': expected a number"));
  EXPECT_TRUE(contains(open_error("synthetic:drone?frames=-3"), "key 'frames' '-3': expected an integer in [0,"));
  EXPECT_TRUE(contains(open_error("synthetic:drone?rate=30Hz"), "key 'rate' (Hz) '30Hz': expected a number in (0, 10000]"));
  EXPECT_TRUE(contains(open_error("synthetic:drone?width=2"), "key 'width' '2': expected an integer in [8, 4096]"));
  EXPECT_TRUE(contains(open_error("synthetic:drone?fx=585&fy=585&cx=1&cy=1"),
                       "calibration keys (fx, fy, cx, cy, depth_scale, calibration) are for dataset folders"));
  EXPECT_TRUE(contains(open_error("openni2:?depth_scale=1000"), "openni2: sources bring their own intrinsics"));
}

TEST(TumBadInput, CalibrationFilesAreReadStrictly) {
  const fs::path dir = test::scratch_dir("calibration");
  std::ofstream(dir / "ok.txt") << "# fx fy cx cy (pixels) of tum:x\n\n585 586.5 320 240\n";
  std::ofstream(dir / "scale.txt") << "585 585 320 240 1000\n";
  std::ofstream(dir / "short.txt") << "585 585 320\n";
  std::ofstream(dir / "bad.txt") << "# c\n585 585 320 24O\n";
  std::ofstream(dir / "empty.txt") << "# nothing\n";
  const CalibrationFile ok = read_calibration_file((dir / "ok.txt").string());
  EXPECT_EQ(ok.pinhole.fy, 586.5);
  EXPECT_EQ(ok.pinhole.cx, 320.0);
  EXPECT_FALSE(ok.depth_scale.has_value());
  EXPECT_EQ(read_calibration_file((dir / "scale.txt").string()).depth_scale, 1000.0);
  const auto error = [&](const char* name) {
    try {
      (void)read_calibration_file((dir / name).string());
    } catch (const SourceError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_TRUE(contains(error("short.txt"), "short.txt:1: expected 'fx fy cx cy [depth_scale]', got 3 fields"));
  EXPECT_TRUE(contains(error("bad.txt"), "bad.txt:2: cy '24O': expected a number"));
  EXPECT_TRUE(contains(error("empty.txt"), "no 'fx fy cx cy' line"));
  EXPECT_TRUE(contains(error("missing.txt"), "cannot open"));
}

TEST(TumBadInput, APlainFolderIsATumFolder) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  SourceOptions o;
  o.max_frames = 2;
  const auto plain = open_source(test::data_path("tum_fr1_rpy").string(), o);
  EXPECT_EQ(plain->info().frame_count, 2);
  EXPECT_NE(plain->info().description.find("TUM RGB-D folder"), std::string::npos);
  const auto with_keys = open_source(test::data_path("tum_fr1_rpy").string() + "?max_frames=1");
  EXPECT_EQ(with_keys->info().frame_count, 1);
}

}  // namespace
}  // namespace slamadapt::runtime
