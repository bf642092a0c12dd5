// What several fuzz targets share: a scratch folder for parsers that read files, and splitting one
// input into the parts of a multi-file case. Fuzz targets must be deterministic and must not leak
// state from one input into the next, so every file is rewritten (or removed) for every input.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace slamadapt::fuzz {

/// A folder of its own for this process (under /dev/shm when it exists: no disk writes per input),
/// removed at exit. One per fuzz target: `ScratchDir::get()`.
class ScratchDir {
 public:
  static ScratchDir& get() {
    static ScratchDir dir;
    return dir;
  }

  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

  /// Writes `bytes` to `name` in the folder (replacing what was there) and returns its path.
  std::filesystem::path write(const std::string& name, std::string_view bytes) const {
    const std::filesystem::path file = path_ / name;
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) {
      std::fprintf(stderr, "fuzz: cannot write %s\n", file.c_str());
      std::abort();  // the harness is broken, not the parser
    }
    return file;
  }

  void remove(const std::string& name) const {
    std::error_code ec;
    std::filesystem::remove(path_ / name, ec);
  }

  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }

 private:
  ScratchDir() {
    std::error_code ec;
    const std::filesystem::path base =
        std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                      : std::filesystem::temp_directory_path();
    path_ = base / ("slamadapt-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path_);
  }

  std::filesystem::path path_;
};

/// Splits `data` at every `separator` byte into at most `max_parts` parts (the last part keeps any
/// further separators). A NUL byte is the usual separator: text parsers never need one.
inline std::vector<std::string_view> split_input(const std::uint8_t* data, std::size_t size,
                                                 char separator, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  while (parts.size() + 1 < max_parts) {
    const auto at = rest.find(separator);
    if (at == std::string_view::npos) break;
    parts.push_back(rest.substr(0, at));
    rest.remove_prefix(at + 1);
  }
  parts.push_back(rest);
  return parts;
}

}  // namespace slamadapt::fuzz
