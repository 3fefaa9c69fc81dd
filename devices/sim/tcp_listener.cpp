#include "devices/sim/tcp_listener.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <thread>

#include "endpoint_events.h"
#include "endpoint_poll.h"

namespace sb::devices {

namespace {
std::string errnoText(int code) {
  return std::strerror(code);
}

// The next waiting host's connection, non-blocking and without Nagle (replies are a few bytes);
// -1 when nobody waits.
int acceptHost(int listenFd) {
  const int fd = ::accept4(listenFd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (fd < 0) return fd;
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}

std::string peerName(int fd) {
  sockaddr_in addr{};
  socklen_t length = sizeof addr;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&addr), &length) != 0) return "an unnamed host";
  std::array<char, INET_ADDRSTRLEN> text{};
  ::inet_ntop(AF_INET, &addr.sin_addr, text.data(), text.size());
  return fmt::format("{}:{}", text.data(), ntohs(addr.sin_port));
}
}  // namespace

Status TcpListenerSettings::validate() const {
  in_addr parsed{};
  if (::inet_pton(AF_INET, bindAddress.c_str(), &parsed) != 1) {
    return fail(Errc::InvalidArgument, "tcp listener: '" + bindAddress + "' is not an IPv4 address");
  }
  return {};
}

TcpListener::TcpListener(TcpListenerSettings settings)
    : settings_(std::move(settings)),
      port_(settings_.port),
      readiness_(std::make_unique<detail::Readiness>()) {}

int TcpListener::readinessFd() const {
  return readiness_->fd();
}

Result<std::unique_ptr<TcpListener>> TcpListener::create(TcpListenerSettings settings) {
  if (auto valid = settings.validate(); !valid) return tl::unexpected(valid.error());
  std::unique_ptr<TcpListener> listener(new TcpListener(std::move(settings)));
  std::lock_guard lock(listener->mutex_);
  if (auto ready = listener->readiness_->open("tcp listener"); !ready) return tl::unexpected(ready.error());
  if (auto listening = listener->listenLocked(); !listening) return tl::unexpected(listening.error());
  return listener;
}

TcpListener::~TcpListener() {
  std::lock_guard lock(mutex_);
  closeClientLocked();
  if (listenFd_ >= 0) ::close(listenFd_);
  listenFd_ = -1;
}

std::string TcpListener::address() const {
  return fmt::format("{}:{}", settings_.bindAddress, port_);
}

Status TcpListener::listenLocked() {
  const std::string who = "tcp listener " + address();
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail(Errc::Io, who + ": socket failed: " + errnoText(errno));
  // A restoreLink() right after dropLink() must get the same port back despite TIME_WAIT.
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port_);
  ::inet_pton(AF_INET, settings_.bindAddress.c_str(), &addr.sin_addr);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int code = errno;
    ::close(fd);
    return fail(code == EACCES ? Errc::Permission : Errc::Io, who + ": bind failed: " + errnoText(code));
  }
  if (::listen(fd, 4) != 0) {
    const int code = errno;
    ::close(fd);
    return fail(Errc::Io, who + ": listen failed: " + errnoText(code));
  }
  socklen_t length = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length);
  port_ = ntohs(addr.sin_port);
  listenFd_ = fd;
  readiness_->watch(fd);
  readiness_->wake();
  return {};
}

void TcpListener::closeClientLocked() {
  if (clientFd_ >= 0) ::close(clientFd_);
  clientFd_ = -1;
  peer_.clear();
  finished_ = false;
}

