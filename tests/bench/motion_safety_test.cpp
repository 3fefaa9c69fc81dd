// End-to-end: what the program refuses before it moves anything. The turntable is a recording TCP
// listener (it answers nothing), so whatever reached the "controller" is in its record: an
// out-of-limit `move` or `run` must leave it empty, not even a connection.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench/program_test_support.h"

namespace sb::testing {
namespace {

// Accepts on 127.0.0.1:<ephemeral> and keeps every byte any client sends.
class RecordingListener {
 public:
  RecordingListener() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::listen(fd_, 4) != 0) {
      ADD_FAILURE() << "cannot listen on 127.0.0.1";
      return;
    }
    socklen_t len = sizeof addr;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] { serve(); });
  }
  ~RecordingListener() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    for (int c : clients_) ::close(c);
    if (fd_ >= 0) ::close(fd_);
  }
  int port() const { return port_; }
  std::string received() const {
    std::lock_guard lock(mutex_);
    return received_;
  }
  int connections() const { return connections_.load(); }

 private:
  void serve() {
    while (!stop_) {
      std::vector<pollfd> fds{{fd_, POLLIN, 0}};
      for (int c : clients_) fds.push_back({c, POLLIN, 0});
      if (::poll(fds.data(), fds.size(), 10) <= 0) continue;
      if (fds[0].revents & POLLIN) {
        const int c = ::accept(fd_, nullptr, nullptr);
        if (c >= 0) {
          clients_.push_back(c);
          ++connections_;
        }
      }
      for (std::size_t i = 1; i < fds.size(); ++i) {
        if (!(fds[i].revents & (POLLIN | POLLHUP))) continue;
        char buffer[512];
        const ssize_t n = ::read(fds[i].fd, buffer, sizeof buffer);
        if (n > 0) {
          std::lock_guard lock(mutex_);
          received_.append(buffer, static_cast<std::size_t>(n));
        }
      }
    }
  }

  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  std::vector<int> clients_;  // the serving thread's only
  mutable std::mutex mutex_;
  std::string received_;
  std::thread thread_;
};

std::string benchWithTcpTurntable(int port) {
  return "[bench]\nname = \"B\"\n[turntable]\nkind = \"tcp\"\nhost = \"127.0.0.1\"\nport = " +
         std::to_string(port) + "\nreply_timeout_ms = 50\nretries = 0\n[turntable.outer]\nmax_deg = 10.0\n";
}

TEST(MotionSafety, MoveBeyondTheBenchFileLimitExits2AndSendsNothing) {
  ASSERT_FALSE(programPath().empty()) << "STARBENCH_EXE must be set (ctest sets it)";
  Workdir dir;
  RecordingListener controller;
  dir.write("B.toml", benchWithTcpTurntable(controller.port()));
  auto r = runProgram(dir, {"move", "outer", "20", "--bench", "B.toml"});
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.err, "starbench move: outer 20: beyond [turntable.outer] max_deg = 10 (bench file B.toml)\n");
  auto hex = runProgram(dir, {"move", "outer", "0x10", "--bench", "B.toml"});
  EXPECT_EQ(hex.exitCode, 2) << hex.err;
  EXPECT_EQ(controller.connections(), 0);
  EXPECT_EQ(controller.received(), "");
  // The same bench with an in-limit target does reach the controller (which never answers): the
  // record above is empty because nothing was sent, not because nothing could be.
  auto inside = runProgram(dir, {"move", "outer", "5", "--bench", "B.toml"});
  EXPECT_EQ(inside.exitCode, 1) << inside.err;
  EXPECT_EQ(controller.received().rfind("*IDN?\n", 0), 0u) << controller.received();
  EXPECT_EQ(controller.received().find("AX1:POS"), std::string::npos) << controller.received();
}

TEST(MotionSafety, ARunWhosePlanLeavesTheBenchLimitsExits2AndSendsNothing) {
  ASSERT_FALSE(programPath().empty()) << "STARBENCH_EXE must be set (ctest sets it)";
  Workdir dir;
  RecordingListener controller;
  dir.write("B.toml", benchWithTcpTurntable(controller.port()));
  dir.write(
      "c.toml",
      "[campaign]\nname = \"wide\"\noperator = \"test\"\n[[procedure]]\ntype = \"scurve\"\nname = \"x\"\n"
      "axis = \"outer\"\nstart_deg = 8.0\nstep_deg = 0.5\ncount = 10\nhold_deg = 0.0\nsamples = 2\n");
  auto r = runProgram(dir, {"run", "c.toml", "--bench", "B.toml", "--db", "s.sqlite"});
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("10"), std::string::npos) << r.err;
  EXPECT_EQ(controller.connections(), 0);
  EXPECT_EQ(controller.received(), "");
}

TEST(MotionSafety, AnglesOnTheCommandLineArePlainDecimalOnly) {
  ASSERT_FALSE(programPath().empty()) << "STARBENCH_EXE must be set (ctest sets it)";
  Workdir dir;
  // "-inf" reads as an option to CLI11 (exit 2 as well, "DEG is required"); "-0.5" does not.
  EXPECT_EQ(runProgram(dir, {"move", "outer", "-inf"}).exitCode, 2);
  for (const char* bad : {"0x10", "0X10", "0x1p4", "nan", "inf", "+inf", "1e999", "10abc", "1.2.3", "", ".",
                          "1e", "+-1", "0b11", "１"}) {
    auto r = runProgram(dir, {"move", "outer", bad});
    EXPECT_EQ(r.exitCode, 2) << "'" << bad << "': " << r.out << r.err;
    EXPECT_NE(r.err.find("DEG must be a finite decimal angle"), std::string::npos)
        << "'" << bad << "': " << r.err;
    EXPECT_EQ(r.out, "") << "'" << bad << "'";
  }
  for (const auto& [typed, encoder] : std::vector<std::pair<std::string, std::string>>{{"-0.5", "-0.50000"},
                                                                                       {"+0.25", "0.25000"},
                                                                                       {"2.5e-1", "0.25000"},
                                                                                       {".75", "0.75000"},
                                                                                       {"1.", "1.00000"}}) {
    auto r = runProgram(dir, {"move", "inner", typed});
    EXPECT_EQ(r.exitCode, 0) << typed << ": " << r.err;
    EXPECT_NE(r.out.find("target " + encoder + " deg"), std::string::npos) << typed << ": " << r.out;
  }
}

TEST(MotionSafety, MonitorTakesAPositiveFrameCountOnly) {
  ASSERT_FALSE(programPath().empty()) << "STARBENCH_EXE must be set (ctest sets it)";
  Workdir dir;
  for (const char* bad : {"-1", "0", "abc", "1.5"}) {
    auto r = runProgram(dir, {"monitor", "--frames", bad});
    EXPECT_EQ(r.exitCode, 2) << bad << ": " << r.err;
    EXPECT_EQ(r.out.find("frame "), std::string::npos) << bad << ": " << r.out;
  }
  EXPECT_EQ(runProgram(dir, {"monitor", "--follow", "--frames", "2"}).exitCode, 2);
  // Two star lists of the embedded 5 Hz sensor, paced to real time: a fraction of a second.
  auto r = runProgram(dir, {"monitor", "--frames", "2"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.outLines().size(), 2u) << r.out;
}

}  // namespace
}  // namespace sb::testing
