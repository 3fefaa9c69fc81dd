// StarSimulatorDriver against the simulated star simulator: over a REAL pty and REAL loopback TCP
// on the steady clock (short settle time), and in-process on a SimulatedClock for the ICD's 5 s
// settle bound and the injected faults.

#include "devices/star_simulator_driver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "devices/serial_transport.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument_server.h"
#include "devices/sim/loopback_transport.h"
#include "devices/sim/pty_endpoint.h"
#include "devices/sim/star_simulator_sim.h"
#include "devices/sim/tcp_listener.h"
#include "devices/tcp_transport.h"

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

sim::StarSimulatorSimSettings fastSettle() {
  sim::StarSimulatorSimSettings s;
  s.settleTime = 60ms;
  return s;
}

// A loaded 2-core CI machine can hold a serving thread off for longer than the ICD's 100 ms: the
// real-time tests widen the reply timeout (the ICD value is exercised on simulated time below).
StarSimulatorDriverOptions realTimeOptions() {
  StarSimulatorDriverOptions options;
  options.replyTimeout = 1000ms;
  return options;
}

void identifySetAndWaitStable(StarSimulatorDriver& driver) {
  auto connected = driver.connect();
  ASSERT_TRUE(connected) << connected.error().message;
  EXPECT_EQ(driver.identify().value(), "StarBench,SS-1-SIM,SIM0002,1.0.0");
  ASSERT_TRUE(driver.setMagnitude(3.456));  // sent rounded, as the device keeps it
  EXPECT_DOUBLE_EQ(driver.magnitude().value(), 3.46);
  ASSERT_TRUE(driver.setBand(SpectralBand{450, 900}));
  EXPECT_EQ(driver.band().value(), (SpectralBand{450, 900}));
  ASSERT_TRUE(driver.setLamp(true));
  EXPECT_TRUE(driver.lamp().value());
  auto waited = driver.waitStable();
  ASSERT_TRUE(waited) << waited.error().message;
  EXPECT_GE(*waited, Nanos{0});
  auto state = driver.state();
  ASSERT_TRUE(state);
  EXPECT_TRUE(state->status.lampOn && state->status.outputStable);
  EXPECT_DOUBLE_EQ(state->magnitude, 3.46);
}

std::filesystem::path ptyPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("starbench-drv-" + std::to_string(::getpid())) / name;
}

TEST(StarSimulatorDriver, SetsMagnitudeAndWaitsStableOverARealPty) {
  SteadyClock clock;
  sim::StarSimulatorSim device(fastSettle());
  auto pty = PtyEndpoint::create(PtySettings{ptyPath("star_simulator"), 9600});
  ASSERT_TRUE(pty) << pty.error().message;
  const std::string path = (*pty)->address();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*pty));
  sim::InstrumentServer server(device, std::move(endpoints), clock, {"star_simulator"});
  server.start();
  StarSimulatorDriver driver(std::make_unique<SerialTransport>(SerialSettings{path, 9600}), clock,
                             realTimeOptions());
  identifySetAndWaitStable(driver);
}

TEST(StarSimulatorDriver, SetsMagnitudeAndWaitsStableOverLoopbackTcp) {
  SteadyClock clock;
  sim::StarSimulatorSim device(fastSettle());
  auto listener = TcpListener::create(TcpListenerSettings{});
  ASSERT_TRUE(listener) << listener.error().message;
  const std::uint16_t port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*listener));
  sim::InstrumentServer server(device, std::move(endpoints), clock, {"star_simulator"});
  server.start();
  StarSimulatorDriver driver(std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", port, 2000ms}), clock,
                             realTimeOptions());
  identifySetAndWaitStable(driver);
}

struct LoopbackBench {
  explicit LoopbackBench(sim::FaultSettings faults = {}, sim::StarSimulatorSimSettings settings = {})
      : device(settings), faulty(device, faults) {
    auto loop = std::make_unique<sim::LoopbackTransport>(faulty, clock, "star_simulator");
    link = loop.get();
    faulty.attachLink(link);
    driver = std::make_unique<StarSimulatorDriver>(std::move(loop), clock);
  }
  SimulatedClock clock;
  sim::StarSimulatorSim device;
  sim::FaultyInstrument faulty;
  sim::LoopbackTransport* link = nullptr;
  std::unique_ptr<StarSimulatorDriver> driver;
};

TEST(StarSimulatorDriver, WaitsUpToTheIcdsFiveSecondsByDefault) {
  sim::StarSimulatorSimSettings settings;
  settings.settleTime = 4900ms;
  LoopbackBench bench({}, settings);
  ASSERT_TRUE(bench.driver->connect());
  ASSERT_TRUE(bench.driver->setLamp(true));
  auto waited = bench.driver->waitStable();
  ASSERT_TRUE(waited) << waited.error().message;
  EXPECT_GE(*waited, Nanos{4800ms});
  EXPECT_LE(*waited, Nanos{5000ms});
  // A shorter bound than the settling is a timeout, not a hang.
  ASSERT_TRUE(bench.driver->setMagnitude(2.0));
  auto early = bench.driver->waitStable(Nanos{1s});
  ASSERT_FALSE(early);
  EXPECT_EQ(early.error().code, Errc::Timeout);
  EXPECT_NE(early.error().message.find("not stable within 1000 ms"), std::string::npos)
      << early.error().message;
}