void TcpListener::readClientLocked(std::vector<detail::PendingEvent>& events) {
  using Kind = detail::PendingEvent::Kind;
  if (clientFd_ < 0 || finished_) return;
  std::array<std::uint8_t, 4096> buffer{};
  // Bounded per call, so that a host flooding the line cannot starve the instrument's output.
  for (int chunk = 0; chunk < 16; ++chunk) {
    const ssize_t n = ::recv(clientFd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (n > 0) {
      events.push_back({Kind::Bytes, peer_, "", {buffer.begin(), buffer.begin() + n}});
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
    if (n == 0) {
      // A half-close (or a close: the reply's send will tell). Keep the connection for the
      // replies to what it sent; stop watching it, its EOF would keep it readable forever.
      finished_ = true;
      readiness_->unwatch(clientFd_);
      events.push_back({Kind::Finished, peer_, "", {}});
      return;
    }
    const std::string gone = peer_;
    const std::string why = "connection failed (" + errnoText(errno) + ")";
    closeClientLocked();
    events.push_back({Kind::Left, gone, why, {}});
    return;
  }
}

void TcpListener::acceptEventsLocked(std::vector<detail::PendingEvent>& events) {
  using Kind = detail::PendingEvent::Kind;
  if (listenFd_ < 0) return;
  for (;;) {
    const int fd = acceptHost(listenFd_);
    if (fd < 0) return;  // EAGAIN: nobody waiting
    const std::string arriving = peerName(fd);
    std::string replaced;
    if (clientFd_ >= 0) {
      // What the old host sent before the new one came is its own, and is handled first.
      readClientLocked(events);
    }
    if (clientFd_ >= 0) {
      replaced = peer_;
      closeClientLocked();
      events.push_back({Kind::Left, replaced, "taken over by " + arriving, {}});
    }
    clientFd_ = fd;
    peer_ = arriving;
    readiness_->watch(fd);
    events.push_back({Kind::Arrived, arriving, replaced, {}});
  }
}

void TcpListener::service(HostEvents& events) {
  std::vector<detail::PendingEvent> pending;
  {
    std::lock_guard lock(mutex_);
    eventDriven_ = true;
    readiness_->clearWake();
    if (!droppedPeer_.empty()) {
      pending.push_back({detail::PendingEvent::Kind::Left, droppedPeer_, "link dropped", {}});
      droppedPeer_.clear();
    }
    readClientLocked(pending);
    acceptEventsLocked(pending);
    readClientLocked(pending);
  }
  detail::deliver(pending, events);
}

void TcpListener::closeHost(const std::string& host) {
  std::lock_guard lock(mutex_);
  // A host that took over meanwhile is not the one to close.
  if (clientFd_ >= 0 && peer_ == host) closeClientLocked();
}

void TcpListener::acceptPendingLocked() {
  if (listenFd_ < 0) return;
  for (;;) {
    const int fd = acceptHost(listenFd_);
    if (fd < 0) return;  // EAGAIN: nobody waiting
    closeClientLocked();
    clientFd_ = fd;
  }
}

bool TcpListener::linkUp() const {
  std::lock_guard lock(mutex_);
  return listenFd_ >= 0;
}

bool TcpListener::waitForHost(Nanos timeout) {
  const detail::Deadline deadline(timeout);
  for (;;) {
    bool down = false;
    {
      std::lock_guard lock(mutex_);
      acceptPendingLocked();
      if (clientFd_ >= 0) {
        pollfd p{clientFd_, POLLRDHUP, 0};
        // A host that hung up with nothing left unread is gone: forget it and keep waiting.
        if (::poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0) {
          std::array<std::uint8_t, 1> probe{};
          if (::recv(clientFd_, probe.data(), probe.size(), MSG_PEEK | MSG_DONTWAIT) <= 0)
            closeClientLocked();
        }
      }
      if (clientFd_ >= 0) return true;
      if (listenFd_ >= 0) {
        pollfd p{listenFd_, POLLIN, 0};
        ::poll(&p, 1, deadline.sliceMs());
      } else {
        down = true;
      }
    }
    if (deadline.passed()) return false;
    if (down) std::this_thread::sleep_for(deadline.sliceNs());
  }
}

Result<std::size_t> TcpListener::read(std::span<std::uint8_t> buffer, Nanos timeout) {
  const std::string who = "tcp listener " + address();
  if (buffer.empty()) return fail(Errc::InvalidArgument, who + ": read into an empty buffer");
  const detail::Deadline deadline(timeout);
  for (;;) {
    bool down = false;
    {
      std::lock_guard lock(mutex_);
      if (listenFd_ < 0) {
        down = true;
      } else {
        std::array<pollfd, 2> fds{pollfd{listenFd_, POLLIN, 0}, pollfd{clientFd_, POLLIN, 0}};
        const nfds_t count = clientFd_ >= 0 ? 2 : 1;
        const int r = ::poll(fds.data(), count, deadline.sliceMs());
        if (r > 0 && (fds[0].revents & POLLIN) != 0) acceptPendingLocked();
        if (r > 0 && count == 2 && fds[1].fd == clientFd_ &&
            (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
          const ssize_t n = ::recv(clientFd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
          if (n > 0) return static_cast<std::size_t>(n);
          // 0: the host closed; an error: it is gone. Either way wait for the next one.
          if (n == 0 || (errno != EAGAIN && errno != EINTR)) closeClientLocked();
        }
      }
    }
    if (deadline.passed()) return fail(Errc::Timeout, who + ": no bytes from the host");
    if (down) std::this_thread::sleep_for(deadline.sliceNs());
  }
}

Status TcpListener::writeAll(std::span<const std::uint8_t> data, Nanos timeout) {
  const std::string who = "tcp listener " + address();
  const detail::Deadline deadline(timeout);
  std::size_t sent = 0;
  while (sent < data.size()) {
    {
      std::lock_guard lock(mutex_);
      if (listenFd_ < 0) return fail(Errc::Disconnected, who + ": link dropped");
      if (!eventDriven_) acceptPendingLocked();
      if (clientFd_ < 0) return fail(Errc::Disconnected, who + ": no host connected");
      // MSG_NOSIGNAL: a host that vanished must give EPIPE, not kill the simulator with SIGPIPE.
      const ssize_t n =
          ::send(clientFd_, data.data() + sent, data.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        sent += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EINTR) {
        const int code = errno;
        closeClientLocked();
        return fail(Errc::Disconnected, who + ": host gone (" + errnoText(code) + ")");
      }
      pollfd p{clientFd_, POLLOUT, 0};
      ::poll(&p, 1, deadline.sliceMs());
    }
    if (deadline.passed())
      return fail(Errc::Timeout, fmt::format("{}: host took {} of {} bytes", who, sent, data.size()));
  }
  return {};
}

void TcpListener::dropLink() {
  std::lock_guard lock(mutex_);
  if (eventDriven_ && clientFd_ >= 0) droppedPeer_ = peer_;
  closeClientLocked();
  readiness_->wake();
  if (listenFd_ >= 0) ::close(listenFd_);
  listenFd_ = -1;
}

Status TcpListener::restoreLink() {
  std::lock_guard lock(mutex_);
  if (listenFd_ >= 0) return {};
  return listenLocked();
}

}  // namespace sb::devices
