// TurntableDriver against the simulated controller: through a REAL pty (SerialTransport) and REAL
// loopback TCP (TcpTransport) on the steady clock with a fast profile, and through the in-process
// LoopbackTransport on a SimulatedClock for the slow and faulty paths. Plus the exact bytes a move
// sends, from a scripted fake controller.

#include "devices/turntable_driver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "devices/serial_transport.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument_server.h"
#include "devices/sim/loopback_transport.h"
#include "devices/sim/pty_endpoint.h"
#include "devices/sim/tcp_listener.h"
#include "devices/sim/turntable_sim.h"
#include "devices/tcp_transport.h"
#include "support/scripted_transport.h"

namespace sb::devices {
namespace {

using sb::testing::ScriptedTransport;

using namespace std::chrono_literals;

MotionProfile fastProfile() {
  MotionProfile p;
  p.rateDegPerS = 50.0;
  p.accelDegPerS2 = 200.0;
  p.windowDeg = 0.0001;
  p.dwell = 20ms;
  return p;
}

// Records every byte the driver writes, passes everything through to the real transport.
class RecordingTransport final : public ByteTransport {
 public:
  RecordingTransport(std::unique_ptr<ByteTransport> inner, std::string& sink)
      : inner_(std::move(inner)), sink_(sink) {}
  Status open() override { return inner_->open(); }
  void close() override { inner_->close(); }
  bool isOpen() const override { return inner_->isOpen(); }
  Result<std::size_t> read(std::span<std::uint8_t> b, Nanos t) override { return inner_->read(b, t); }
  Status writeAll(std::span<const std::uint8_t> d, Nanos t) override {
    sink_.append(d.begin(), d.end());
    return inner_->writeAll(d, t);
  }
  void discardInput() override { inner_->discardInput(); }
  std::string describe() const override { return inner_->describe(); }

