#include "devices/sim/pty_endpoint.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/inotify.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <thread>

#include "endpoint_events.h"
#include "endpoint_poll.h"

namespace sb::devices {

namespace fs = std::filesystem;

namespace {

// The termios speed constant for a baud rate; B0 when the system has none.
speed_t speedFor(unsigned baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    default:
      return B0;
  }
}

std::string errnoText(int code) {
  return std::strerror(code);
}

}  // namespace

fs::path defaultPtyLinkPath(const std::string& name) {
  return fs::temp_directory_path() / fmt::format("starbench-{}", ::getpid()) / name;
}

std::size_t removeStalePtyDirectories() {
  std::size_t removed = 0;
  std::error_code ec;
  const fs::path temporary = fs::temp_directory_path(ec);
  if (ec) return 0;
  for (fs::directory_iterator it(temporary, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    constexpr std::string_view kPrefix = "starbench-";
    if (name.rfind(kPrefix, 0) != 0 || name.size() == kPrefix.size()) continue;
    const std::string digits = name.substr(kPrefix.size());
    if (digits.size() > 9 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    const auto pid = static_cast<pid_t>(std::stol(digits));
    // ESRCH only: a process of another user (EPERM) is alive.
    if (pid <= 0 || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
    struct stat info {};
    // lstat: a symlink named like a run directory is not followed, and another user's is not ours.
    if (::lstat(it->path().c_str(), &info) != 0 || !S_ISDIR(info.st_mode) || info.st_uid != ::geteuid())
      continue;
    std::error_code removeError;
    if (fs::remove_all(it->path(), removeError) > 0 && !removeError) ++removed;
  }
  return removed;
}

Status PtySettings::validate() const {
  if (linkPath.empty()) return fail(Errc::InvalidArgument, "pty: no symlink path given");
  if (!linkPath.has_filename())
    return fail(Errc::InvalidArgument, "pty " + linkPath.string() + ": path names no file");
  if (speedFor(baudRate) == B0) {
    return fail(Errc::InvalidArgument,
                fmt::format("pty {}: baud rate {} not supported", linkPath.string(), baudRate));
  }
  return {};
}

PtyEndpoint::PtyEndpoint(PtySettings settings)
    : settings_(std::move(settings)), readiness_(std::make_unique<detail::Readiness>()) {}

int PtyEndpoint::readinessFd() const {
  return readiness_->fd();
}

Result<std::unique_ptr<PtyEndpoint>> PtyEndpoint::create(PtySettings settings) {
  if (auto valid = settings.validate(); !valid) return tl::unexpected(valid.error());
  std::error_code ec;
  const fs::path directory = settings.linkPath.parent_path();
  if (directory == defaultPtyLinkPath("x").parent_path()) {
    // The default place has a predictable name in a world-writable directory: create it ours and
    // private, and refuse one somebody planted there (a symlink, or another user's directory),
    // since the links are then created and renamed inside it.
    if (::mkdir(directory.c_str(), 0700) != 0 && errno != EEXIST) {
      return fail(errno == EACCES ? Errc::Permission : Errc::Io,
                  "pty " + settings.linkPath.string() + ": cannot create its directory: " + errnoText(errno));
    }
    struct stat info {};
    if (::lstat(directory.c_str(), &info) != 0 || !S_ISDIR(info.st_mode) || info.st_uid != ::geteuid()) {
      return fail(Errc::Permission,
                  "pty " + settings.linkPath.string() + ": " + directory.string() +
                      " is not a directory of this user's (a symbolic link, or planted): refused");
    }
  }
  fs::create_directories(directory, ec);
  if (ec) {
    return fail(ec == std::errc::permission_denied ? Errc::Permission : Errc::Io,
                "pty " + settings.linkPath.string() + ": cannot create its directory: " + ec.message());
  }
  std::unique_ptr<PtyEndpoint> endpoint(new PtyEndpoint(std::move(settings)));
  std::lock_guard lock(endpoint->mutex_);
  const std::string who = "pty " + endpoint->settings_.linkPath.string();
  if (auto ready = endpoint->readiness_->open(who); !ready) return tl::unexpected(ready.error());
  endpoint->inotifyFd_ = ::inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (endpoint->inotifyFd_ < 0) return fail(Errc::Io, who + ": inotify_init1 failed: " + errnoText(errno));
  endpoint->readiness_->watch(endpoint->inotifyFd_);
  if (auto opened = endpoint->openPairLocked(); !opened) return tl::unexpected(opened.error());
  return endpoint;
}

PtyEndpoint::~PtyEndpoint() {
  std::lock_guard lock(mutex_);
  closePairLocked();
  if (inotifyFd_ >= 0) ::close(inotifyFd_);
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
  // Every later open of the slave by a host shows up here (the serving thread wakes on it).
  if (inotifyFd_ >= 0) watch_ = ::inotify_add_watch(inotifyFd_, slavePath_.c_str(), IN_OPEN);
  hostThere_ = false;
  readiness_->wake();
  return {};
}

void PtyEndpoint::closePairLocked() {
  if (watch_ >= 0) ::inotify_rm_watch(inotifyFd_, watch_);
  watch_ = -1;
  if (masterFd_ >= 0) ::close(masterFd_);
  masterFd_ = -1;
  slavePath_.clear();
}

void PtyEndpoint::hostGoneLocked(std::vector<detail::PendingEvent>& events, const std::string& why) {
  readiness_->unwatch(masterFd_);
  hostThere_ = false;
  events.push_back({detail::PendingEvent::Kind::Left, "pty host on " + slavePath_, why, {}});
}

void PtyEndpoint::service(HostEvents& events) {
  using Kind = detail::PendingEvent::Kind;
  std::vector<detail::PendingEvent> pending;
  {
    std::lock_guard lock(mutex_);
    readiness_->clearWake();
    if (droppedHost_) {
      pending.push_back({Kind::Left, "pty host", "link dropped", {}});
      droppedHost_ = false;
    }
    // Opens of the slave since the last call (the inotify queue also holds events of watches
    // already removed by a link drop: only the current watch counts).
    int opens = 0;
    std::array<char, 1024> eventBytes{};
    for (;;) {
      const ssize_t n = ::read(inotifyFd_, eventBytes.data(), eventBytes.size());
      if (n <= 0) break;
      for (ssize_t at = 0; at + static_cast<ssize_t>(sizeof(inotify_event)) <= n;) {
        inotify_event event{};
        std::memcpy(&event, eventBytes.data() + at, sizeof event);
        if (event.wd == watch_ && (event.mask & IN_OPEN) != 0) ++opens;
        at += static_cast<ssize_t>(sizeof(inotify_event) + event.len);
      }
    }
    if (masterFd_ >= 0) {
      const std::string host = "pty host on " + slavePath_;
      pollfd p{masterFd_, POLLIN, 0};
      ::poll(&p, 1, 0);
      const bool hangUp = (p.revents & POLLHUP) != 0;
      const bool readable = (p.revents & POLLIN) != 0;
      std::array<std::uint8_t, 4096> buffer{};
      auto readAll = [&] {
        for (int chunk = 0; chunk < 16; ++chunk) {
          const ssize_t n = ::read(masterFd_, buffer.data(), buffer.size());
          if (n <= 0) return;
          pending.push_back({Kind::Bytes, host, "", {buffer.begin(), buffer.begin() + n}});
        }
      };
      // A host that closed and opened the slave again between two calls is, as on a serial line,
      // one continuous byte stream: the master's bytes carry no mark of where one open ended, so
      // ending the connection here would hand the new host's first command to the old one and drop
      // its reply. A close is a host leaving only once it is seen on its own (the hang-up below).
      if (!hostThere_ && (!hangUp || readable || opens > 0)) {
        hostThere_ = true;
        readiness_->watch(masterFd_);
        pending.push_back({Kind::Arrived, host, "", {}});
      }
      if (hostThere_) {
        readAll();
        pollfd after{masterFd_, POLLIN, 0};
        ::poll(&after, 1, 0);
        // A hang-up with nothing left to read: nobody holds the slave any more.
        if ((after.revents & POLLHUP) != 0 && (after.revents & POLLIN) == 0)
          hostGoneLocked(pending, "closed");
      }
    }
  }
  detail::deliver(pending, events);
}

void PtyEndpoint::closeHost(const std::string& /*host*/) {
  // A pty has no half-close, and its host's end is not ours to close: nothing to do.
}

std::string PtyEndpoint::address() const {
  return settings_.linkPath.string();
}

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
        if (n < 0 && errno != EAGAIN && errno != EINTR)
          return fail(Errc::Io, who + ": write failed: " + errnoText(errno));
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
  if (hostThere_) droppedHost_ = true;
  hostThere_ = false;
  closePairLocked();
  readiness_->wake();
}

Status PtyEndpoint::restoreLink() {
  std::lock_guard lock(mutex_);
  if (masterFd_ >= 0) return {};
  return openPairLocked();
}

}  // namespace sb::devices
