#pragma once
// Opening a file for writing without ever following a symbolic link.
//
// Files the program writes beside a store or into an export directory (CSV files, session logs,
// reports) may sit in a directory others can write to; a link planted there must not make the
// program (perhaps running as root) overwrite or append to the link's target. So the last path
// component is opened with O_NOFOLLOW, only a regular file with a single hard link is accepted,
// and an existing file is truncated only after that check. Directories on the way are the
// caller's: they are followed as usual.

#include <filesystem>
#include <string_view>

#include "analysis/result.h"

namespace sb::db {

enum class WriteMode {
  CreateNew,  // the file must not exist yet (O_EXCL): nothing is overwritten, nothing followed
  Replace,    // create, or empty an existing regular file and write it anew
  Append,     // create, or append to an existing regular file
};

// An open file, written with write(2) (nothing buffered in the process); closed by the destructor.
class WriteFile {
 public:
  // Errors: Errc::Permission for a symbolic link, a file that is not a regular file or one with
  // other hard links (each named as such); Errc::Io for an existing file in CreateNew mode and
  // for what the operating system refuses (its reason in the message).
  static Result<WriteFile> open(const std::filesystem::path& path, WriteMode mode);

  WriteFile(WriteFile&& other) noexcept;
  WriteFile& operator=(WriteFile&& other) noexcept;
  WriteFile(const WriteFile&) = delete;
  WriteFile& operator=(const WriteFile&) = delete;
  ~WriteFile();

  // All of `bytes`, retrying short writes and EINTR.
  Status write(std::string_view bytes);
  // Closes now and reports a failed close (a full disk may only show here).
  Status close();
  const std::filesystem::path& path() const { return path_; }

 private:
  WriteFile(int fd, std::filesystem::path path) : fd_(fd), path_(std::move(path)) {}
  int fd_ = -1;
  std::filesystem::path path_;
};

}  // namespace sb::db
