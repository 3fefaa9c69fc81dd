// LoopbackTransport on a SimulatedClock: a host talking to simulated instruments in simulated time.

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "devices/sim/loopback_transport.h"
#include "devices/sim/sim_bench.h"
#include "devices/sim/turntable_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// One request/response exchange as a driver does it: write, read up to CR LF or a timeout.
std::string ask(ByteTransport& link, const std::string& line, Nanos timeout = 50ms) {
  if (!link.writeAll(bytes(line + "\n"), timeout)) return "<write failed>";
  std::string reply;
  std::vector<std::uint8_t> buffer(7);  // small on purpose: replies arrive in pieces
  while (reply.size() < 2 || reply.substr(reply.size() - 2) != "\r\n") {
    auto n = link.read(buffer, timeout);
    if (!n) return reply + "<" + std::string(toString(n.error().code)) + ">";
    reply.append(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(*n));
  }
  return reply;
}

TEST(LoopbackTransport, RepliesArriveAfterTheInstrumentsLatencyInSimulatedTime) {
  SimulatedClock clock(Nanos{5s});
  TurntableSim turntable;
  LoopbackTransport link(turntable, clock, "turntable");
  EXPECT_EQ(link.describe(), "loopback turntable");
  ASSERT_TRUE(link.open());
  EXPECT_EQ(ask(link, "*IDN?"), "StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n");
  EXPECT_EQ(clock.now(), Nanos{5s} + 3ms);  // exactly the reply latency, no polling
}

TEST(LoopbackTransport, ReadTimesOutAfterSleepingTheTimeout) {
  SimulatedClock clock;
  TurntableSim turntable;
  LoopbackTransport link(turntable, clock);
  ASSERT_TRUE(link.open());
  std::vector<std::uint8_t> buffer(16);
  auto r = link.read(buffer, 80ms);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::Timeout);
  EXPECT_EQ(clock.now(), Nanos{80ms});
  // Nothing lost across a timeout: a reply due later than the read's deadline comes next time.
  ASSERT_TRUE(link.writeAll(bytes("AX1:POS?\n"), 10ms));
  EXPECT_FALSE(link.read(buffer, 1ms));
  auto late = link.read(buffer, 10ms);
  ASSERT_TRUE(late);
  EXPECT_EQ(std::string(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(*late)), "0.000000\r\n");
}

TEST(LoopbackTransport, ClosedTransportRefusesAndReopenResetsTheLink) {
  SimulatedClock clock;
  TurntableSim turntable;
  LoopbackTransport link(turntable, clock);
  std::vector<std::uint8_t> buffer(16);
  EXPECT_EQ(link.read(buffer, 1ms).error().code, Errc::Disconnected);
  EXPECT_EQ(link.writeAll(bytes("*IDN?\n"), 1ms).error().code, Errc::Disconnected);
  ASSERT_TRUE(link.open());
  ASSERT_TRUE(link.writeAll(bytes("*IDN?\n"), 1ms));
  link.close();  // the reply in flight is lost with the link
  ASSERT_TRUE(link.open());
  EXPECT_EQ(link.read(buffer, 20ms).error().code, Errc::Timeout);
  EXPECT_EQ(ask(link, "AX2:LIM?"), "-90.0000,90.0000\r\n");
}

// A move campaign through the bytes, as a driver would run it; returns the log of replies and times.
std::string campaign() {
  SimulatedClock clock;
  SimBench bench(SimBenchSettings{}, clock);
  LoopbackTransport link(bench.turntable(), clock);
  if (!link.open()) return "open failed";
  std::string log;
  log += ask(link, "AX1:ENAB ON");
  log += ask(link, "AX2:ENAB ON");
  for (const char* target : {"12.5", "-33.25", "170"}) {
    log += ask(link, std::string("AX1:POS ") + target);
    log += ask(link, std::string("AX2:POS ") + target + "e-1");
    for (;;) {
      const std::string s1 = ask(link, "AX1:STAT?");
      const std::string s2 = ask(link, "AX2:STAT?");
      if ((std::stoi(s1) & 4) != 0 && (std::stoi(s2) & 4) != 0) break;
      clock.sleepFor(10ms);
    }
    log += ask(link, "AX1:POS?") + ask(link, "AX2:POS?");
    log += std::to_string(clock.now().count()) + "\n";
    const FrameAngles truth = bench.trueAngles(clock.now());
    log += std::to_string(truth.outerDeg) + "," + std::to_string(truth.innerDeg) + "\n";
  }
  return log;
}

TEST(LoopbackTransport, ACampaignOnSimulatedTimeRunsFastAndReproducesBitForBit) {
  const std::string first = campaign();
  EXPECT_EQ(first, campaign());
  EXPECT_NE(first.find("12.500000\r\n1.250000\r\n"), std::string::npos) << first;
  EXPECT_NE(first.find("170.000000\r\n17.000000\r\n"), std::string::npos) << first;
}

TEST(SimBench, TruthComesFromTheTurntableAndTheStarSimulator) {
  SimulatedClock clock;
  SimBenchSettings settings;
  settings.seed = 42;
  SimBench bench(settings, clock);
  EXPECT_NE(bench.instrumentSeed(SimBench::kSensorStream),
            bench.instrumentSeed(SimBench::kStarSimulatorStream));
  EXPECT_EQ(bench.instruments().size(), 2u);
  LoopbackTransport tt(bench.turntable(), clock);
  LoopbackTransport ss(bench.starSimulator(), clock);
  ASSERT_TRUE(tt.open());
  ASSERT_TRUE(ss.open());
  ASSERT_EQ(ask(tt, "AX2:ENAB ON"), "OK\r\n");
  ASSERT_EQ(ask(tt, "AX2:POS 5"), "OK\r\n");
  ASSERT_EQ(ask(ss, "MAG 3.5"), "OK\r\n");
  ASSERT_EQ(ask(ss, "LAMP ON"), "OK\r\n");
  clock.sleepFor(3s);
  const FrameAngles angles = bench.trueAngles(clock.now());
  EXPECT_EQ(angles.outerDeg, bench.turntable().trueAngleDeg(Axis::Outer, clock.now()));
  EXPECT_NEAR(angles.innerDeg, 5.0, 0.5 / 3600.0);
  EXPECT_NE(angles.innerDeg, 5.0);
  const StarLight light = bench.starLight(clock.now());
  EXPECT_TRUE(light.lit);
  EXPECT_NEAR(light.magnitude, 3.5, 1e-3);
  // A sensor of any type can be attached and is served with the others.
  bench.attachSensor(std::make_unique<TurntableSim>());
  ASSERT_EQ(bench.instruments().size(), 3u);
  EXPECT_EQ(bench.instruments()[2].name, "sensor");
}

}  // namespace
}  // namespace sb::devices::sim
