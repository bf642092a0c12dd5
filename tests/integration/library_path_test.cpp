// The library path equals the program on the shipped alternating file and synthetic:alternating,
// whose file chooses the gate, the measure and the switcher's margins (library_path.hpp).
#include <gtest/gtest.h>

#include "library_path.hpp"
#include "test_data.hpp"

TEST(LibraryPath, AlternatingSceneAsTheProgramRunsIt) {
  const std::string file =
      std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-synthetic-alternating.yaml";
  slamadapt::test::expect_library_path_equals_cli(file, "synthetic:alternating?frames=240",
                                                  slamadapt::test::scratch_dir("alternating"));
}
