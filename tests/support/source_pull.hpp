// Pulls a frame source to its end and keeps what tests look at: stamps, indices and the reasons of
// skipped frames. A failed pull is a test failure (and ends the pull).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "slamadapt/runtime/sources/source.hpp"

namespace slamadapt::test {

struct Pulled {
  int frames = 0;
  std::vector<double> t;
  std::vector<std::int64_t> index;
  std::vector<std::string> skip_reasons;
};

inline Pulled pull_all(runtime::FrameSource& source) {
  Pulled p;
  Frame frame;
  for (;;) {
    const runtime::PullResult r = source.next(frame);
    if (r.status == runtime::PullStatus::kEnd) break;
    EXPECT_NE(r.status, runtime::PullStatus::kFailed) << r.reason;
    if (r.status == runtime::PullStatus::kFailed) break;
    if (r.status == runtime::PullStatus::kSkipped) {
      p.skip_reasons.push_back(r.reason);
      continue;
    }
    ++p.frames;
    p.t.push_back(frame.t_s);
    p.index.push_back(frame.index);
  }
  return p;
}

}  // namespace slamadapt::test
