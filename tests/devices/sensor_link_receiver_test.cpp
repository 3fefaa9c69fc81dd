// SensorLinkReceiver against the simulated star sensor: 50 Hz frames over a REAL pty and REAL
// loopback TCP on the steady clock, and in-process on a SimulatedClock with wire faults injected
// (CRC errors, dropped frames, garbled sync words, link drops): every fault counted, no hang, and
// no wrong frame passed on.

#include "devices/sensor_link_receiver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "devices/serial_transport.h"
#include "devices/sim/bench_truth.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument_server.h"
#include "devices/sim/loopback_transport.h"
#include "devices/sim/pty_endpoint.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/sim/tcp_listener.h"
#include "devices/tcp_transport.h"

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

class StillTruth final : public sim::BenchTruth {
 public:
  sim::FrameAngles trueAngles(Nanos) const override { return {}; }
  sim::StarLight starLight(Nanos) const override { return {true, 4.0, 560, 820}; }
};

sim::SensorSimParams fastParams() {
  auto p = sim::SensorSimParams::calibrated();
  p.timing.frameRateHz = 50.0;
  p.timing.exposure = 10ms;
  return p;
}

std::unique_ptr<sim::SimulatedSensor> makeSensor(const sim::BenchTruth& truth, Nanos start) {
  auto sensor = sim::SimulatedSensor::create(fastParams(), {}, truth, start);
  EXPECT_TRUE(sensor) << (sensor ? "" : sensor.error().message);
  return sensor ? std::move(*sensor) : nullptr;
}

// Takes `count` star lists, checking they are whole, ordered and centred near the detector middle.
std::vector<StarList> takeStarLists(SensorLinkReceiver& receiver, int count, Nanos timeout) {
  std::vector<StarList> lists;
  Nanos lastArrival{-1};
  for (int i = 0; i < count * 3 && static_cast<int>(lists.size()) < count; ++i) {
    auto f = receiver.next(timeout);
    if (!f) {
      ADD_FAILURE() << f.error().message;
      break;
    }
    EXPECT_GE(f->arrivedAt, lastArrival);
    lastArrival = f->arrivedAt;
    if (const auto* list = std::get_if<StarList>(&f->frame)) lists.push_back(*list);
  }
  for (const auto& list : lists) {
    EXPECT_EQ(list.stars.size(), 1u);
    if (!list.stars.empty()) {
      EXPECT_NEAR(list.stars[0].xPx, 511.5, 20.0);
      EXPECT_NEAR(list.stars[0].yPx, 511.5, 20.0);
    }
  }
  return lists;
}

std::filesystem::path ptyPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("starbench-drv-" + std::to_string(::getpid())) / name;
}

TEST(SensorLinkReceiver, StreamsFramesOverARealPty) {
  SteadyClock clock;
  StillTruth truth;
  auto sensor = makeSensor(truth, clock.now());
  ASSERT_TRUE(sensor);
  auto pty = PtyEndpoint::create(PtySettings{ptyPath("sensor"), 921600});
  ASSERT_TRUE(pty) << pty.error().message;
  const std::string path = (*pty)->address();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*pty));
  sim::InstrumentServer server(*sensor, std::move(endpoints), clock, {"sensor"});
  server.start();
  SensorLinkReceiver receiver(std::make_unique<SerialTransport>(SerialSettings{path, 921600}), clock);
  ASSERT_TRUE(receiver.open());
  const auto lists = takeStarLists(receiver, 10, 2s);
  ASSERT_EQ(lists.size(), 10u);
  for (std::size_t i = 1; i < lists.size(); ++i)
    EXPECT_EQ(lists[i].frameCounter, lists[i - 1].frameCounter + 1);
  EXPECT_GE(receiver.counters().starLists, 10u);
  EXPECT_EQ(receiver.counters().crcErrors, 0u);
  server.stop();
}

