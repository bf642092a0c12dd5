// Input files read whole with a bound (input_file.hpp): a regular file is read; a missing path, a
// folder, a FIFO with no writer and a device are refused at once, by what they are; a file over
// the bound is refused by what was read (a device's stat size is 0).
#include "slamadapt/base/input_file.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <string>
#include <vector>

#include "test_data.hpp"

namespace slamadapt {
namespace {

namespace fs = std::filesystem;

TEST(InputFile, ARegularFileIsReadWholeIntoTextOrBytes) {
  const fs::path path = test::scratch_dir("input_file_ok") / "list.txt";
  std::ofstream(path, std::ios::binary) << "# comment\n1.0 rgb/1.png\n";
  std::string text = "previous";
  EXPECT_EQ(read_input_file(path, 1000, text), "");
  EXPECT_EQ(text, "# comment\n1.0 rgb/1.png\n");
  std::vector<unsigned char> bytes;
  EXPECT_EQ(read_input_file(path, 1000, bytes), "");
  EXPECT_EQ(bytes.size(), text.size());
  EXPECT_EQ(read_input_file(path, text.size(), text), "") << "exactly the bound is allowed";
}

TEST(InputFile, WhatIsNotARegularFileIsRefusedAtOnceByWhatItIs) {
  const fs::path dir = test::scratch_dir("input_file_kinds");
  const fs::path fifo = dir / "rgb.png";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string text;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(read_input_file(fifo, 1000, text), "is a FIFO, not a regular file");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5))
      << "a FIFO with no writer must not be waited on";
  EXPECT_EQ(read_input_file("/dev/zero", 1000, text), "is a character device, not a regular file");
  EXPECT_EQ(read_input_file(dir, 1000, text), "is a folder, not a regular file");
  EXPECT_EQ(read_input_file(dir / "missing.txt", 1000, text), "does not exist");
  EXPECT_EQ(read_input_file(dir / "missing" / "x.txt", 1000, text), "does not exist");
  EXPECT_TRUE(text.empty());
}

TEST(InputFile, AFileOverTheBoundIsRefusedAndNothingIsKept) {
  const fs::path path = test::scratch_dir("input_file_big") / "big.csv";
  std::ofstream(path) << std::string(200000, 'x');
  std::string text;
  EXPECT_EQ(read_input_file(path, 199999, text),
            "has more than 199999 bytes (the limit for this kind of file)");
  EXPECT_TRUE(text.empty());
  EXPECT_EQ(read_input_file(path, 200000, text), "");
  EXPECT_EQ(text.size(), 200000u);
}

}  // namespace
}  // namespace slamadapt