 private:
  std::unique_ptr<ByteTransport> inner_;
  std::string& sink_;
};

// A well-behaved controller standing at whatever it was last sent, in position at once.
std::string healthyController(const std::string& line, std::map<int, std::string>& pos) {
  if (line == "*IDN?") return "ACME,TT,42,2.0\r\n";
  if (line.size() > 4 && line.substr(0, 2) == "AX") {
    const int axis = line[2] - '0';
    const std::string cmd = line.substr(4);
    if (cmd == "POS?" || cmd == "TARG?")
      return (pos.count(axis) ? pos[axis] : std::string("0.000000")) + "\r\n";
    if (cmd.rfind("POS ", 0) == 0) {
      pos[axis] = cmd.substr(4) + "0";  // 5 decimals sent, 6 reported
      return "OK\r\n";
    }
    if (cmd == "STAT?") return "5\r\n";
    if (cmd == "LIM?") return "-180.0000,180.0000\r\n";
    if (cmd == "RATE?") return "10.0000\r\n";
    if (cmd == "ACC?") return "50.0000\r\n";
    if (cmd == "WIN?") return "0.000050\r\n";
    if (cmd == "DWEL?") return "200\r\n";
    return "OK\r\n";
  }
  return "OK\r\n";
}

TEST(TurntableDriver, SendsExactlyTheseBytesForAMove) {
  SimulatedClock clock;
  std::string sent;
  std::map<int, std::string> pos;
  auto fake = std::make_unique<ScriptedTransport>(
      clock, [&](const std::string& l) { return healthyController(l, pos); }, sent);
  TurntableDriver driver(std::move(fake), clock);
  ASSERT_TRUE(driver.connect());
  EXPECT_EQ(sent,
            "*IDN?\nAX1:ENAB ON\nAX2:ENAB ON\n"
            "AX1:LIM?\nAX1:RATE?\nAX1:ACC?\nAX1:WIN?\nAX1:DWEL?\n"
            "AX2:LIM?\nAX2:RATE?\nAX2:ACC?\nAX2:WIN?\nAX2:DWEL?\n");
  EXPECT_EQ(driver.identify().value(), "ACME,TT,42,2.0");
  sent.clear();
  auto report = driver.move(12.345, -3.5);
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(sent,
            "AX1:POS?\nAX2:POS?\nAX1:POS 12.34500\nAX2:POS -3.50000\n"
            "AX1:STAT?\nAX1:POS?\nAX2:STAT?\nAX2:POS?\n");
  ASSERT_TRUE(report->outer && report->inner);
  EXPECT_DOUBLE_EQ(report->outer->encoderDeg, 12.345);
  EXPECT_DOUBLE_EQ(report->inner->encoderDeg, -3.5);
}

TEST(TurntableDriver, GarbledReplyToAQueryResynchronisesAndRetries) {
  SimulatedClock clock;
  std::string sent;
  std::map<int, std::string> pos{{1, "7.250000"}};
  int posQueries = 0;
  auto fake = std::make_unique<ScriptedTransport>(
      clock,
      [&](const std::string& l) {
        if (l == "AX1:POS?" && ++posQueries == 1)
          return std::string(
              "7.2\x05"
              "0000\r\n");
        return healthyController(l, pos);
      },
      sent);
  TurntableDriver driver(std::move(fake), clock);
  ASSERT_TRUE(driver.connect());
  sent.clear();
  const Nanos before = clock.now();
  auto p = driver.position(Axis::Outer);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_DOUBLE_EQ(*p, 7.25);
  EXPECT_EQ(sent, "AX1:POS?\n*IDN?\nAX1:POS?\n");
  EXPECT_GE(clock.now() - before, Nanos{200ms});  // the ICD's resync wait
  EXPECT_EQ(driver.exchange().resyncCount(), 1u);
}

// A driver connected to the scripted healthy controller, except where `deviate` answers (nullopt:
// the healthy answer); what it sent since connect() is in `sent`.
struct ScriptedDriver {
  using Deviation =
      std::function<std::optional<std::string>(const std::string&, std::map<int, std::string>&)>;
  explicit ScriptedDriver(Deviation deviate)
      : driver(std::make_unique<ScriptedTransport>(
                   clock,
                   [this, deviate](const std::string& l) {
                     if (auto reply = deviate(l, pos)) return *reply;
                     return healthyController(l, pos);
                   },
                   sent),
               clock) {
    connected = driver.connect().has_value();
    sent.clear();
  }
  SimulatedClock clock;
  std::string sent;
  std::map<int, std::string> pos;
  TurntableDriver driver;
  bool connected = false;
};

TEST(TurntableDriver, GarbledReplyToASettingIsAProtocolErrorAndNotResent) {
  ScriptedDriver d([](const std::string& l, auto&) -> std::optional<std::string> {
    if (l.rfind("AX1:POS ", 0) == 0) return "O#\r\n";
    return std::nullopt;
  });
  ASSERT_TRUE(d.connected);
  auto r = d.driver.move(1.0, std::nullopt);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::Protocol);
  EXPECT_NE(r.error().message.find("AX1:POS 1.00000"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("outer axis"), std::string::npos) << r.error().message;
  // The garbled reply leaves open whether the controller took it: its target says it did not.
  EXPECT_NE(r.error().message.find("AX1:TARG? reads 0.000000: the outer axis did not take it"),
            std::string::npos)
      << r.error().message;
  EXPECT_EQ(d.sent, "AX1:POS?\nAX1:POS 1.00000\n*IDN?\nAX1:TARG?\n");
}

TEST(TurntableDriver, AMoveCommandThatNeverArrivedIsATimeoutAfterAskingTheTarget) {
  ScriptedDriver d([](const std::string& l, auto&) -> std::optional<std::string> {
    if (l.rfind("AX1:POS ", 0) == 0) return "";  // lost on the way in: no reply, no move
    return std::nullopt;
  });
  ASSERT_TRUE(d.connected);
  auto r = d.driver.move(2.0, std::nullopt);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::Timeout);
  EXPECT_NE(r.error().message.find("AX1:TARG? reads 0.000000: the outer axis did not take it"),
            std::string::npos)
      << r.error().message;
  EXPECT_EQ(d.sent, "AX1:POS?\nAX1:POS 2.00000\n*IDN?\nAX1:TARG?\n");  // not re-sent, nothing to stop
}

TEST(TurntableDriver, WhenNotEvenTheTargetCanBeReadBothAxesOfTheMoveAreStopped) {
  ScriptedDriver d([](const std::string& l, std::map<int, std::string>& pos) -> std::optional<std::string> {
    if (l.rfind("AX2:POS ", 0) == 0) {
      pos[2] = l.substr(8) + "0";  // taken, but the reply is lost ...
      return "";
    }
    if (l == "AX2:TARG?") return "";  // ... and so is every answer about it
    return std::nullopt;
  });
  ASSERT_TRUE(d.connected);
  auto r = d.driver.move(1.0, -1.0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::Timeout);
  EXPECT_NE(r.error().message.find("where the inner axis is going is unknown"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("stopped the outer axis (AX1:STOP); stopped the inner axis (AX2:STOP)"),
            std::string::npos)
      << r.error().message;
  EXPECT_EQ(d.sent,
            "AX1:POS?\nAX2:POS?\nAX1:POS 1.00000\nAX2:POS -1.00000\n*IDN?\n"
            "AX2:TARG?\n*IDN?\nAX2:TARG?\n*IDN?\nAX2:TARG?\n*IDN?\nAX1:STOP\nAX2:STOP\n");
}

TEST(TurntableDriver, ResyncRefusesAnotherInstrumentsIdentity) {
  SimulatedClock clock;
  std::string sent;
  std::map<int, std::string> pos;
  int idn = 0;
  bool silent = false;
  auto fake = std::make_unique<ScriptedTransport>(
      clock,
      [&](const std::string& l) {
        if (l == "*IDN?") return std::string(++idn == 1 ? "ACME,TT,42,2.0\r\n" : "OTHER,BOX,1,1\r\n");
        if (silent) return std::string();
        return healthyController(l, pos);
      },
      sent);
  TurntableDriver driver(std::move(fake), clock);
  ASSERT_TRUE(driver.connect());
  silent = true;
  auto s = driver.status(Axis::Inner);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, Errc::Protocol);
  EXPECT_NE(s.error().message.find("ACME,TT,42,2.0"), std::string::npos) << s.error().message;
}

// ---- real transports, steady clock ----

// A loaded 2-core CI machine can hold a serving thread off for longer than the ICD's 50 ms: the
// real-time tests widen the reply timeout (the ICD value is exercised on simulated time below).
TurntableDriverOptions realTimeOptions() {
  TurntableDriverOptions options;
  options.profile = fastProfile();
  options.replyTimeout = 1000ms;
  return options;
}

std::filesystem::path ptyPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("starbench-drv-" + std::to_string(::getpid())) / name;
}

