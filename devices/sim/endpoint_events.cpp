#include "endpoint_events.h"

#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace sb::devices::detail {

void deliver(const std::vector<PendingEvent>& events, HostEvents& to) {
  for (const PendingEvent& e : events) {
    switch (e.kind) {
      case PendingEvent::Kind::Arrived:
        to.hostArrived(e.host, e.other);
        break;
      case PendingEvent::Kind::Bytes:
        to.hostBytes(e.bytes);
        break;
      case PendingEvent::Kind::Finished:
        to.hostFinished();
        break;
      case PendingEvent::Kind::Left:
        to.hostLeft(e.host, e.other);
        break;
    }
  }
}

Readiness::~Readiness() {
  if (wakeFd_ >= 0) ::close(wakeFd_);
  if (epollFd_ >= 0) ::close(epollFd_);
}

Status Readiness::open(const std::string& who) {
  epollFd_ = ::epoll_create1(EPOLL_CLOEXEC);
  if (epollFd_ < 0) return fail(Errc::Io, who + ": epoll_create1 failed: " + std::strerror(errno));
  wakeFd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wakeFd_ < 0) return fail(Errc::Io, who + ": eventfd failed: " + std::strerror(errno));
  watch(wakeFd_);
  return {};
}

void Readiness::watch(int fd) {
  epoll_event event{};
  event.events = EPOLLIN;
  event.data.fd = fd;
  if (::epoll_ctl(epollFd_, EPOLL_CTL_ADD, fd, &event) != 0 && errno == EEXIST) {
    ::epoll_ctl(epollFd_, EPOLL_CTL_MOD, fd, &event);
  }
}

void Readiness::unwatch(int fd) {
  ::epoll_ctl(epollFd_, EPOLL_CTL_DEL, fd, nullptr);
}

void Readiness::wake() {
  const std::uint64_t one = 1;
  // Only fails when the counter would overflow, and then it is readable anyway.
  [[maybe_unused]] const ssize_t n = ::write(wakeFd_, &one, sizeof one);
}

void Readiness::clearWake() {
  std::uint64_t count = 0;
  [[maybe_unused]] const ssize_t n = ::read(wakeFd_, &count, sizeof count);
}

}  // namespace sb::devices::detail
