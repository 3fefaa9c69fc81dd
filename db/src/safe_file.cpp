#include "db/safe_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace sb::db {
namespace {

Error osError(const std::filesystem::path& path, const char* what, int error) {
  return Error{Errc::Io, path.string() + ": cannot " + what + ": " + std::strerror(error), 0};
}

}  // namespace

Result<WriteFile> WriteFile::open(const std::filesystem::path& path, WriteMode mode) {
  // O_NONBLOCK: opening a FIFO for writing would otherwise wait for a reader; it is cleared again
  // once the file is known to be a regular one. O_TRUNC is never passed: truncation waits for the
  // checks, so a hard link to someone else's file is refused intact.
  int flags = O_WRONLY | O_CREAT | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK;
  if (mode == WriteMode::CreateNew) flags |= O_EXCL;
  if (mode == WriteMode::Append) flags |= O_APPEND;
  const int fd = ::open(path.c_str(), flags, 0644);
  if (fd < 0) {
    const int error = errno;
    if (error == ELOOP) {
      return fail(Errc::Permission,
                  path.string() + " is a symbolic link: refused (starbench never writes through a link)");
    }
    if (error == EEXIST) return fail(Errc::Io, path.string() + " already exists: not overwritten");
    return tl::unexpected(osError(path, "be opened for writing", error));
  }
  WriteFile file(fd, path);
  struct stat st {};
  if (::fstat(fd, &st) != 0) return tl::unexpected(osError(path, "be examined", errno));
  if (!S_ISREG(st.st_mode)) {
    return fail(Errc::Permission, path.string() + " is not a regular file: refused");
  }
  if (st.st_nlink > 1) {
    return fail(Errc::Permission, path.string() + " has " + std::to_string(st.st_nlink) +
                                      " hard links: refused (its other names would change too)");
  }
  if (::fcntl(fd, F_SETFL, mode == WriteMode::Append ? O_APPEND : 0) != 0) {
    return tl::unexpected(osError(path, "be set to blocking writes", errno));
  }
  if (mode == WriteMode::Replace && ::ftruncate(fd, 0) != 0) {
    return tl::unexpected(osError(path, "be emptied", errno));
  }
  return file;
}

WriteFile::WriteFile(WriteFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), path_(std::move(other.path_)) {}

WriteFile& WriteFile::operator=(WriteFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
  }
  return *this;
}

WriteFile::~WriteFile() {
  if (fd_ >= 0) ::close(fd_);
}

Status WriteFile::write(std::string_view bytes) {
  if (fd_ < 0) return fail(Errc::Io, path_.string() + ": written after close");
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return tl::unexpected(osError(path_, "be written", errno));
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return {};
}

Status WriteFile::close() {
  if (fd_ < 0) return {};
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) return tl::unexpected(osError(path_, "be closed", errno));
  return {};
}

}  // namespace sb::db
