#include "devices/pty_endpoint.h"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <thread>

#include <fmt/format.h>

#include "endpoint_poll.h"

namespace sb::devices {

namespace fs = std::filesystem;

namespace {

// The termios speed constant for a baud rate; B0 when the system has none.
speed_t speedFor(unsigned baud) {
  switch (baud) {
    case 1200: return B1200;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 2000000: return B2000000;
    default: return B0;
  }
}

std::string errnoText(int code) { return std::strerror(code); }

}  // namespace

fs::path defaultPtyLinkPath(const std::string& name) {
  return fs::temp_directory_path() / fmt::format("starbench-{}", ::getpid()) / name;
}

Status PtySettings::validate() const {
  if (linkPath.empty()) return fail(Errc::InvalidArgument, "pty: no symlink path given");
  if (!linkPath.has_filename()) return fail(Errc::InvalidArgument, "pty " + linkPath.string() + ": path names no file");
  if (speedFor(baudRate) == B0) {
    return fail(Errc::InvalidArgument, fmt::format("pty {}: baud rate {} not supported", linkPath.string(), baudRate));
  }
  return {};
}

PtyEndpoint::PtyEndpoint(PtySettings settings) : settings_(std::move(settings)) {}

Result<std::unique_ptr<PtyEndpoint>> PtyEndpoint::create(PtySettings settings) {
  if (auto valid = settings.validate(); !valid) return tl::unexpected(valid.error());
  std::error_code ec;
  fs::create_directories(settings.linkPath.parent_path(), ec);
  if (ec) {
    return fail(ec == std::errc::permission_denied ? Errc::Permission : Errc::Io,
                "pty " + settings.linkPath.string() + ": cannot create its directory: " + ec.message());
  }
  std::unique_ptr<PtyEndpoint> endpoint(new PtyEndpoint(std::move(settings)));
  std::lock_guard lock(endpoint->mutex_);
  if (auto opened = endpoint->openPairLocked(); !opened) return tl::unexpected(opened.error());
  return endpoint;
}

PtyEndpoint::~PtyEndpoint() {
  std::lock_guard lock(mutex_);
  closePairLocked();
  std::error_code ec;
  fs::remove(settings_.linkPath, ec);
  fs::remove(settings_.linkPath.parent_path(), ec);  // only succeeds when empty, as intended
}

Status PtyEndpoint::openPairLocked() {
  const std::string who = "pty " + settings_.linkPath.string();
  int master = -1;
  int slave = -1;
  std::array<char, 128> name{};
  if (::openpty(&master, &slave, name.data(), nullptr, nullptr) != 0) {
    return fail(Errc::Io, who + ": openpty failed: " + errnoText(errno));
  }
  // Raw: the ICD bytes must pass untouched (no echo, no CR/LF mapping, no line buffering).
  termios tio{};
  if (::tcgetattr(slave, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::cfsetispeed(&tio, speedFor(settings_.baudRate));
    ::cfsetospeed(&tio, speedFor(settings_.baudRate));
    ::tcsetattr(slave, TCSANOW, &tio);
  }
  // The slave is closed here: only the host holds it, so the host closing shows as EIO/POLLHUP
  // on the master (a held slave fd would hide it, and stale output would pile up for the host).
  ::close(slave);
  const int flags = ::fcntl(master, F_GETFL);
  ::fcntl(master, F_SETFL, flags | O_NONBLOCK);
  ::fcntl(master, F_SETFD, FD_CLOEXEC);

  // Re-point the symlink atomically: a host polling for the name never sees it missing.
  const fs::path temporary = settings_.linkPath.string() + ".new";
  std::error_code ec;
  fs::remove(temporary, ec);
  fs::create_symlink(name.data(), temporary, ec);
  if (!ec) fs::rename(temporary, settings_.linkPath, ec);
  if (ec) {
    ::close(master);
    fs::remove(temporary, ec);
    return fail(ec == std::errc::permission_denied ? Errc::Permission : Errc::Io,
                who + ": cannot link it to " + name.data() + ": " + ec.message());
  }
  masterFd_ = master;
  slavePath_ = name.data();
  return {};
}

void PtyEndpoint::closePairLocked() {
  if (masterFd_ >= 0) ::close(masterFd_);
  masterFd_ = -1;
  slavePath_.clear();
}

std::string PtyEndpoint::address() const { return settings_.linkPath.string(); }

std::string PtyEndpoint::slavePath() const {
  std::lock_guard lock(mutex_);
  return slavePath_;
}

bool PtyEndpoint::linkUp() const {
  std::lock_guard lock(mutex_);
  return masterFd_ >= 0;
}

bool PtyEndpoint::waitForHost(Nanos timeout) {
  const detail::Deadline deadline(timeout);
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if (masterFd_ >= 0) {
        pollfd p{masterFd_, 0, 0};
        // POLLHUP on the master means no one has the slave open.
        if (::poll(&p, 1, 0) >= 0 && (p.revents & POLLHUP) == 0) return true;
      }
    }
    if (deadline.passed()) return false;
    std::this_thread::sleep_for(deadline.sliceNs());
  }
}