void connectMoveAndRead(Turntable& driver) {
  auto connected = driver.connect();
  ASSERT_TRUE(connected) << connected.error().message;
  EXPECT_EQ(driver.identify().value(), "StarBench,TT-2AX-SIM,SIM0001,1.0.0");
  auto limits = driver.limits(Axis::Inner);
  ASSERT_TRUE(limits);
  EXPECT_EQ(limits->minDeg, -90.0);
  EXPECT_EQ(limits->maxDeg, 90.0);
  auto profile = driver.profile(Axis::Outer);
  ASSERT_TRUE(profile);
  EXPECT_EQ(profile->rateDegPerS, 50.0);
  EXPECT_EQ(profile->dwell, 20ms);
  auto report = driver.move(2.0, -1.5);
  ASSERT_TRUE(report) << report.error().message;
  ASSERT_TRUE(report->outer && report->inner);
  EXPECT_NEAR(report->outer->encoderDeg, 2.0, 0.0001 + 1e-9);
  EXPECT_NEAR(report->inner->encoderDeg, -1.5, 0.0001 + 1e-9);
  EXPECT_GT(report->settleTime(), Nanos{20ms});  // at least the dwell
  auto status = driver.status(Axis::Outer);
  ASSERT_TRUE(status);
  EXPECT_TRUE(status->enabled && status->inPosition && !status->moving);
  EXPECT_NEAR(driver.position(Axis::Inner).value(), -1.5, 0.0001 + 1e-9);
}

