// Internal: text of TUM list lines, formatted to whatever length the numbers need (a stamp of 1e300
// has 307 digits; a fixed buffer would cut the line and merge it with the next).
#pragma once

#include <cstdio>
#include <string>

namespace slamadapt::runtime::detail {

template <typename... Args>
[[nodiscard]] std::string format_text(const char* format, Args... args) {
  const int n = std::snprintf(nullptr, 0, format, args...);
  if (n <= 0) return {};
  std::string out(static_cast<std::size_t>(n), '\0');
  std::snprintf(out.data(), out.size() + 1, format, args...);
  return out;
}

/// A TUM stamp: seconds with 6 decimals, as the TUM tools write them.
[[nodiscard]] inline std::string tum_stamp(double t_s) { return format_text("%.6f", t_s); }

}  // namespace slamadapt::runtime::detail
