// Wire-level fault injection: each fault at its count, seeded probabilities, link drops.

#include "devices/sim/fault_injection.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "devices/sim/loopback_transport.h"
#include "devices/sim/turntable_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Sends `count` *IDN? queries through the wrapper, one at a time, and collects what comes back
// by the time each reply was due plus `patience`.
std::string queryMany(SimulatedInstrument& instrument, int count, Nanos patience = 10ms) {
  std::string all;
  Nanos now{0};
  for (int i = 0; i < count; ++i) {
    instrument.receive(bytes("AX1:DWEL?\n"), now);
    now += patience;
    std::vector<std::uint8_t> out;
    instrument.produce(now, out);
    all.append(out.begin(), out.end());
  }
  return all;
}

// A sensor-like instrument: one 9-byte frame (EB 90 01 02 00 p p c c) every 10 ms.
class FrameSource final : public SimulatedInstrument {
 public:
  void receive(std::span<const std::uint8_t>, Nanos) override {}
  void produce(Nanos now, std::vector<std::uint8_t>& out) override {
    while (next_ <= now) {
      const std::uint8_t frame[] = {0xEB, 0x90, 0x01, 0x02, 0x00, count_, 0x55, 0x12, 0x34};
      out.insert(out.end(), std::begin(frame), std::end(frame));
      ++count_;
      next_ += 10ms;
    }
  }
  std::optional<Nanos> nextOutputAt() const override { return next_; }
  void linkReset(Nanos) override { ++resets; }
  int resets = 0;

 private:
  Nanos next_{10ms};
  std::uint8_t count_ = 0;
};

TEST(FaultyInstrument, WithoutFaultsItIsTransparent) {
  TurntableSim plain;
  TurntableSim inner;
  FaultyInstrument faulty(inner, FaultSettings{});
  EXPECT_EQ(queryMany(faulty, 5), queryMany(plain, 5));
  EXPECT_EQ(faulty.counters().units, 5u);
}

TEST(FaultyInstrument, DropsAndDelaysTheGivenReplies) {
  TurntableSim inner;
  FaultSettings settings;
  settings.dropUnits = {2};
  settings.delayUnits = {4};
  FaultyInstrument faulty(inner, settings);
  // Reply 2 never comes; reply 4 is held 150 ms (past the 10 ms we wait), so it arrives with 5.
  EXPECT_EQ(queryMany(faulty, 4), "200\r\n200\r\n");
  std::vector<std::uint8_t> out;
  faulty.produce(Nanos{40ms} + 150ms, out);
  EXPECT_EQ(std::string(out.begin(), out.end()), "200\r\n");
  EXPECT_EQ(faulty.counters().unitsDropped, 1u);
  EXPECT_EQ(faulty.counters().unitsDelayed, 1u);
}

TEST(FaultyInstrument, DelayedReplyIsDueBeyondTheIcdLimit) {
  TurntableSim inner;
  FaultSettings settings;
  settings.delayUnits = {1};
  FaultyInstrument faulty(inner, settings);
  faulty.receive(bytes("*IDN?\n"), Nanos{0});
  std::vector<std::uint8_t> out;
  faulty.produce(Nanos{49ms}, out);
  EXPECT_TRUE(out.empty());
  ASSERT_TRUE(faulty.nextOutputAt().has_value());
  EXPECT_GT(*faulty.nextOutputAt(), Nanos{50ms});
}

TEST(FaultyInstrument, DropsAndGarblesTheGivenBytes) {
  TurntableSim inner;
  FaultSettings settings;
  settings.dropBytes = {1};
  settings.garbleBytes = {7};
  FaultyInstrument faulty(inner, settings);
  const std::string got = queryMany(faulty, 2);
  ASSERT_EQ(got.size(), 9u);
  EXPECT_EQ(got.substr(0, 4), "00\r\n");  // "2" of the first reply gone
  EXPECT_EQ(got[4], '2');
  EXPECT_NE(got[5], '0');  // byte 7 of the stream = the 2nd reply's 2nd char
  EXPECT_EQ(got.substr(6), "0\r\n");
  EXPECT_EQ(faulty.counters().bytesDropped, 1u);
  EXPECT_EQ(faulty.counters().bytesGarbled, 1u);
}

