#include "devices/parport_transport.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <linux/parport.h>
#include <linux/ppdev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

namespace sb::devices {

namespace {

class LinuxPpdevSystem final : public PpdevSystem {
 public:
  int open(const std::string& path, int flags) override {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    return fd >= 0 ? fd : -errno;
  }
  int ioctl(int fd, unsigned long request, void* arg) override {
    const int r = ::ioctl(fd, request, arg);
    return r >= 0 ? r : -errno;
  }
  long read(int fd, void* buffer, std::size_t size) override {
    const ssize_t n = ::read(fd, buffer, size);
    return n >= 0 ? static_cast<long>(n) : -static_cast<long>(errno);
  }
  void close(int fd) override { ::close(fd); }
};

std::string errnoText(long negativeErrno) {
  return std::strerror(static_cast<int>(-negativeErrno));
}

}  // namespace

std::unique_ptr<PpdevSystem> makeLinuxPpdevSystem() {
  return std::make_unique<LinuxPpdevSystem>();
}

Status ParportSettings::validate() const {
  if (device.empty()) return fail(Errc::InvalidArgument, "parport: no device file given");
  if (pollInterval <= std::chrono::microseconds{0}) {
    return fail(Errc::InvalidArgument, "parport " + device + ": poll interval must be > 0");
  }
  if (queueCapacityBytes == 0)
    return fail(Errc::InvalidArgument, "parport " + device + ": queue capacity must be > 0");
  return {};
}

ParportTransport::ParportTransport(ParportSettings settings, std::unique_ptr<PpdevSystem> system)
    : settings_(std::move(settings)), system_(std::move(system)) {}

ParportTransport::ParportTransport(ParportSettings settings)
    : ParportTransport(std::move(settings), makeLinuxPpdevSystem()) {}

ParportTransport::~ParportTransport() {
  close();
}

std::string ParportTransport::describe() const {
  return "parport " + settings_.device;
}

Status ParportTransport::open() {
  const std::string who = describe();
  if (auto valid = settings_.validate(); !valid) return valid;
  if (!system_) return fail(Errc::InvalidArgument, who + ": no system interface");
  close();

  const int fd = system_->open(settings_.device, O_RDWR | O_NONBLOCK);
  if (fd < 0) {
    switch (-fd) {
      case ENOENT:
        return fail(Errc::NotFound, who + ": no such device file (is the ppdev module loaded?)");
      case EACCES:
      case EPERM:
        return fail(Errc::Permission, who + ": permission denied (is the user in the 'lp' group?)");
      case ENXIO:
      case ENODEV:
        return fail(Errc::NotFound, who + ": not an IEEE 1284 port (no port behind the device file)");
      default:
        return fail(Errc::Io, who + ": cannot open: " + errnoText(fd));
    }
  }
  const auto giveUp = [&](Error error) -> Status {
    if (claimed_) system_->ioctl(fd, PPRELEASE, nullptr);
    claimed_ = false;
    system_->close(fd);
    return tl::unexpected(std::move(error));
  };
  const auto ioctlError = [&](int r, const char* what) {
    if (r == -ENOTTY || r == -ENXIO || r == -EINVAL) {
      return Error{Errc::NotFound,
                   fmt::format("{}: not an IEEE 1284 port ({} failed: {})", who, what, errnoText(r))};
    }
    return Error{Errc::Io, fmt::format("{}: {} failed: {}", who, what, errnoText(r))};
  };

  // Exclusive: no other ppdev user may share the port while the sensor streams into it.
  if (const int r = system_->ioctl(fd, PPEXCL, nullptr); r < 0) return giveUp(ioctlError(r, "PPEXCL"));
  if (const int r = system_->ioctl(fd, PPCLAIM, nullptr); r < 0) {
    if (r == -EBUSY) return giveUp(Error{Errc::Io, who + ": port busy (claimed by another driver, e.g. lp)"});
    return giveUp(ioctlError(r, "PPCLAIM"));
  }
  claimed_ = true;
  int mode = IEEE1284_MODE_EPP;
  if (const int r = system_->ioctl(fd, PPSETMODE, &mode); r < 0) {
    if (r == -ENOTTY || r == -ENXIO) return giveUp(ioctlError(r, "PPSETMODE"));
    return giveUp(Error{Errc::Io, fmt::format("{}: cannot set EPP mode: {}", who, errnoText(r))});
  }

  fd_ = fd;
  {
    std::lock_guard lock(mutex_);
    queue_.clear();
    readerError_.reset();
    stopRequested_ = false;
  }
  reader_ = std::thread([this] { readerLoop(); });
  return {};
}

void ParportTransport::readerLoop() {
  std::array<std::uint8_t, 4096> chunk{};
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if (stopRequested_) return;
    }
    const long n = system_->read(fd_, chunk.data(), chunk.size());
    if (n > 0) {
      std::lock_guard lock(mutex_);
      queue_.insert(queue_.end(), chunk.begin(), chunk.begin() + n);
      if (queue_.size() > settings_.queueCapacityBytes) {
        const std::size_t excess = queue_.size() - settings_.queueCapacityBytes;
        queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(excess));
        overflowed_ += excess;
      }
      arrived_.notify_all();
      continue;  // more may be waiting: read again before sleeping
    }
    if (n == 0 || n == -EAGAIN || n == -EINTR) {
      std::unique_lock lock(mutex_);
      // Sleeping on the condition variable lets close() wake the thread at once.
      arrived_.wait_for(lock, settings_.pollInterval, [this] { return stopRequested_; });
      continue;
    }
    std::lock_guard lock(mutex_);
    if (n == -ENODEV || n == -ENXIO || n == -EIO) {
      readerError_ = Error{Errc::Disconnected, describe() + ": device vanished (" + errnoText(n) + ")"};
    } else {
      readerError_ = Error{Errc::Io, describe() + ": read failed: " + errnoText(n)};
    }
    arrived_.notify_all();
    return;
  }
}

