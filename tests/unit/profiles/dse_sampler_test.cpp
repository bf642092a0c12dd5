// Samplers: defaults first, samples inside the space, determinism by seed, shards, refinement.
#include <gtest/gtest.h>

#include <set>

#include "slamadapt/profiles/dse.hpp"
#include "slamadapt/slam/kinfu.hpp"

namespace slamadapt::profiles {
namespace {

ParamSpace tiny_space() {
  return parse_param_space(R"(format: slamadapt-space/1
params:
  icp_iterations_l0: {min: 2, max: 12}
  mu: {min: 0.01, max: 0.1, scale: log}
  volume_resolution: {choices: [64, 128, 256]}
fixed:
  threads: 1
keep_every: [1, 2, 4]
)",
                           "tiny.yaml", slam::kinfu_param_descriptions());
}

void expect_inside(const ParamSpace& space, const SamplePoint& p) {
  for (const ParamDim& dim : space.dims) {
    const slam::ParamValue& v = p.params.at(dim.name);
    if (dim.kind == ParamDim::Kind::kChoices) {
      EXPECT_NE(std::find(dim.choices.begin(), dim.choices.end(), v), dim.choices.end()) << dim.name;
    } else if (dim.type == slam::ParamType::kInt) {
      EXPECT_GE(std::get<std::int64_t>(v), dim.min);
      EXPECT_LE(std::get<std::int64_t>(v), dim.max);
    } else {
      EXPECT_GE(std::get<double>(v), dim.min);
      EXPECT_LE(std::get<double>(v), dim.max);
    }
  }
  EXPECT_EQ(p.params.at("threads"), slam::ParamValue{std::int64_t{1}});
  EXPECT_NE(std::find(space.keep_every.begin(), space.keep_every.end(), p.keep_every),
            space.keep_every.end());
}

TEST(DseSampler, FirstIdsAreTheDefaultAtEachDropRate) {
  const ParamSpace space = tiny_space();
  const Sampler sampler(space, {});
  const slam::ParamSet defaults = default_params(space.descriptions);
  for (int i = 0; i < 3; ++i) {
    const SamplePoint p = sampler.propose(i, 10, {});
    EXPECT_EQ(p.origin, "default");
    EXPECT_EQ(p.keep_every, space.keep_every[i]);
    EXPECT_EQ(p.params.at("mu"), defaults.at("mu"));
  }
}

TEST(DseSampler, RandomSamplesStayInsideAndCoverTheSpace) {
  const ParamSpace space = tiny_space();
  const Sampler sampler(space, {});
  std::set<std::int64_t> iterations;
  std::set<int> keeps;
  for (int id = 3; id < 400; ++id) {
    const SamplePoint p = sampler.propose(id, 400, {});
    EXPECT_EQ(p.origin, "random");
    expect_inside(space, p);
    iterations.insert(std::get<std::int64_t>(p.params.at("icp_iterations_l0")));
    keeps.insert(p.keep_every);
  }
  EXPECT_EQ(iterations.size(), 11u);  // 2..12, both ends reached
  EXPECT_EQ(keeps.size(), 3u);
}

TEST(DseSampler, SameSeedSamePointsOtherSeedOtherPoints) {
  const ParamSpace space = tiny_space();
  SamplerOptions a, b;
  b.seed = 2;
  const Sampler s1(space, a), s2(space, a), s3(space, b);
  int differ = 0;
  for (int id = 3; id < 20; ++id) {
    EXPECT_EQ(s1.propose(id, 20, {}).params, s2.propose(id, 20, {}).params);
    differ += s1.propose(id, 20, {}).params != s3.propose(id, 20, {}).params;
  }
  EXPECT_GT(differ, 10);
}

TEST(DseSampler, ShardsPartitionTheIds) {
  const Shard s0 = Shard::parse("0/3"), s1 = Shard::parse("1/3"), s2 = Shard::parse("2/3");
  for (int id = 0; id < 30; ++id) EXPECT_EQ(s0.owns(id) + s1.owns(id) + s2.owns(id), 1);
  EXPECT_THROW((void)Shard::parse("3/3"), DseError);
  EXPECT_THROW((void)Shard::parse("1"), DseError);
  EXPECT_THROW((void)Shard::parse("a/b"), DseError);
  EXPECT_THROW((void)Shard::parse("0/0"), DseError);
}

TEST(DseSampler, RefinePerturbsAMemberOfTheFront) {
  const ParamSpace space = tiny_space();
  SamplerOptions options;
  options.kind = SamplerKind::kRefine;
  options.initial_fraction = 0.1;
  const Sampler sampler(space, options);
  // One clearly best record: refinement must start from it.
  std::vector<SampleRecord> done;
  for (int id = 0; id < 10; ++id) {
    SampleRecord r;
    r.point = sampler.propose(id, 50, done);
    r.ok = true;
    r.ate_m = id == 5 ? 0.01 : 0.1 + id;
    r.time_per_frame_ms = id == 5 ? 1.0 : 10.0 + id;
    done.push_back(r);
  }
  const SamplePoint parent = done[5].point;
  for (int id = 10; id < 40; ++id) {
    const SamplePoint p = sampler.propose(id, 50, done);
    EXPECT_EQ(p.origin, "refine");
    expect_inside(space, p);
    int changed = p.keep_every != parent.keep_every;
    for (const ParamDim& dim : space.dims) changed += p.params.at(dim.name) != parent.params.at(dim.name);
    EXPECT_GE(changed, 1) << "a refinement changes at least one coordinate";
  }
}

TEST(DseSampler, ObjectivesParse) {
  EXPECT_EQ(parse_objectives("ate,time,memory,energy").size(), 4u);
  EXPECT_THROW((void)parse_objectives("ate,speed"), DseError);
  EXPECT_THROW((void)parse_objectives("ate,ate"), DseError);
  EXPECT_THROW((void)parse_objectives(""), DseError);
  EXPECT_THROW((void)parse_sampler("grid"), DseError);
}

}  // namespace
}  // namespace slamadapt::profiles
