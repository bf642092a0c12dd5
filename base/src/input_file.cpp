#include "slamadapt/base/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace slamadapt {
namespace {

namespace fs = std::filesystem;

std::string kind_of(const struct stat& st) {
  if (S_ISDIR(st.st_mode)) return "a folder";
  if (S_ISFIFO(st.st_mode)) return "a FIFO";
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  return "not a plain file";
}

template <class Buffer>
std::string read_bounded(const fs::path& path, std::size_t max_bytes, Buffer& out) {
  out.clear();
  // O_NONBLOCK: opening a FIFO that a check below will refuse must not wait for a writer.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT || err == ENOTDIR) return "does not exist";
    return std::string("cannot be read: ") + std::strerror(err);
  }
  std::string why;
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    why = std::string("cannot be read: ") + std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    why = "is " + kind_of(st) + ", not a regular file";
  } else {
    char chunk[1 << 16];
    for (;;) {
      const ssize_t n = ::read(fd, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) {
        why = std::string("cannot be read: ") + std::strerror(errno);
        break;
      }
      if (n == 0) break;
      if (out.size() + std::size_t(n) > max_bytes) {
        why = "has more than " + std::to_string(max_bytes) +
              " bytes (the limit for this kind of file)";
        break;
      }
      out.insert(out.end(), chunk, chunk + n);
    }
  }
  ::close(fd);
  if (!why.empty()) {
    out.clear();
    out.shrink_to_fit();
  }
  return why;
}

}  // namespace

std::string read_input_file(const fs::path& path, std::size_t max_bytes, std::string& out) {
  return read_bounded(path, max_bytes, out);
}

std::string read_input_file(const fs::path& path,
                            std::size_t max_bytes,
                            std::vector<unsigned char>& out) {
  return read_bounded(path, max_bytes, out);
}

}  // namespace slamadapt