TEST(TurntableDriver, IdentifiesMovesAndSettlesOverARealPty) {
  SteadyClock clock;
  sim::TurntableSim turntable;
  auto pty = PtyEndpoint::create(PtySettings{ptyPath("turntable"), 115200});
  ASSERT_TRUE(pty) << pty.error().message;
  const std::string path = (*pty)->address();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*pty));
  sim::InstrumentServer server(turntable, std::move(endpoints), clock, {"turntable"});
  server.start();
  TurntableDriverOptions options = realTimeOptions();
  TurntableDriver driver(std::make_unique<SerialTransport>(SerialSettings{path, 115200}), clock, options);
  connectMoveAndRead(driver);
  driver.disconnect();
}

TEST(TurntableDriver, IdentifiesMovesAndSettlesOverLoopbackTcp) {
  SteadyClock clock;
  sim::TurntableSim turntable;
  auto listener = TcpListener::create(TcpListenerSettings{});
  ASSERT_TRUE(listener) << listener.error().message;
  const std::uint16_t port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*listener));
  sim::InstrumentServer server(turntable, std::move(endpoints), clock, {"turntable"});
  server.start();
  TurntableDriverOptions options = realTimeOptions();
  TurntableDriver driver(std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", port, 2000ms}), clock,
                         options);
  connectMoveAndRead(driver);
}

TEST(TurntableDriver, ReconnectsAfterTheTcpLinkIsPulled) {
  SteadyClock clock;
  sim::TurntableSim turntable;
  auto listener = TcpListener::create(TcpListenerSettings{});
  ASSERT_TRUE(listener) << listener.error().message;
  const std::uint16_t port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*listener));
  sim::InstrumentServer server(turntable, std::move(endpoints), clock, {"turntable"});
  server.start();
  TurntableDriverOptions options = realTimeOptions();
  TurntableDriver driver(std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", port, 500ms}), clock,
                         options);
  ASSERT_TRUE(driver.connect());
  server.linkControl().dropLink();
  std::thread restorer([&] {
    std::this_thread::sleep_for(150ms);
    server.linkControl().restoreLink();
  });
  auto status = driver.status(Axis::Outer);  // a query: retried after the reconnect
  restorer.join();
  ASSERT_TRUE(status) << status.error().message;
  EXPECT_TRUE(status->enabled);
  EXPECT_GE(driver.exchange().reconnectCount(), 1u);
}