TEST(StarSimulatorDriver, LampFailureWhileWaitingIsError301AndLampOnIsRefused) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  ASSERT_TRUE(bench.driver->setLamp(true));
  bench.device.injectLampFailure(bench.clock.now());
  auto waited = bench.driver->waitStable();
  ASSERT_FALSE(waited);
  EXPECT_EQ(waited.error().code, Errc::DeviceFault);
  EXPECT_EQ(waited.error().deviceCode, 301);
  auto on = bench.driver->setLamp(true);
  ASSERT_FALSE(on);
  EXPECT_EQ(on.error().code, Errc::DeviceFault);
  EXPECT_EQ(on.error().deviceCode, 301);
  EXPECT_EQ(on.error().message, "star simulator: 'LAMP ON' refused: ERR 301,\"Lamp failure\"");
  ASSERT_EQ(bench.driver->exchange().lastDrained().size(), 1u);
  EXPECT_EQ(bench.driver->exchange().lastDrained()[0].code, 301);
  ASSERT_TRUE(bench.driver->reset());
  EXPECT_TRUE(bench.driver->setLamp(true));
}

TEST(StarSimulatorDriver, OverTemperatureWhileWaitingIsError302) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  ASSERT_TRUE(bench.driver->setLamp(true));
  bench.device.injectOverTemperature(bench.clock.now());
  auto waited = bench.driver->waitStable();
  ASSERT_FALSE(waited);
  EXPECT_EQ(waited.error().deviceCode, 302);
}

TEST(StarSimulatorDriver, WaitingWithTheLampOffFailsAtOnce) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  const Nanos before = bench.clock.now();
  auto waited = bench.driver->waitStable();
  ASSERT_FALSE(waited);
  EXPECT_EQ(waited.error().code, Errc::NotUsable);
  EXPECT_LT(bench.clock.now() - before, Nanos{1s});
}

TEST(StarSimulatorDriver, OutOfRangeAndNonFiniteMagnitudesAreRefused) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  auto r = bench.driver->setMagnitude(9.0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::DeviceRefused);
  EXPECT_EQ(r.error().deviceCode, -222);
  EXPECT_NE(r.error().message.find("MAG 9.00"), std::string::npos) << r.error().message;
  EXPECT_EQ(bench.driver->setMagnitude(std::numeric_limits<double>::infinity()).error().code,
            Errc::InvalidArgument);
  EXPECT_DOUBLE_EQ(bench.driver->magnitude().value(), 4.0);  // unchanged
}

TEST(StarSimulatorDriver, QueryTimeoutsResynchroniseAndRetryWithinTheBound) {
  sim::FaultSettings faults;
  faults.dropUnits = {2, 4};  // after *IDN?: the MAG? reply, and that of its first retry
  LoopbackBench bench(faults);
  ASSERT_TRUE(bench.driver->connect());
  // 2 MAG? (dropped), 3 *IDN?, 4 MAG? (dropped), 5 *IDN?, 6 MAG?
  auto m = bench.driver->magnitude();
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_DOUBLE_EQ(*m, 4.0);
  EXPECT_EQ(bench.driver->exchange().resyncCount(), 2u);
  EXPECT_EQ(bench.faulty.counters().unitsDropped, 2u);
}

TEST(StarSimulatorDriver, SettingTimeoutIsAnErrorNamingTheCommand) {
  sim::FaultSettings faults;
  faults.dropUnits = {2};  // the reply to LAMP ON
  LoopbackBench bench(faults);
  ASSERT_TRUE(bench.driver->connect());
  auto r = bench.driver->setLamp(true);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::Timeout);
  EXPECT_NE(r.error().message.find("star simulator: no reply to 'LAMP ON' within 100 ms"), std::string::npos)
      << r.error().message;
  // The device did take it (only the reply was lost); the link is usable afterwards.
  EXPECT_TRUE(bench.driver->lamp().value());
}

TEST(StarSimulatorDriver, ReconnectsAfterALinkDrop) {
  sim::FaultSettings faults;
  LoopbackBench bench(faults);
  ASSERT_TRUE(bench.driver->connect());
  bench.link->dropLink();
  bench.link->restoreLink();
  auto band = bench.driver->band();
  ASSERT_TRUE(band) << band.error().message;
  EXPECT_EQ(*band, (SpectralBand{560, 820}));
  EXPECT_EQ(bench.driver->exchange().reconnectCount(), 1u);
}

}  // namespace
}  // namespace sb::devices
