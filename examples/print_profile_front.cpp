// Loads a profile file, validates it against the pipeline it is for, and prints the front: each
// profile's MS bound and metrics, sorted by time per frame, with the profiles that another profile
// dominates (no worse in every objective, better in one) marked.
//
//   example_print_profile_front FILE.yaml [PIPELINE]
// PIPELINE (default: the file's own `pipeline:`) is created to check the parameters against it.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "slamadapt/profiles/profile_file.hpp"
#include "slamadapt/slam/factory.hpp"
#include "slamadapt/slam/params.hpp"

int main(int argc, char** argv) {
  namespace profiles = slamadapt::profiles;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE.yaml [PIPELINE]\n", argv[0]);
    return 2;
  }
  // First pass without a pipeline: learn which pipeline the file is for.
  const profiles::LoadResult plain = profiles::load_profile_file(argv[1]);
  if (!plain.ok()) {
    std::fprintf(stderr, "%s", plain.report().c_str());
    return 1;
  }
  const std::string pipeline_name = argc > 2 ? argv[2] : plain.file->pipeline;
  profiles::LoadResult checked = plain;
  try {
    const std::unique_ptr<slamadapt::slam::Pipeline> pipeline =
        slamadapt::slam::make_pipeline(pipeline_name);
    const profiles::PipelineInfo info{pipeline->name(), pipeline->describe_params()};
    checked = profiles::load_profile_file(argv[1], &info);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "note: parameters not checked (%s)\n", e.what());
  }
  if (!checked.diagnostics.empty()) std::fprintf(stderr, "%s", checked.report().c_str());
  if (!checked.ok()) return 1;

  const profiles::ProfileFile& f = *checked.file;
  std::printf("%s: %zu profile(s) for pipeline '%s'\n", argv[1], f.profiles.size(),
              f.pipeline.c_str());
  std::printf("  provenance: %s; %s; %s\n", f.provenance.dataset.c_str(),
              f.provenance.method.c_str(), f.provenance.date.c_str());
  if (!f.divergence.intensity.empty()) {
    std::printf("  bounds measured as: intensity %s, depth %s, statistic %s\n",
                f.divergence.intensity.c_str(), f.divergence.depth.c_str(),
                f.divergence.statistic.c_str());
  }
  std::vector<const profiles::Profile*> order;
  for (const auto& p : f.profiles) order.push_back(&p);
  std::sort(order.begin(), order.end(), [](const auto* a, const auto* b) {
    return a->metrics.time_per_frame_ms < b->metrics.time_per_frame_ms;
  });
  auto dominated = [&](const profiles::Profile& p) {
    for (const auto& q : f.profiles) {
      if (&q == &p) continue;
      const bool no_worse = q.metrics.ate_m <= p.metrics.ate_m &&
                            q.metrics.time_per_frame_ms <= p.metrics.time_per_frame_ms;
      const bool better = q.metrics.ate_m < p.metrics.ate_m ||
                          q.metrics.time_per_frame_ms < p.metrics.time_per_frame_ms;
      if (no_worse && better) return true;
    }
    return false;
  };
  std::printf("\n  %-20s %10s %10s %10s %12s %12s  %s\n", "name", "M_I", "M_D", "ATE (m)",
              "time (ms)", "energy (J)", "params");
  for (const auto* p : order) {
    std::printf("  %-20s %10.4g %10.4g %10.4f %12.2f %12s  %s%s\n", p->name.c_str(),
                p->ms_bound.intensity, p->ms_bound.depth, p->metrics.ate_m,
                p->metrics.time_per_frame_ms,
                p->metrics.energy_j_per_frame
                    ? std::to_string(*p->metrics.energy_j_per_frame).c_str()
                    : "-",
                slamadapt::slam::format_params(p->params).c_str(),
                dominated(*p) ? "   (dominated)" : "");
  }
  return 0;
}