TEST(FaultyInstrument, GarblesSyncAndLengthOfSensorFrames) {
  FrameSource inner;
  FaultSettings settings;
  settings.framing = OutputFraming::SensorFrames;
  settings.garbleSyncUnits = {1};
  settings.garbleLengthUnits = {2};
  FaultyInstrument faulty(inner, settings);
  std::vector<std::uint8_t> out;
  faulty.produce(Nanos{35ms}, out);
  ASSERT_EQ(out.size(), 27u);
  EXPECT_TRUE(out[0] != 0xEB || out[1] != 0x90);
  EXPECT_TRUE(out[9] == 0xEB && out[10] == 0x90);
  EXPECT_TRUE(out[12] != 0x02 || out[13] != 0x00);
  EXPECT_TRUE(out[18] == 0xEB && out[21] == 0x02 && out[22] == 0x00);
  EXPECT_EQ(faulty.counters().syncGarbled, 1u);
  EXPECT_EQ(faulty.counters().lengthGarbled, 1u);
}

TEST(FaultyInstrument, ProbabilisticFaultsAreDeterministicForASeed) {
  FaultSettings settings;
  settings.seed = 7;
  settings.dropUnitProbability = 0.2;
  settings.garbleByteProbability = 0.05;
  settings.dropByteProbability = 0.02;
  settings.delayProbability = 0.1;
  auto run = [](const FaultSettings& s) {
    TurntableSim inner;
    FaultyInstrument faulty(inner, s);
    return std::make_pair(queryMany(faulty, 300, 200ms), faulty.counters());
  };
  const auto a = run(settings);
  const auto b = run(settings);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  settings.seed = 8;
  EXPECT_NE(run(settings).first, a.first);
  // Roughly the configured rates (300 units, ~1500 bytes).
  EXPECT_GT(a.second.unitsDropped, 30u);
  EXPECT_LT(a.second.unitsDropped, 95u);
  EXPECT_GT(a.second.bytesGarbled, 20u);
  EXPECT_GT(a.second.unitsDelayed, 10u);
}

TEST(FaultyInstrument, ScheduledLinkDropBreaksTheLoopbackUntilRestored) {
  SimulatedClock clock;
  FrameSource inner;
  FaultSettings settings;
  settings.framing = OutputFraming::SensorFrames;
  settings.linkDrops = {LinkDrop{Nanos{100ms}, Nanos{300ms}}};
  FaultyInstrument faulty(inner, settings);
  LoopbackTransport link(faulty, clock, "sensor");
  faulty.attachLink(&link);
  ASSERT_TRUE(link.open());
  std::vector<std::uint8_t> buffer(64);
  std::size_t got = 0;
  Result<std::size_t> r = 0u;
  for (;;) {
    r = link.read(buffer, 50ms);
    if (!r) break;
    got += *r;
  }
  EXPECT_EQ(r.error().code, Errc::Disconnected);
  EXPECT_EQ(got, 9u * 9u);  // frames at 10 .. 90 ms arrived
  EXPECT_FALSE(faulty.linkUp());
  EXPECT_TRUE(link.isOpen());  // open but broken: every call says Disconnected
  EXPECT_EQ(link.writeAll(bytes("x"), 1ms).error().code, Errc::Disconnected);
  link.close();
  EXPECT_FALSE(link.open());  // the link is down: refused
  clock.sleepFor(350ms);
  EXPECT_FALSE(link.open());  // nothing has noticed the time yet ...
  std::vector<std::uint8_t> out;
  faulty.produce(clock.now(), out);  // ... the instrument does, and restores the link
  EXPECT_TRUE(faulty.linkUp());
  ASSERT_TRUE(link.open());
  auto again = link.read(buffer, 50ms);
  ASSERT_TRUE(again);
  EXPECT_EQ(buffer[0], 0xEB);
  EXPECT_GE(inner.resets, 2);  // at the drop and at the return
  EXPECT_EQ(faulty.counters().linkDrops, 1u);
}

TEST(FaultSettings, RefusesBadSettingsNamingTheField) {
  FaultSettings settings;
  settings.dropByteProbability = 1.5;
  auto ok = settings.validate();
  ASSERT_FALSE(ok);
  EXPECT_NE(ok.error().message.find("dropByteProbability"), std::string::npos);
  settings = {};
  settings.dropUnits = {0};
  EXPECT_FALSE(settings.validate());
  TurntableSim inner;
  EXPECT_THROW(FaultyInstrument(inner, settings), std::invalid_argument);
}

}  // namespace
}  // namespace sb::devices::sim