// The simulated controller behind injected faults, served on loopback TCP; the driver records
// what it sends. Default profile, no profile set at connect: kConnectReplies below holds.
struct ServedFaultyTurntable {
  explicit ServedFaultyTurntable(sim::FaultSettings faults) : faulty(turntable, faults) {
    auto listener = TcpListener::create(TcpListenerSettings{});
    if (!listener) throw std::runtime_error(listener.error().message);
    const std::uint16_t port = (*listener)->port();
    std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
    endpoints.push_back(std::move(*listener));
    server = std::make_unique<sim::InstrumentServer>(faulty, std::move(endpoints), clock,
                                                     sim::InstrumentServerOptions{"turntable"});
    server->start();
    TurntableDriverOptions options;
    options.replyTimeout = 300ms;  // a loaded CI machine; a lost reply costs this plus the resync wait
    driver = std::make_unique<TurntableDriver>(
        std::make_unique<RecordingTransport>(
            std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", port, 2000ms}), sent),
        clock, options);
  }
  SteadyClock clock;
  sim::TurntableSim turntable;
  sim::FaultyInstrument faulty;
  std::unique_ptr<sim::InstrumentServer> server;
  std::string sent;
  std::unique_ptr<TurntableDriver> driver;
};

// connect(): *IDN?, 2 x ENAB, 2 x (LIM?, RATE?, ACC?, WIN?, DWEL?).
constexpr std::uint64_t kConnectReplies = 13;

TEST(TurntableDriver, ALostMoveReplyOverTcpIsConfirmedByTheTargetQuery) {
  sim::FaultSettings faults;
  faults.dropUnits = {kConnectReplies + 2};  // AX1:POS? is answered, the reply to AX1:POS 0.1 is lost
  ServedFaultyTurntable served(faults);
  ASSERT_TRUE(served.driver->connect());
  served.sent.clear();
  auto r = served.driver->move(0.1, std::nullopt);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->outer->encoderDeg, 0.1, 0.00005 + 1e-9);
  EXPECT_EQ(served.sent.rfind("AX1:POS?\nAX1:POS 0.10000\n*IDN?\nAX1:TARG?\n", 0), 0u)
      << served.sent.substr(0, 80);
}

TEST(TurntableDriver, AnAxisRefusedInATwoAxisMoveOverTcpStopsTheOtherOne) {
  ServedFaultyTurntable served(sim::FaultSettings{});
  ASSERT_TRUE(served.driver->connect());
  served.sent.clear();
  auto r = served.driver->move(20.0, 95.0);  // inner beyond the controller's 90 deg: -222
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::DeviceRefused);
  EXPECT_EQ(r.error().deviceCode, -222);
  EXPECT_NE(r.error().message.find("'AX2:POS 95.00000' refused"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("stopped the outer axis (AX1:STOP)"), std::string::npos)
      << r.error().message;
  EXPECT_NE(served.sent.find("AX1:POS 20.00000\nAX2:POS 95.00000\nSYST:ERR?\n"), std::string::npos)
      << served.sent;
  // The outer axis is no longer going to 20: it decelerates to rest at once, a fraction of a degree out.
  auto outer = served.driver->target(Axis::Outer);
  ASSERT_TRUE(outer) << outer.error().message;
  EXPECT_LT(*outer, 1.0);
  auto inner = served.driver->target(Axis::Inner);
  ASSERT_TRUE(inner) << inner.error().message;
  EXPECT_EQ(*inner, 0.0);
}

// ---- in-process, simulated time, injected faults ----

struct LoopbackBench {
  explicit LoopbackBench(sim::FaultSettings faults = {}, std::string* sink = nullptr)
      : faulty(turntable, faults) {
    auto loop = std::make_unique<sim::LoopbackTransport>(faulty, clock, "turntable");
    link = loop.get();
    faulty.attachLink(link);
    std::unique_ptr<ByteTransport> transport = std::move(loop);
    if (sink) transport = std::make_unique<RecordingTransport>(std::move(transport), *sink);
    driver = std::make_unique<TurntableDriver>(std::move(transport), clock);
  }
  SimulatedClock clock;
  sim::TurntableSim turntable;
  sim::FaultyInstrument faulty;
  sim::LoopbackTransport* link = nullptr;
  std::unique_ptr<TurntableDriver> driver;
};

TEST(TurntableDriver, MovesOnSimulatedTimeWithTheDefaultProfile) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  EXPECT_EQ(bench.faulty.counters().units, kConnectReplies);
  auto report = bench.driver->move(30.0, std::nullopt);
  ASSERT_TRUE(report) << report.error().message;
  ASSERT_TRUE(report->outer);
  EXPECT_FALSE(report->inner);
  EXPECT_NEAR(report->outer->encoderDeg, 30.0, 0.00005 + 1e-9);
  // 30 deg at 10 deg/s, 50 deg/s^2: 3.2 s of motion plus 200 ms dwell.
  EXPECT_GE(report->settleTime(), Nanos{3400ms});
  EXPECT_LT(report->settleTime(), bench.driver->moveTimeout(30.0, MotionProfile{}));
}

