#pragma once
// A tiny scripted controller on a real loopback TCP socket (127.0.0.1, an ephemeral port): it
// accepts one host at a time, cuts what it receives into lines at LF and sends back whatever
// `answer` returns for each line (nothing for ""). For driver tests of a dialect that has no
// simulated instrument (the skeleton turntable's). Header-only, POSIX sockets, one serving thread.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace sb::testing {

class LinePeer {
 public:
  // Called on the serving thread.
  using Answer = std::function<std::string(const std::string& line)>;

  explicit LinePeer(Answer answer) : answer_(std::move(answer)) {
    listener_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t size = sizeof(address);
    if (listener_ < 0 || ::bind(listener_, reinterpret_cast<sockaddr*>(&address), size) != 0 ||
        ::listen(listener_, 1) != 0 ||
        ::getsockname(listener_, reinterpret_cast<sockaddr*>(&address), &size) != 0) {
      throw std::runtime_error("LinePeer: cannot listen on 127.0.0.1");
    }
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this] { serve(); });
  }
  ~LinePeer() {
    stop_ = true;
    thread_.join();
    ::close(listener_);
  }
  LinePeer(const LinePeer&) = delete;
  LinePeer& operator=(const LinePeer&) = delete;

  std::uint16_t port() const { return port_; }
  // Every line received so far, each with its LF.
  std::string received() const {
    std::lock_guard lock(mutex_);
    return received_;
  }

 private:
  static bool readable(int fd) {
    pollfd p{fd, POLLIN, 0};
    return ::poll(&p, 1, 20) > 0;
  }

  void serve() {
    while (!stop_) {
      if (!readable(listener_)) continue;
      const int host = ::accept4(listener_, nullptr, nullptr, SOCK_CLOEXEC);
      if (host < 0) continue;
      std::string line;
      while (!stop_) {
        if (!readable(host)) continue;
        char buffer[256];
        const ssize_t n = ::read(host, buffer, sizeof(buffer));
        if (n <= 0) break;  // the host closed
        for (ssize_t i = 0; i < n; ++i) {
          if (buffer[i] != '\n') {
            line += buffer[i];
            continue;
          }
          {
            std::lock_guard lock(mutex_);
            received_ += line + '\n';
          }
          const std::string reply = answer_(line);
          line.clear();
          if (!reply.empty() && ::send(host, reply.data(), reply.size(), MSG_NOSIGNAL) < 0) break;
        }
      }
      ::close(host);
    }
  }

  Answer answer_;
  int listener_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  std::string received_;
  std::thread thread_;
};

}  // namespace sb::testing
