// The bench file's software limits on the host: the messages, the plan check, and the guard around
// the real driver proving with a recording transport that an out-of-limit move sends nothing.

#include "acquisition/motion_limits.h"

#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <memory>
#include <string>

#include "devices/turntable_driver.h"
#include "support/scripted_transport.h"

namespace sb::acq {
namespace {

using devices::Axis;

TurntableConfig narrowTurntable() {
  TurntableConfig t;
  t.outer.limits = {-10.0, 10.0};
  t.inner.limits = {-5.0, 2.5};
  return t;
}

TEST(MotionLimits, OneMessageNamesAxisAngleLimitKeyAndBenchFile) {
  const auto t = narrowTurntable();
  EXPECT_TRUE(checkMotionTarget(t, Axis::Outer, 10.0, "bench file B"));
  EXPECT_TRUE(checkMotionTarget(t, Axis::Inner, -5.0, "bench file B"));
  auto beyond = checkMotionTarget(t, Axis::Outer, 20.0, "bench file B");
  ASSERT_FALSE(beyond);
  EXPECT_EQ(beyond.error().code, Errc::Config);
  EXPECT_EQ(beyond.error().message, "outer 20: beyond [turntable.outer] max_deg = 10 (bench file B)");
  auto below = checkMotionTarget(t, Axis::Inner, -5.25, "bench file B");
  ASSERT_FALSE(below);
  EXPECT_EQ(below.error().message, "inner -5.25: below [turntable.inner] min_deg = -5 (bench file B)");
  auto nan = checkMotionTarget(t, Axis::Inner, std::numeric_limits<double>::quiet_NaN(), "x");
  ASSERT_FALSE(nan);
  EXPECT_EQ(nan.error().message, "inner nan: not a finite angle");
}

TEST(MotionLimits, ThePlanCheckCoversApproachAnglesToo) {
  Plan plan;
  PlannedSequence seq;
  seq.name = "center-x";
  PlannedPosition inside;
  inside.outerDeg = 9.0;
  inside.approachOuterDeg = 8.99;
  PlannedPosition detour = inside;
  detour.ordinal = 1;
  detour.outerDeg = 10.0;
  detour.approachOuterDeg = 10.01;  // the overshoot reaches past the limit
  seq.positions = {inside, detour};
  plan.sequences.push_back(seq);
  auto s = checkPlanMotion(plan, narrowTurntable(), "bench file B");
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, Errc::Config);
  EXPECT_EQ(
      s.error().message,
      "plan: sequence \"center-x\" position 1 (approach): outer 10.01: beyond [turntable.outer] max_deg = 10 "
      "(bench file B)");
  plan.sequences[0].positions.pop_back();
  EXPECT_TRUE(checkPlanMotion(plan, narrowTurntable(), "bench file B"));
}

// A controller that would take anything (its own limits are the ICD's) and is in position at once,
// so only the guard stands between an out-of-limit target and the wire.
std::string permissiveController(const std::string& line, std::map<char, std::string>& at) {
  if (line == "*IDN?") return "ACME,TT,42,2.0\r\n";
  const char axis = line.size() > 4 ? line[2] : '0';
  const std::string cmd = line.size() > 4 ? line.substr(4) : line;
  if (cmd.rfind("POS ", 0) == 0) {
    at[axis] = cmd.substr(4) + "0";
    return "OK\r\n";
  }
  if (cmd == "POS?" || cmd == "TARG?") return (at.count(axis) ? at[axis] : std::string("0.000000")) + "\r\n";
  if (cmd == "STAT?") return "5\r\n";
  if (cmd == "LIM?") return "-180.0000,180.0000\r\n";
  if (cmd == "RATE?" || cmd == "ACC?") return "10.0000\r\n";
  if (cmd == "WIN?") return "0.000050\r\n";
  if (cmd == "DWEL?") return "0\r\n";
  return "OK\r\n";
}

struct GuardedDriver {
  GuardedDriver()
      : guard(std::make_unique<devices::TurntableDriver>(
                  std::make_unique<sb::testing::ScriptedTransport>(
                      clock, [this](const std::string& l) { return permissiveController(l, at); }, sent),
                  clock),
              narrowTurntable(), "bench file B") {}
  devices::SimulatedClock clock;
  std::string sent;
  std::map<char, std::string> at;
  LimitGuardedTurntable guard;
};

TEST(LimitGuardedTurntable, AnOutOfLimitMoveSendsNothingAtAll) {
  GuardedDriver g;
  // Not even connected: the refusal needs no link.
  auto early = g.guard.move(20.0, std::nullopt);
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().code, Errc::Config);
  EXPECT_EQ(early.error().message, "outer 20: beyond [turntable.outer] max_deg = 10 (bench file B)");
  EXPECT_EQ(g.sent, "");

  ASSERT_TRUE(g.guard.connect());
  g.sent.clear();
  auto r = g.guard.move(20.0, std::nullopt);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::Config);
  EXPECT_EQ(g.sent, "");
  // Half a move is no better: an inner target beyond its limit stops the in-limit outer one too.
  auto both = g.guard.move(5.0, 3.0);
  ASSERT_FALSE(both);
  EXPECT_EQ(both.error().message, "inner 3: beyond [turntable.inner] max_deg = 2.5 (bench file B)");
  EXPECT_EQ(g.sent, "");
}

TEST(LimitGuardedTurntable, AnInLimitMovePassesThroughUnchanged) {
  GuardedDriver g;
  ASSERT_TRUE(g.guard.connect());
  g.sent.clear();
  auto r = g.guard.move(10.0, -5.0);  // both exactly at a limit
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(g.sent.rfind("AX1:POS?\nAX2:POS?\nAX1:POS 10.00000\nAX2:POS -5.00000\n", 0), 0u) << g.sent;
  EXPECT_EQ(g.guard.target(Axis::Outer).value(), 10.0);
}

}  // namespace
}  // namespace sb::acq