TEST(SensorLinkReceiver, StreamsFramesOverLoopbackTcpAndReconnectsAfterAPulledLink) {
  SteadyClock clock;
  StillTruth truth;
  auto sensor = makeSensor(truth, clock.now());
  ASSERT_TRUE(sensor);
  auto listener = TcpListener::create(TcpListenerSettings{});
  ASSERT_TRUE(listener) << listener.error().message;
  const std::uint16_t port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*listener));
  sim::InstrumentServer server(*sensor, std::move(endpoints), clock, {"sensor"});
  server.start();
  SensorLinkReceiver receiver(std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", port, 500ms}), clock);
  ASSERT_TRUE(receiver.open());
  ASSERT_EQ(takeStarLists(receiver, 5, 2s).size(), 5u);
  server.linkControl().dropLink();
  std::thread restorer([&] {
    std::this_thread::sleep_for(200ms);
    server.linkControl().restoreLink();
  });
  const auto after = takeStarLists(receiver, 5, 3s);
  restorer.join();
  EXPECT_EQ(after.size(), 5u);
  EXPECT_GE(receiver.counters().reconnects, 1u);
}

// The in-process loopback does not advance the instrument while its link is down, so a scheduled
// drop would never end on its own: this stands in for the cable coming back, checked at each of
// the receiver's re-open attempts.
class ReopeningTransport final : public ByteTransport {
 public:
  ReopeningTransport(std::unique_ptr<ByteTransport> inner, std::function<void()> onRefused)
      : inner_(std::move(inner)), onRefused_(std::move(onRefused)) {}
  Status open() override {
    auto o = inner_->open();
    if (o || !onRefused_) return o;
    onRefused_();
    return inner_->open();
  }
  void close() override { inner_->close(); }
  bool isOpen() const override { return inner_->isOpen(); }
  Result<std::size_t> read(std::span<std::uint8_t> b, Nanos t) override { return inner_->read(b, t); }
  Status writeAll(std::span<const std::uint8_t> d, Nanos t) override { return inner_->writeAll(d, t); }
  void discardInput() override { inner_->discardInput(); }
  std::string describe() const override { return inner_->describe(); }

 private:
  std::unique_ptr<ByteTransport> inner_;
  std::function<void()> onRefused_;
};

struct LoopbackBench {
  explicit LoopbackBench(sim::FaultSettings faults, std::optional<Nanos> linkBackAt = std::nullopt)
      : sensor(makeSensor(truth, Nanos{0})), faulty(*sensor, faults) {
    auto loop = std::make_unique<sim::LoopbackTransport>(faulty, clock, "sensor");
    link = loop.get();
    faulty.attachLink(link);
    std::function<void()> restore;
    if (linkBackAt) {
      restore = [this, at = *linkBackAt] {
        if (clock.now() >= at) link->restoreLink();
      };
    }
    receiver = std::make_unique<SensorLinkReceiver>(
        std::make_unique<ReopeningTransport>(std::move(loop), restore), clock);
  }
  SimulatedClock clock;
  StillTruth truth;
  std::unique_ptr<sim::SimulatedSensor> sensor;
  sim::FaultyInstrument faulty;
  sim::LoopbackTransport* link = nullptr;
  std::unique_ptr<SensorLinkReceiver> receiver;
};

sim::FaultSettings framed() {
  sim::FaultSettings f;
  f.framing = sim::OutputFraming::SensorFrames;
  f.seed = 7;
  return f;
}

TEST(SensorLinkReceiver, EstimatesTheSensorClockFromStarListArrivals) {
  LoopbackBench bench(framed());
  ASSERT_TRUE(bench.receiver->open());
  const auto lists = takeStarLists(*bench.receiver, 250, 1s);  // 5 s at 50 Hz
  ASSERT_EQ(lists.size(), 250u);
  const auto estimate = bench.receiver->clockEstimate();
  ASSERT_TRUE(estimate.valid);
  EXPECT_GE(estimate.samples, 200u);
  // Over 5 s with 1 ms of output jitter the drift is only loosely fixed; it stays in its bound.
  EXPECT_LE(std::abs(estimate.driftPpm), 100.0);
  // A star list's exposure end maps to within the ICD's 5 ms before its arrival.
  const auto& last = lists.back();
  const Nanos end = estimate.toHost(last.exposureMidUs + last.exposureUs / 2);
  EXPECT_LE(end, bench.clock.now() + 1ms);
  EXPECT_GE(end, bench.clock.now() - 25ms);
}