void ParportTransport::close() {
  if (reader_.joinable()) {
    {
      std::lock_guard lock(mutex_);
      stopRequested_ = true;
    }
    arrived_.notify_all();
    reader_.join();
  }
  if (fd_ >= 0) {
    if (claimed_) system_->ioctl(fd_, PPRELEASE, nullptr);
    system_->close(fd_);
  }
  claimed_ = false;
  fd_ = -1;
  std::lock_guard lock(mutex_);
  queue_.clear();
  readerError_.reset();
}

bool ParportTransport::isOpen() const {
  return fd_ >= 0;
}

Result<std::size_t> ParportTransport::read(std::span<std::uint8_t> buffer, Nanos timeout) {
  if (!isOpen()) return fail(Errc::Disconnected, describe() + ": not open");
  if (buffer.empty()) return fail(Errc::InvalidArgument, describe() + ": read into an empty buffer");
  std::unique_lock lock(mutex_);
  arrived_.wait_for(lock, std::max(timeout, Nanos{0}),
                    [this] { return !queue_.empty() || readerError_.has_value(); });
  if (!queue_.empty()) {
    const std::size_t n = std::min(buffer.size(), queue_.size());
    std::copy_n(queue_.begin(), n, buffer.begin());
    queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(n));
    return n;
  }
  if (readerError_) return tl::unexpected(*readerError_);
  return fail(Errc::Timeout,
              fmt::format("{}: no data within {} ms", describe(),
                          std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()));
}

Status ParportTransport::writeAll(std::span<const std::uint8_t>, Nanos) {
  return fail(Errc::InvalidArgument, describe() + ": the sensor link is receive only");
}

void ParportTransport::discardInput() {
  std::lock_guard lock(mutex_);
  queue_.clear();
}

std::uint64_t ParportTransport::bytesOverflowed() const {
  std::lock_guard lock(mutex_);
  return overflowed_;
}

}  // namespace sb::devices