Result<std::size_t> PtyEndpoint::read(std::span<std::uint8_t> buffer, Nanos timeout) {
  const std::string who = "pty " + settings_.linkPath.string();
  if (buffer.empty()) return fail(Errc::InvalidArgument, who + ": read into an empty buffer");
  const detail::Deadline deadline(timeout);
  for (;;) {
    bool idle = true;  // nothing to wait on: no host, or link dropped
    {
      std::lock_guard lock(mutex_);
      if (masterFd_ >= 0) {
        pollfd p{masterFd_, POLLIN, 0};
        const int r = ::poll(&p, 1, deadline.sliceMs());
        if (r > 0 && (p.revents & POLLIN) != 0) {
          const ssize_t n = ::read(masterFd_, buffer.data(), buffer.size());
          if (n > 0) return static_cast<std::size_t>(n);
          // EIO: the host closed its end after its last bytes; keep serving, it may come back.
          idle = (n == 0 || errno == EIO);
        } else {
          idle = r > 0 && (p.revents & (POLLHUP | POLLERR)) != 0;
        }
      }
    }
    if (deadline.passed()) return fail(Errc::Timeout, who + ": no bytes from the host");
    if (idle) std::this_thread::sleep_for(deadline.sliceNs());
  }
}

Status PtyEndpoint::writeAll(std::span<const std::uint8_t> data, Nanos timeout) {
  const std::string who = "pty " + settings_.linkPath.string();
  const detail::Deadline deadline(timeout);
  std::size_t sent = 0;
  while (sent < data.size()) {
    {
      std::lock_guard lock(mutex_);
      if (masterFd_ < 0) return fail(Errc::Disconnected, who + ": link dropped");
      pollfd p{masterFd_, POLLOUT, 0};
      const int r = ::poll(&p, 1, deadline.sliceMs());
      if (r > 0 && (p.revents & POLLHUP) != 0) return fail(Errc::Disconnected, who + ": no host has it open");
      if (r > 0 && (p.revents & POLLOUT) != 0) {
        const ssize_t n = ::write(masterFd_, data.data() + sent, data.size() - sent);
        if (n > 0) {
          sent += static_cast<std::size_t>(n);
          continue;
        }
        if (n < 0 && errno == EIO) return fail(Errc::Disconnected, who + ": no host has it open");
        if (n < 0 && errno != EAGAIN && errno != EINTR) return fail(Errc::Io, who + ": write failed: " + errnoText(errno));
      }
    }
    if (deadline.passed()) {
      return fail(Errc::Timeout, fmt::format("{}: host took {} of {} bytes", who, sent, data.size()));
    }
  }
  return {};
}

void PtyEndpoint::dropLink() {
  std::lock_guard lock(mutex_);
  closePairLocked();
}

Status PtyEndpoint::restoreLink() {
  std::lock_guard lock(mutex_);
  if (masterFd_ >= 0) return {};
  return openPairLocked();
}

}  // namespace sb::devices
