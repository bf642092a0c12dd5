// Checked output files (see output_file.hpp).
#include "slamadapt/base/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace slamadapt {
namespace {

std::string errno_text(int e) { return std::strerror(e); }

/// write(2) until all of `text` is out (short writes and EINTR happen); 0 or the errno.
int write_all(int fd, std::string_view text) {
  while (!text.empty()) {
    const ssize_t n = ::write(fd, text.data(), text.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    text.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

}  // namespace

OutputFile::OutputFile(std::string path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path_ + ": cannot open for writing: " + errno_text(errno));
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) (void)close();
}

void OutputFile::append(std::string_view text) {
  if (error_.empty()) buffer_.append(text);
}

bool OutputFile::flush() {
  if (!error_.empty() || fd_ < 0) {
    buffer_.clear();
    return error_.empty();
  }
  const int e = write_all(fd_, buffer_);
  buffer_.clear();
  if (e != 0) error_ = path_ + ": write failed: " + errno_text(e);
  return error_.empty();
}

bool OutputFile::close() {
  if (fd_ < 0) return error_.empty();
  (void)flush();
  if (::close(fd_) != 0 && error_.empty()) error_ = path_ + ": close failed: " + errno_text(errno);
  fd_ = -1;
  return error_.empty();
}

void append_format(std::string& out, const char* format, ...) {
  std::va_list args;
  va_start(args, format);
  std::va_list again;
  va_copy(again, args);
  char small[128];
  const int n = std::vsnprintf(small, sizeof small, format, args);
  va_end(args);
  if (n < 0) {
    va_end(again);
    throw std::runtime_error(std::string("append_format: bad format '") + format + "'");
  }
  if (static_cast<std::size_t>(n) < sizeof small) {
    out.append(small, static_cast<std::size_t>(n));
  } else {
    const std::size_t at = out.size();
    out.resize(at + static_cast<std::size_t>(n) + 1);
    std::vsnprintf(out.data() + at, static_cast<std::size_t>(n) + 1, format, again);
    out.resize(at + static_cast<std::size_t>(n));
  }
  va_end(again);
}

void write_file_atomically(const std::string& path, std::string_view text) {
  std::error_code status_ec;
  const auto status = std::filesystem::status(path, status_ec);
  if (!status_ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    // A device or a FIFO (-o /dev/stdout, /dev/null): written through, never renamed over.
    OutputFile f(path);
    f.append(text);
    if (!f.close()) throw std::runtime_error(f.error());
    return;
  }
  const std::string temporary = path + ".tmp";
  {
    OutputFile f(temporary);
    f.append(text);
    if (!f.close()) throw std::runtime_error(f.error());
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) throw std::runtime_error(path + ": cannot rename " + temporary + " over it: " + ec.message());
}

void finish_stream(std::FILE* stream, const std::string& name, bool close) {
  errno = 0;
  const bool flushed = std::fflush(stream) == 0 && std::ferror(stream) == 0;
  const int flush_errno = errno;
  const bool closed = !close || std::fclose(stream) == 0;
  const int close_errno = errno;
  if (!flushed) {
    throw std::runtime_error(name + ": write failed: " +
                             (flush_errno != 0 ? errno_text(flush_errno) : "stream error"));
  }
  if (!closed) throw std::runtime_error(name + ": close failed: " + errno_text(close_errno));
}

void throw_write_errors(const std::vector<std::string>& errors) {
  if (errors.empty()) return;
  std::string text = "could not write ";
  text.append(std::to_string(errors.size())).append(errors.size() == 1 ? " file:" : " files:");
  for (const auto& e : errors) text.append("\n  ").append(e);
  throw std::runtime_error(text);
}

}  // namespace slamadapt
