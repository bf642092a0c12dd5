// Fuzz target for TUM dataset folders: rgb.txt, depth.txt and groundtruth.txt as `tum:FOLDER`
// opens them (list parsing, associate.py's association of colour, depth and ground truth), and
// the association rule on its own. Any bytes must open or fail with SourceError, never crash.
// Input: one flag byte (bit 0: skip bad list lines; bits 1-2: max difference 0.02, 1e-9, 0.5 or
// 1e300 s), then rgb.txt NUL depth.txt [NUL groundtruth.txt] (no second NUL: no ground truth).
// CTest replays corpus/tum_list/*.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "fuzz_support.hpp"
#include "slamadapt/runtime/sources/sources.hpp"
#include "slamadapt/runtime/sources/tum.hpp"

namespace {

using slamadapt::runtime::associate_timestamps;

// The association's own promises (tum.hpp): each index at most once, within the window, sorted.
void check_association(const std::vector<double>& a, const std::vector<double>& b, double max_diff) {
  const auto matches = associate_timestamps(a, b, max_diff);
  std::vector<bool> a_used(a.size()), b_used(b.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const auto [i, j] = matches[k];
    if (i >= a.size() || j >= b.size() || a_used[i] || b_used[j] ||
        !(std::abs(a[i] - b[j]) < max_diff) || (k > 0 && a[matches[k - 1].first] > a[i])) {
      std::fprintf(stderr, "association broke its rule at match %zu (%zu, %zu)\n", k, i, j);
      std::abort();
    }
    a_used[i] = b_used[j] = true;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t flags = data[0];
  constexpr double kMaxDifferences[] = {0.02, 1e-9, 0.5, 1e300};
  slamadapt::runtime::SourceOptions options;
  options.skip_bad_list_lines = (flags & 1) != 0;
  options.max_difference_s = kMaxDifferences[(flags >> 1) & 3];

  const auto& dir = slamadapt::fuzz::ScratchDir::get();
  const auto parts = slamadapt::fuzz::split_input(data + 1, size - 1, '\0', 3);
  dir.write("rgb.txt", parts[0]);
  dir.write("depth.txt", parts.size() > 1 ? parts[1] : std::string_view());
  if (parts.size() > 2) {
    dir.write("groundtruth.txt", parts[2]);
  } else {
    dir.remove("groundtruth.txt");
  }

  try {
    const auto source = slamadapt::runtime::open_source("tum:" + dir.path().string(), options);
    // The listed images do not exist (or are whatever the input names): every pull must skip or
    // end, with a reason, never crash.
    slamadapt::Frame frame;
    for (int k = 0; k < 3; ++k) {
      const auto result = source->next(frame);
      if (result.status == slamadapt::runtime::PullStatus::kFrame) continue;
      if (result.status != slamadapt::runtime::PullStatus::kEnd && result.reason.empty()) {
        std::fprintf(stderr, "a skipped or failed pull gave no reason\n");
        std::abort();
      }
      if (result.status != slamadapt::runtime::PullStatus::kSkipped) break;
    }
  } catch (const slamadapt::runtime::SourceError&) {
  }

  // The association alone, on the stamps of whatever lines parse, in file order.
  try {
    slamadapt::runtime::TumListReadOptions list_options;
    list_options.skip_bad_lines = true;
    std::vector<double> a, b;
    for (const auto& e : slamadapt::runtime::read_tum_list(dir.path() / "rgb.txt", list_options)) {
      a.push_back(e.t_s);
    }
    for (const auto& e : slamadapt::runtime::read_tum_list(dir.path() / "depth.txt", list_options)) {
      b.push_back(e.t_s);
    }
    check_association(a, b, options.max_difference_s);
  } catch (const slamadapt::runtime::SourceError&) {
  }
  return 0;
}
