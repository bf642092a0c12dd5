// Parameter-space files: parsing, validation against the built-in pipeline's descriptions, and
// the errors a user gets for bad input.
#include <gtest/gtest.h>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/slam/kinfu.hpp"

namespace slamadapt::profiles {
namespace {

const std::vector<slam::ParamDescription>& kinfu() {
  static const auto descriptions = slam::kinfu_param_descriptions();
  return descriptions;
}

std::string error_of(const std::string& yaml) {
  try {
    (void)parse_param_space(yaml, "space.yaml", kinfu(), "kinfu");
  } catch (const DseError& e) {
    return e.what();
  }
  return "";
}

TEST(DseSpace, ParsesRangesChoicesFixedAndDropRates) {
  const ParamSpace space = parse_param_space(R"(format: slamadapt-space/1
pipeline: kinfu
params:
  icp_iterations_l0: {min: 2, max: 12}
  mu: {min: 0.01, max: 0.1, scale: log}
  volume_resolution: {choices: [64, 128]}
  photometric: {choices: [true, false]}
fixed:
  threads: 1
keep_every: [4, 1, 2]
)",
                                             "space.yaml", kinfu(), "kinfu");
  ASSERT_EQ(space.dims.size(), 4u);
  EXPECT_EQ(space.dims[0].name, "icp_iterations_l0");
  EXPECT_EQ(space.dims[0].kind, ParamDim::Kind::kRange);
  EXPECT_EQ(space.dims[0].min, 2.0);
  EXPECT_EQ(space.dims[0].line, 4);
  EXPECT_TRUE(space.dims[1].log_scale);
  EXPECT_EQ(space.dims[2].choices,
            (std::vector<slam::ParamValue>{std::int64_t{64}, std::int64_t{128}}));
  EXPECT_EQ(space.dims[3].choices, (std::vector<slam::ParamValue>{true, false}));
  EXPECT_EQ(space.fixed.at("threads"), slam::ParamValue{std::int64_t{1}});
  EXPECT_EQ(space.keep_every, (std::vector<int>{1, 2, 4}));
}

TEST(DseSpace, UnknownParameterIsNamedWithItsLine) {
  const std::string e = error_of("format: slamadapt-space/1\nparams:\n  icp_iters: {min: 1, max: 2}\n");
  EXPECT_NE(e.find("space.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("params.icp_iters"), std::string::npos) << e;
  EXPECT_NE(e.find("no parameter of this name"), std::string::npos) << e;
  EXPECT_NE(e.find("icp_iterations_l0"), std::string::npos) << "lists what exists: " << e;
}

TEST(DseSpace, EmptyRangeAndEmptyChoicesAreErrors) {
  EXPECT_NE(error_of("format: slamadapt-space/1\nparams:\n  mu: {min: 0.2, max: 0.1}\n")
                .find("empty range"),
            std::string::npos);
  EXPECT_NE(error_of("format: slamadapt-space/1\nparams:\n  volume_resolution: {choices: []}\n")
                .find("empty list of choices"),
            std::string::npos);
}

TEST(DseSpace, ValuesAreCheckedAgainstThePipelinesTypesAndRanges) {
  EXPECT_NE(error_of("format: slamadapt-space/1\nparams:\n  icp_iterations_l0: {min: 2.5, max: 4}\n")
                .find("not an integer"),
            std::string::npos);
  EXPECT_NE(error_of("format: slamadapt-space/1\nparams:\n  mu: {min: 0.01, max: 9}\n")
                .find("outside the pipeline's range"),
            std::string::npos);
  EXPECT_NE(error_of("format: slamadapt-space/1\nparams:\n  photometric: {min: 0, max: 1}\n")
                .find("takes choices"),
            std::string::npos);
  EXPECT_NE(error_of("format: slamadapt-space/1\nfixed:\n  threads: many\n").find("fixed.threads"),
            std::string::npos);
}

TEST(DseSpace, ReportsEveryProblemAtOnce) {
  const std::string e = error_of(R"(format: slamadapt-space/1
params:
  nope: {min: 1, max: 2}
  mu: {min: 0.3, max: 0.1}
keep_every: [0]
colour: yes
)");
  EXPECT_NE(e.find("4 problems"), std::string::npos) << e;
  EXPECT_NE(e.find("space.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("space.yaml:4"), std::string::npos) << e;
  EXPECT_NE(e.find("space.yaml:5"), std::string::npos) << e;
  EXPECT_NE(e.find("space.yaml:6"), std::string::npos) << e;
}

TEST(DseSpace, RangeOfAParameterWithListedValuesKeepsTheListedOnesInside) {
  // compute_size_ratio only takes 1, 2, 4, 8.
  const ParamSpace space = parse_param_space(
      "format: slamadapt-space/1\nparams:\n  compute_size_ratio: {min: 2, max: 8}\n", "s", kinfu());
  ASSERT_EQ(space.dims.size(), 1u);
  EXPECT_EQ(space.dims[0].kind, ParamDim::Kind::kChoices);
  EXPECT_EQ(space.dims[0].choices.size(), 3u);
  EXPECT_NE(error_of("format: slamadapt-space/1\nparams:\n  compute_size_ratio: {choices: [3]}\n")
                .find("not one of the pipeline's values"),
            std::string::npos);
}

TEST(DseSpace, WrongPipelineFormatOrYamlIsAnError) {
  EXPECT_NE(error_of("format: slamadapt-space/1\npipeline: orbslam\n").find("orbslam"),
            std::string::npos);
  EXPECT_NE(error_of("params: {}\n").find("format"), std::string::npos);
  EXPECT_NE(error_of("format: [unclosed\n").find("not valid YAML"), std::string::npos);
  EXPECT_NE(error_of("- 1\n- 2\n").find("expected a YAML map"), std::string::npos);
  EXPECT_NE(error_of("format: slamadapt-space/1\npipeline: kinfu\n---\nparams: {}\n")
                .find("the file holds 2 YAML documents; a space file is one"),
            std::string::npos);
}

TEST(DseSpace, UnreadableFileIsAnError) {
  try {
    (void)load_param_space("/nonexistent/space.yaml", kinfu());
    FAIL() << "expected DseError";
  } catch (const DseError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/space.yaml"), std::string::npos);
  }
  try {
    (void)load_param_space("/dev/zero", kinfu());  // stat size 0, no end
    FAIL() << "expected DseError";
  } catch (const DseError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero: cannot read the parameter-space file: it is a "
                                         "character device, not a regular file"),
              std::string::npos)
        << e.what();
  }
}

TEST(DseSpace, ValuesRoundTripThroughText) {
  for (const slam::ParamDescription& d : kinfu()) {
    const std::string text = format_value(d.default_value);
    EXPECT_EQ(parse_value(text, d), d.default_value) << d.name << " = " << text;
  }
}

}  // namespace
}  // namespace slamadapt::profiles