TEST(SensorLinkReceiver, CountsCrcErrorsGarbledSyncAndDroppedFramesAndPassesOnlyGoodFrames) {
  auto faults = framed();
  faults.garbleByteProbability = 0.0005;
  faults.garbleSyncProbability = 0.02;
  faults.dropUnitProbability = 0.02;
  LoopbackBench bench(faults);
  ASSERT_TRUE(bench.receiver->open());
  std::uint32_t previous = 0;
  bool first = true;
  int lists = 0;
  for (int i = 0; i < 600; ++i) {
    auto f = bench.receiver->next(1s);
    ASSERT_TRUE(f) << f.error().message;
    if (const auto* list = std::get_if<StarList>(&f->frame)) {
      // A frame passed on is whole: never a counter going back, never a mangled star.
      if (!first) {
        EXPECT_GT(list->frameCounter, previous);
      }
      previous = list->frameCounter;
      first = false;
      ++lists;
      ASSERT_EQ(list->stars.size(), 1u);
      EXPECT_NEAR(list->stars[0].xPx, 511.5, 20.0);
      EXPECT_NEAR(list->stars[0].yPx, 511.5, 20.0);
      EXPECT_EQ(list->exposureUs, 10000u);
    }
  }
  const auto c = bench.receiver->counters();
  const auto& injected = bench.faulty.counters();
  EXPECT_GT(injected.bytesGarbled, 0u);
  EXPECT_GT(injected.syncGarbled, 0u);
  EXPECT_GT(injected.unitsDropped, 0u);
  EXPECT_GT(c.crcErrors, 0u);
  EXPECT_GT(c.bytesDiscarded, 0u);
  EXPECT_GT(c.resyncs, 0u);
  // Every damaged frame is lost, none more: accepted = sent - dropped - damaged (a garbled byte
  // can at most hit one frame; a garbled sync byte loses its frame).
  EXPECT_LE(c.framesAccepted + injected.unitsDropped, injected.units);
  EXPECT_GE(c.framesAccepted + injected.unitsDropped + injected.bytesGarbled + injected.syncGarbled + 2,
            injected.units);
  EXPECT_GT(lists, 500);
}

TEST(SensorLinkReceiver, ReconnectsAfterALinkDropAndCountsIt) {
  auto faults = framed();
  faults.linkDrops = {sim::LinkDrop{1s, 300ms}};
  LoopbackBench bench(faults, Nanos{1300ms});
  ASSERT_TRUE(bench.receiver->open());
  const auto lists = takeStarLists(*bench.receiver, 100, 2s);  // 2 s of frames, the drop inside
  ASSERT_EQ(lists.size(), 100u);
  EXPECT_EQ(bench.receiver->counters().reconnects, 1u);
  // The frames of the 300 ms drop are missing: the counter jumps across it.
  bool jumped = false;
  for (std::size_t i = 1; i < lists.size(); ++i) {
    EXPECT_GT(lists[i].frameCounter, lists[i - 1].frameCounter);
    jumped = jumped || lists[i].frameCounter - lists[i - 1].frameCounter >= 10;
  }
  EXPECT_TRUE(jumped);
}

TEST(SensorLinkReceiver, TimesOutOnASilentLinkWithoutHanging) {
  auto faults = framed();
  faults.dropUnitProbability = 1.0;
  LoopbackBench bench(faults);
  ASSERT_TRUE(bench.receiver->open());
  const Nanos before = bench.clock.now();
  auto f = bench.receiver->next(500ms);
  ASSERT_FALSE(f);
  EXPECT_EQ(f.error().code, Errc::Timeout);
  EXPECT_GE(bench.clock.now() - before, Nanos{500ms});
  EXPECT_LT(bench.clock.now() - before, Nanos{700ms});
}

TEST(SensorLinkReceiver, DiscardPendingDropsWhatWasReceived) {
  LoopbackBench bench(framed());
  ASSERT_TRUE(bench.receiver->open());
  ASSERT_EQ(takeStarLists(*bench.receiver, 3, 1s).size(), 3u);
  bench.receiver->discardPending();
  auto f = bench.receiver->next(1s);
  ASSERT_TRUE(f);
  // What comes next was exposed after the discard.
  EXPECT_GE(f->arrivedAt, bench.clock.now() - 25ms);
  bench.receiver->close();
  EXPECT_EQ(bench.receiver->next(1s).error().code, Errc::Disconnected);
}

}  // namespace
}  // namespace sb::devices