TEST(TurntableDriver, QueryReplyTimeoutResynchronisesAndRetries) {
  sim::FaultSettings faults;
  faults.dropUnits = {kConnectReplies + 1};  // the reply to the move's AX1:POS?
  std::string sent;
  LoopbackBench bench(faults, &sent);
  ASSERT_TRUE(bench.driver->connect());
  sent.clear();
  auto report = bench.driver->move(0.5, std::nullopt);
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(sent.rfind("AX1:POS?\n*IDN?\nAX1:POS?\nAX1:POS 0.50000\n", 0), 0u) << sent.substr(0, 80);
  EXPECT_EQ(bench.driver->exchange().resyncCount(), 1u);
}

TEST(TurntableDriver, LateReplyIsNeverTakenForTheNextCommands) {
  sim::FaultSettings faults;
  // The reply to the first AX1:LIM? after connect, held back beyond the resync wait too, so that
  // it lands behind the resync's own *IDN?.
  faults.delayUnits = {kConnectReplies + 1};
  faults.delay = 300ms;
  LoopbackBench bench(faults);
  ASSERT_TRUE(bench.driver->connect());
  auto limits = bench.driver->limits(Axis::Outer);
  ASSERT_TRUE(limits) << limits.error().message;
  EXPECT_EQ(limits->minDeg, -180.0);
  EXPECT_EQ(limits->maxDeg, 180.0);
  // Had the late "-180.0000,180.0000" been taken for any of these, they would be wrong or fail.
  auto profile = bench.driver->profile(Axis::Outer);
  ASSERT_TRUE(profile) << profile.error().message;
  EXPECT_EQ(profile->rateDegPerS, 10.0);
  EXPECT_EQ(profile->accelDegPerS2, 50.0);
  EXPECT_EQ(profile->windowDeg, 0.00005);
  EXPECT_EQ(profile->dwell, 200ms);
  EXPECT_EQ(bench.faulty.counters().unitsDelayed, 1u);
  EXPECT_GE(bench.driver->exchange().resyncCount(), 1u);
}

TEST(TurntableDriver, ALostReplyToAMoveIsCheckedAgainstTheTargetAndTheMoveCompletes) {
  sim::FaultSettings faults;
  faults.dropUnits = {kConnectReplies + 2};  // the reply to AX1:POS 3.00000
  std::string sent;
  LoopbackBench bench(faults, &sent);
  ASSERT_TRUE(bench.driver->connect());
  sent.clear();
  auto r = bench.driver->move(3.0, std::nullopt);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->outer->encoderDeg, 3.0, 0.00005 + 1e-9);
  // Resynchronised, asked where the axis is going, and not re-sent.
  EXPECT_EQ(sent.rfind("AX1:POS?\nAX1:POS 3.00000\n*IDN?\nAX1:TARG?\nAX1:STAT?\n", 0), 0u)
      << sent.substr(0, 80);
  std::size_t count = 0;
  for (auto at = sent.find("AX1:POS 3.00000\n"); at != std::string::npos;
       at = sent.find("AX1:POS 3.00000\n", at + 1)) {
    ++count;
  }
  EXPECT_EQ(count, 1u);
}

TEST(TurntableDriver, RefusedTargetNamesAxisCommandAndCodeAndDrainsTheErrorQueue) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  auto r = bench.driver->move(std::nullopt, 95.0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::DeviceRefused);
  EXPECT_EQ(r.error().deviceCode, -222);
  EXPECT_EQ(r.error().message,
            "turntable: 'AX2:POS 95.00000' refused: ERR -222,\"Data out of range\" (inner axis)");
  ASSERT_EQ(bench.driver->exchange().lastDrained().size(), 1u);
  EXPECT_EQ(bench.driver->exchange().lastDrained()[0].code, -222);
}

