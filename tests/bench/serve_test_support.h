#pragma once
// For the tests of `starbench serve` as a program: start it on port 0 and read the URL it
// prints, and a minimal blocking HTTP/1.1 client over a loopback socket (with a receive timeout,
// so that a server that never answers fails the test instead of hanging it).

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <thread>

#include "bench/program_test_support.h"

namespace sb::testing {

// A connected socket to 127.0.0.1:port, closed on destruction.
class ClientSocket {
 public:
  explicit ClientSocket(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    timeval timeout{10, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(port);
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0;
  }
  ~ClientSocket() {
    if (fd_ >= 0) ::close(fd_);
  }
  ClientSocket(const ClientSocket&) = delete;
  ClientSocket& operator=(const ClientSocket&) = delete;
  bool connected() const { return connected_; }
  void send(const std::string& bytes) const {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const auto n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return;
      sent += static_cast<std::size_t>(n);
    }
  }
  // Everything until the server closes the connection (or the timeout).
  std::string receiveAll() const {
    std::string out;
    char buffer[4096];
    for (;;) {
      const auto n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) return out;
      out.append(buffer, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

struct HttpReply {
  int status = 0;
  std::string head;  // status line and headers
  std::string body;
  std::string header(const std::string& name) const {
    const std::regex pattern("\r\n" + name + ": ([^\r]*)", std::regex::icase);
    std::smatch match;
    return std::regex_search(head, match, pattern) ? match[1].str() : std::string{};
  }
};

inline HttpReply parseReply(const std::string& raw) {
  HttpReply reply;
  const auto end = raw.find("\r\n\r\n");
  reply.head = raw.substr(0, end);
  if (end != std::string::npos) reply.body = raw.substr(end + 4);
  if (raw.starts_with("HTTP/1.1 ") && raw.size() >= 12) reply.status = std::stoi(raw.substr(9, 3));
  return reply;
}

// One request with Connection: close; the raw bytes as given when `raw` is set.
inline HttpReply httpRequest(std::uint16_t port, const std::string& method, const std::string& target,
                             const std::string& extraHeaders = "") {
  ClientSocket socket(port);
  EXPECT_TRUE(socket.connected());
  socket.send(method + " " + target + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
              "\r\nConnection: close\r\n" + extraHeaders + "\r\n");
  return parseReply(socket.receiveAll());
}

// `starbench serve --db DB --listen 127.0.0.1:0`, its port read from the line it prints.
struct ServeProgram {
  std::unique_ptr<Program> program;
  std::uint16_t port = 0;
  std::string url;
};

inline ServeProgram startServe(const Workdir& dir, const std::string& db,
                               const std::string& listen = "127.0.0.1:0") {
  ServeProgram serve;
  serve.program =
      std::make_unique<Program>(dir, std::vector<std::string>{"serve", "--db", db, "--listen", listen});
  const std::regex pattern(R"(starbench serve: (http://127\.0\.0\.1:([0-9]+)/))");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string out = serve.program->stdoutSoFar();
    std::smatch match;
    if (std::regex_search(out, match, pattern)) {
      serve.url = match[1].str();
      serve.port = static_cast<std::uint16_t>(std::stoi(match[2].str()));
      return serve;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "starbench serve printed no URL: " << serve.program->stdoutSoFar();
  return serve;
}

// A short S-curve campaign: `count` positions of `samples` samples, `stepDeg` apart along the outer
// axis (0.002 deg is about 0.1 px on the embedded bench; the analysis needs a scan over 1 px).
inline std::string shortScurveCampaign(int count, int samples, double stepDeg, int settleMs = 0) {
  return "[campaign]\nname = \"serve-test\"\noperator = \"web tester\"\nnotes = \"a short scan for the web "
         "page\"\n\n[star]\nmagnitude = 4.0\nband_nm = [560, 820]\n\n[settling]\nextra_settle_ms = " +
         std::to_string(settleMs) +
         "\nwait_star_stable = true\nstar_stable_timeout_ms = 5000\ndiscard_early_exposures = true\n\n"
         "[sampling]\nsamples = " +
         std::to_string(samples) +
         "\nrequire_single_star = true\nmax_frames_per_position = 100\nmax_attempts_per_position = 3\n\n"
         "[[procedure]]\ntype = \"scurve\"\nname = \"center-x\"\naxis = \"outer\"\nstart_deg = 0.0\n"
         "step_deg = " +
         std::to_string(stepDeg) + "\ncount = " + std::to_string(count) +
         "\nhold_deg = 0.0\nsamples = " + std::to_string(samples) +
         "\napproach = \"positive\"\novershoot_deg = 0.01\n";
}

}  // namespace sb::testing
