#pragma once
// Private to devices/sim: what the device-side endpoints share for event-driven serving. An
// endpoint keeps an epoll set of its own descriptors (listening socket, host connection, pty
// master or its open-watch) plus an eventfd, so that its one readinessFd() stays valid while the
// descriptors come and go, and dropLink() from another thread can wake the server.
//
// Events are collected under the endpoint's lock and delivered after it is released: a handler
// may call back into the endpoint (a fault injector dropping the link).

#include <cstdint>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "devices/sim/device_endpoint.h"

namespace sb::devices::detail {

struct PendingEvent {
  enum class Kind { Arrived, Bytes, Finished, Left };
  Kind kind = Kind::Bytes;
  std::string host;
  std::string other;  // Arrived: the host replaced; Left: why
  std::vector<std::uint8_t> bytes;
};

void deliver(const std::vector<PendingEvent>& events, HostEvents& to);

class Readiness {
 public:
  Readiness() = default;
  ~Readiness();
  Readiness(const Readiness&) = delete;
  Readiness& operator=(const Readiness&) = delete;

  Status open(const std::string& who);  // Io when the kernel refuses an epoll set or eventfd
  int fd() const { return epollFd_; }
  // Level-triggered interest in `fd` becoming readable (hang-ups are always reported).
  void watch(int fd);
  void unwatch(int fd);  // a descriptor that is closed leaves the set by itself
  void wake();           // from any thread: the next service() runs
  void clearWake();      // from service()

 private:
  int epollFd_ = -1;
  int wakeFd_ = -1;
};

}  // namespace sb::devices::detail
