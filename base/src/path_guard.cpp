#include "slamadapt/base/path_guard.hpp"

#include <algorithm>
#include <system_error>

namespace slamadapt {
namespace {

namespace fs = std::filesystem;

fs::path canonical_or_absolute(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::weakly_canonical(fs::absolute(p, ec), ec);
  if (ec) c = fs::absolute(p, ec).lexically_normal();
  // "dir/" and "dir" are one place.
  if (!c.has_filename() && c.has_parent_path() && c != c.root_path()) c = c.parent_path();
  return c;
}

/// true when `inner` is `outer` or lies below it.
bool within(const fs::path& inner, const fs::path& outer) {
  const auto [o, i] = std::mismatch(outer.begin(), outer.end(), inner.begin(), inner.end());
  return o == outer.end();
}

}  // namespace

std::string output_overlaps_input(const fs::path& output, const std::vector<std::string>& inputs) {
  const fs::path out = canonical_or_absolute(output);
  for (const std::string& input : inputs) {
    if (input.empty()) continue;
    const fs::path in = canonical_or_absolute(input);
    const char* how = nullptr;
    if (out == in) how = "is";
    else if (within(out, in)) how = "is inside";
    else if (within(in, out)) how = "holds";
    if (how != nullptr) {
      return "output " + output.string() + " " + how + " the input " + input +
             " (outputs are never written over or into an input: choose another output)";
    }
  }
  return {};
}

}  // namespace slamadapt
