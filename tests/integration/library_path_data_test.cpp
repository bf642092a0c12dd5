// The library path equals the program on real frames: tum_fr1_rpy with the shipped fr1_rpy file
// (its run: section names the gate and the switch cost; library_path.hpp).
#include <gtest/gtest.h>

#include "library_path.hpp"
#include "test_data.hpp"

TEST(LibraryPath, Fr1RpyAsTheProgramRunsIt) {
  SLAMADAPT_REQUIRE_DATA("tum_fr1_rpy");
  const std::string file = std::string(SLAMADAPT_SOURCE_DIR) + "/profiles/shipped/kinfu-tum-fr1_rpy.yaml";
  slamadapt::test::expect_library_path_equals_cli(
      file, "tum:" + slamadapt::test::data_path("tum_fr1_rpy").string(),
      slamadapt::test::scratch_dir("fr1_rpy"));
}
