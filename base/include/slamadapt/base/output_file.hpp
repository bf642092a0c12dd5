// Output files whose every failure is seen. A buffered std::ofstream on a full disk (or /dev/full)
// "succeeds" until its buffer is flushed at close, which nobody checks; every writer of the run's
// files and of the programs' -o files goes through the helpers here instead, so each write and
// each close is checked and a failure names the file.
//
// OutputFile also keeps files whole-line: text is appended to a buffer and handed to the OS by
// flush() in one write of complete lines, so a process killed between flushes (SIGKILL, power)
// leaves every file ending at a line boundary, missing at most what came since the last flush.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace slamadapt {

class OutputFile {
 public:
  /// Creates or truncates `path`. Throws std::runtime_error "<path>: cannot open for writing: why".
  explicit OutputFile(std::string path);
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  /// Closes without reporting (call close() to see errors).
  ~OutputFile();

  /// Appends text to the buffer (nothing reaches the file before flush()). Callers append whole
  /// lines. Dropped once the file has failed, so a dead disk does not grow memory.
  void append(std::string_view text);
  /// The buffer, for formatting in place (append_format); whole lines only.
  [[nodiscard]] std::string& buffer() { return buffer_; }
  /// Writes the buffer to the file. False (and error() set, the buffer dropped) on failure.
  bool flush();
  /// flush(), then close; false when anything failed since the file was opened.
  bool close();

  [[nodiscard]] bool ok() const { return error_.empty(); }
  /// The first failure, naming the file: "<path>: write failed: No space left on device".
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string buffer_;
  std::string error_;
  int fd_ = -1;
};

/// Appends printf-formatted text of any length to `out` (no fixed-size buffer truncates it).
void append_format(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));

/// Writes `text` to a temporary file beside `path`, then renames it over `path`: a reader or a
/// crash sees the old file or the whole new one, never a part. A path that is not a regular file
/// (a device or FIFO: /dev/stdout) is written through instead. Throws std::runtime_error naming
/// the file when the write, the close or the rename fails.
void write_file_atomically(const std::string& path, std::string_view text);

/// Flushes and checks a C stream (stdout or an fopen'ed -o file; `name` is what a message calls
/// it). Closes it too when `close` is true. Throws std::runtime_error "<name>: write failed: why".
void finish_stream(std::FILE* stream, const std::string& name, bool close);

/// When `errors` is not empty, throws std::runtime_error listing each message (each names its
/// file) on its own line: "could not write 2 files:\n  a.txt: ...\n  b.csv: ...".
void throw_write_errors(const std::vector<std::string>& errors);

}  // namespace slamadapt
