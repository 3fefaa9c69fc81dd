// TEMPLATE test (copy it with the skeleton driver): the codec byte for byte, then the driver over a
// real transport (TCP on 127.0.0.1) to a scripted controller, and the driver found in the registry
// under its name. docs/extending.md.

#include "devices/skeleton_turntable_driver.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <mutex>

#include "devices/tcp_transport.h"
#include "support/line_peer.h"

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

TEST(SkeletonTurntableCodec, CommandsAreTheDialectsBytes) {
  EXPECT_EQ(skeleton::helloCommand(), "HELLO\n");
  EXPECT_EQ(skeleton::gotoCommand(Axis::Outer, 12.5), "GOTO 1 12.50000\n");
  EXPECT_EQ(skeleton::gotoCommand(Axis::Inner, -0.000014), "GOTO 2 -0.00001\n");
  EXPECT_EQ(skeleton::whereCommand(Axis::Inner), "WHERE 2\n");
  EXPECT_EQ(skeleton::haltCommand(), "HALT\n");
  EXPECT_EQ(skeleton::clearCommand(Axis::Outer), "CLEAR 1\n");
}

TEST(SkeletonTurntableCodec, RepliesParseOrSayWhyNot) {
  EXPECT_EQ(skeleton::parseReply("OK").value(), "");
  EXPECT_EQ(skeleton::parseReply("OK SK-1,42").value(), "SK-1,42");
  const auto refused = skeleton::parseReply("NO out of range");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::DeviceRefused);
  EXPECT_NE(refused.error().message.find("out of range"), std::string::npos);
  EXPECT_EQ(skeleton::parseReply("ERR -100").error().code, Errc::Protocol);

  const auto where = skeleton::parseWhere("1.5 2 5");
  ASSERT_TRUE(where) << where.error().message;
  EXPECT_DOUBLE_EQ(where->positionDeg, 1.5);
  EXPECT_DOUBLE_EQ(where->targetDeg, 2.0);
  EXPECT_TRUE(where->status.enabled);
  EXPECT_TRUE(where->status.inPosition);
  EXPECT_EQ(skeleton::parseWhere("1.5 2").error().code, Errc::Protocol);
  EXPECT_EQ(skeleton::parseWhere("1.5 2 5 extra").error().code, Errc::Protocol);
}

// The imaginary controller: an axis reaches its target one WHERE after the GOTO.
class ScriptedController {
 public:
  std::string answer(const std::string& line) {
    std::lock_guard lock(mutex_);
    int n = 0;
    double deg = 0.0;
    if (line == "HELLO") return "OK SKELETON,SK-1,0001,1.0\r\n";
    if (line == "HALT") return "OK\n";
    if (std::sscanf(line.c_str(), "GOTO %d %lf", &n, &deg) == 2 && (n == 1 || n == 2)) {
      if (deg > 90.0) return "NO target beyond the controller's limit\n";
      target_[n - 1] = deg;
      moving_[n - 1] = true;
      return "OK\n";
    }
    if (std::sscanf(line.c_str(), "WHERE %d", &n) == 1 && (n == 1 || n == 2)) {
      const bool moving = moving_[n - 1];
      if (!moving) position_[n - 1] = target_[n - 1];
      moving_[n - 1] = false;
      const int bits = moving ? 1 | 2 : 1 | 4;
      return fmt::format("OK {:.5f} {:.5f} {}\n", position_[n - 1], target_[n - 1], bits);
    }
    return "NO unknown command\n";
  }

 private:
  std::mutex mutex_;
  double position_[2] = {0.0, 0.0};
  double target_[2] = {0.0, 0.0};
  bool moving_[2] = {false, false};
};

struct SkeletonOverTcp {
  ScriptedController controller;
  testing::LinePeer peer{[this](const std::string& line) { return controller.answer(line); }};
  SteadyClock clock;
  std::unique_ptr<TcpTransport> transport() const {
    return std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", peer.port(), 500ms});
  }
};

TEST(SkeletonTurntableDriver, ConnectsMovesAndReportsOverTcp) {
  SkeletonOverTcp bench;
  SkeletonTurntableDriver driver(bench.transport(), bench.clock);
  ASSERT_TRUE(driver.connect());
  EXPECT_EQ(driver.identify().value(), "SKELETON,SK-1,0001,1.0");

  const auto report = driver.move(10.0, -5.25);
  ASSERT_TRUE(report) << report.error().message;
  ASSERT_TRUE(report->outer && report->inner);
  EXPECT_DOUBLE_EQ(report->outer->encoderDeg, 10.0);
  EXPECT_DOUBLE_EQ(report->inner->encoderDeg, -5.25);
  EXPECT_DOUBLE_EQ(driver.position(Axis::Inner).value(), -5.25);
  EXPECT_TRUE(driver.status(Axis::Outer)->inPosition);
  driver.disconnect();

  // The exact lines the driver sent, in order: the dialect, nothing else.
  EXPECT_EQ(
      bench.peer.received(),
      "HELLO\nGOTO 1 10.00000\nGOTO 2 -5.25000\nWHERE 1\nWHERE 1\nWHERE 2\nWHERE 2\nWHERE 2\nWHERE 1\n");
}

TEST(SkeletonTurntableDriver, ARefusedTargetHaltsWhatWasCommanded) {
  SkeletonOverTcp bench;
  SkeletonTurntableDriver driver(bench.transport(), bench.clock);
  ASSERT_TRUE(driver.connect());
  const auto report = driver.move(10.0, 95.0);
  ASSERT_FALSE(report);
  EXPECT_EQ(report.error().code, Errc::DeviceRefused);
  EXPECT_NE(report.error().message.find("halted both axes (HALT)"), std::string::npos)
      << report.error().message;
}

TEST(SkeletonTurntableDriver, NoReplyIsATimeoutNamingTheCommand) {
  testing::LinePeer silent([](const std::string&) { return std::string(); });
  SteadyClock clock;
  SkeletonTurntableOptions options;
  options.replyTimeout = 30ms;
  SkeletonTurntableDriver driver(
      std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", silent.port(), 500ms}), clock, options);
  const auto connected = driver.connect();
  ASSERT_FALSE(connected);
  EXPECT_EQ(connected.error().code, Errc::Timeout);
  EXPECT_EQ(connected.error().message, "skeleton turntable: no reply to 'HELLO' within 30 ms");
}

// The one registration line in standard_drivers.cpp is what makes `driver = "skeleton"` work.
TEST(SkeletonTurntableDriver, IsRegisteredUnderItsDriverName) {
  const DriverRegistry drivers = standardDrivers();
  const auto* factory = drivers.turntable(kSkeletonTurntableDriver);
  ASSERT_NE(factory, nullptr);
  SkeletonOverTcp bench;
  DriverSettings settings;
  settings.replyTimeout = 200ms;
  auto driver = (*factory)(bench.transport(), bench.clock, settings);
  ASSERT_NE(dynamic_cast<SkeletonTurntableDriver*>(driver.get()), nullptr);
  ASSERT_TRUE(driver->connect());
  EXPECT_EQ(driver->identify().value(), "SKELETON,SK-1,0001,1.0");
}

}  // namespace
}  // namespace sb::devices
