// Input files read whole, with a bound: every reader of a file a user names (profile and space
// files, TUM lists, images, trajectories, calibration and battery files) reads through here, so
// that a FIFO, a device such as /dev/zero, or a file that grows without end can neither block a
// reader nor fill memory. Only a regular file (or a symlink to one) is opened, without blocking;
// the size that counts is what was read, never stat's figure (devices and procfs report 0).
// Sizes in bytes.
//
//   std::string text;
//   if (std::string why = read_input_file(path, kMaxTextFileBytes, text); !why.empty())
//     throw MyError(path + ": " + why);
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace slamadapt {

/// The bound for line-oriented inputs: TUM lists and trajectories, calibration and battery files
/// (a one-hour 100 Hz ground truth is about 30 MB).
inline constexpr std::size_t kMaxTextFileBytes = std::size_t(64) << 20;
/// The bound for one image file (an uncompressed 16-bit 4K depth PNG is about 50 MB).
inline constexpr std::size_t kMaxImageFileBytes = std::size_t(64) << 20;

/// Replaces `out` with all of `path`. "" on success; else what is wrong, without the path, in a
/// few words: "does not exist", "is a FIFO, not a regular file", "cannot be read: <errno text>",
/// "has more than N bytes (the limit for this kind of file)". `out` is left empty on failure.
[[nodiscard]] std::string read_input_file(const std::filesystem::path& path,
                                          std::size_t max_bytes,
                                          std::string& out);
[[nodiscard]] std::string read_input_file(const std::filesystem::path& path,
                                          std::size_t max_bytes,
                                          std::vector<unsigned char>& out);

}  // namespace slamadapt