TEST(TurntableDriver, FollowingErrorFailsTheMoveNamingTheAxisAndCode201) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  bench.turntable.injectFollowingError(Axis::Inner, bench.clock.now() + 300ms);
  auto r = bench.driver->move(5.0, 5.0);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::DeviceFault);
  EXPECT_EQ(r.error().deviceCode, 201);
  EXPECT_NE(r.error().message.find("inner axis"), std::string::npos) << r.error().message;
  // The outer axis, still under way to 5, is stopped; the faulted inner one stopped by itself.
  EXPECT_NE(r.error().message.find("stopped the outer axis (AX1:STOP)"), std::string::npos)
      << r.error().message;
  EXPECT_EQ(r.error().message.find("AX2:STOP"), std::string::npos) << r.error().message;
  auto outerTarget = bench.driver->target(Axis::Outer);
  ASSERT_TRUE(outerTarget) << outerTarget.error().message;
  EXPECT_LT(*outerTarget, 5.0);
  // Refused until cleared, then it moves again.
  auto again = bench.driver->move(std::nullopt, 1.0);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().deviceCode, 201);
  ASSERT_TRUE(bench.driver->clearFault(Axis::Inner));
  EXPECT_TRUE(bench.driver->move(std::nullopt, 1.0));
}

TEST(TurntableDriver, EmergencyStopIsAnErrorWithCode203) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  bench.turntable.setEmergencyStop(true, bench.clock.now());
  auto r = bench.driver->move(1.0, std::nullopt);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::DeviceFault);
  EXPECT_EQ(r.error().deviceCode, 203);
}

TEST(TurntableDriver, ReconnectsAfterALinkDropAndReEnables) {
  sim::FaultSettings faults;
  LoopbackBench bench(faults);
  ASSERT_TRUE(bench.driver->connect());
  bench.link->dropLink();
  bench.link->restoreLink();  // back at once; the driver still sees its link broken
  auto report = bench.driver->move(1.0, std::nullopt);
  ASSERT_TRUE(report) << report.error().message;
  EXPECT_EQ(bench.driver->exchange().reconnectCount(), 1u);
  EXPECT_TRUE(bench.driver->status(Axis::Inner).value().enabled);
}

TEST(TurntableDriver, ALinkThatNeverComesBackIsADisconnectedError) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  bench.link->dropLink();
  auto r = bench.driver->position(Axis::Outer);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::Disconnected);
  EXPECT_NE(r.error().message.find("not re-established"), std::string::npos) << r.error().message;
}

TEST(TurntableDriver, RefusesNonFiniteTargetsAndEmptyMoves) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  EXPECT_EQ(bench.driver->move(std::nullopt, std::nullopt).error().code, Errc::InvalidArgument);
  auto r = bench.driver->move(std::numeric_limits<double>::quiet_NaN(), std::nullopt);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::InvalidArgument);
  EXPECT_NE(r.error().message.find("outer axis"), std::string::npos);
}

TEST(TurntableDriver, SetProfileReadsBackWhatTheControllerKept) {
  LoopbackBench bench;
  ASSERT_TRUE(bench.driver->connect());
  ASSERT_TRUE(bench.driver->setProfile(Axis::Inner, fastProfile()));
  auto p = bench.driver->profile(Axis::Inner);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->rateDegPerS, 50.0);
  EXPECT_EQ(p->accelDegPerS2, 200.0);
  EXPECT_EQ(p->windowDeg, 0.0001);
  EXPECT_EQ(p->dwell, 20ms);
  MotionProfile bad = fastProfile();
  bad.rateDegPerS = 80.0;
  auto r = bench.driver->setProfile(Axis::Outer, bad);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().deviceCode, -222);
  EXPECT_NE(r.error().message.find("AX1:RATE 80.0000"), std::string::npos) << r.error().message;
  EXPECT_TRUE(bench.driver->stop());
  EXPECT_TRUE(bench.driver->reset());
}

}  // namespace
}  // namespace sb::devices
