// How a served instrument treats its host connections, through real loopback TCP sockets and
// real ptys: takeovers reported naming both hosts, no stale bytes or replies carried from one
// connection to the next, replies to a half-closed host, the pty/TCP interplay, no calls into an
// instrument nobody listens to, and the clean-up of run directories left by dead simulators.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "devices/serial_transport.h"
#include "devices/sim/instrument_server.h"
#include "devices/sim/pty_endpoint.h"
#include "devices/sim/sim_bench.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/sim/star_simulator_sim.h"
#include "devices/sim/tcp_listener.h"
#include "devices/sim/turntable_sim.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

constexpr const char* kTurntableIdn = "StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n";

// A plain socket, so that a test can half-close and name its own address.
class RawClient {
 public:
  explicit RawClient(std::uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(port);
    ::inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~RawClient() { close(); }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;

  bool connected() const { return connected_; }
  std::string localAddress() const {
    sockaddr_in addr{};
    socklen_t length = sizeof addr;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &length);
    return "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  }
  void send(const std::string& text) {
    ASSERT_EQ(::send(fd_, text.data(), text.size(), MSG_NOSIGNAL), static_cast<ssize_t>(text.size()));
  }
  void shutdownWrite() { ::shutdown(fd_, SHUT_WR); }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  // Reads until `terminator` has arrived, the peer closed, or `limit` passed (a generous bound for
  // a loaded machine, never an assertion on time). eof() tells whether the peer closed.
  std::string readUntil(const std::string& terminator, std::chrono::milliseconds limit = 3000ms) {
    std::string got;
    const auto end = std::chrono::steady_clock::now() + limit;
    while (got.find(terminator) == std::string::npos && !eof_) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char buffer[256];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) {
        eof_ = true;
        break;
      }
      got.append(buffer, static_cast<std::size_t>(n));
    }
    return got;
  }
  bool eof() const { return eof_; }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool eof_ = false;
};

// Collects the serving thread's reports.
struct EventLog {
  std::mutex mutex;
  std::vector<ServerEvent> events;
  std::function<void(const ServerEvent&)> sink() {
    return [this](const ServerEvent& e) {
      std::lock_guard lock(mutex);
      events.push_back(e);
    };
  }
  std::vector<ServerEvent> takeovers() {
    std::lock_guard lock(mutex);
    std::vector<ServerEvent> out;
    for (const auto& e : events) {
      if (e.kind == ServerEvent::Kind::TakenOver) out.push_back(e);
    }
    return out;
  }
};

struct TcpServed {
  std::unique_ptr<InstrumentServer> server;
  std::uint16_t port = 0;
};

TcpServed serveOnTcp(SimulatedInstrument& instrument, Clock& clock, InstrumentServerOptions options) {
  auto listener = TcpListener::create(TcpListenerSettings{});
  EXPECT_TRUE(listener) << listener.error().message;
  TcpServed out;
  out.port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*listener));
  out.server =
      std::make_unique<InstrumentServer>(instrument, std::move(endpoints), clock, std::move(options));
  out.server->start();
  return out;
}

fs::path ptyPath(const std::string& name) {
  return fs::temp_directory_path() / ("starbench-conntest-" + std::to_string(::getpid())) / name;
}

TEST(ServedConnections, ATakeoverIsReportedNamingBothHostsAndTheOldOneGetsEof) {
  SteadyClock clock;
  TurntableSim turntable;
  EventLog log;
  InstrumentServerOptions options;
  options.name = "turntable";
  options.onEvent = log.sink();
  auto served = serveOnTcp(turntable, clock, options);

  RawClient first(served.port);
  ASSERT_TRUE(first.connected());
  first.send("*IDN?\n");
  EXPECT_EQ(first.readUntil("\r\n"), kTurntableIdn);
  RawClient second(served.port);
  ASSERT_TRUE(second.connected());
  second.send("*IDN?\n");
  EXPECT_EQ(second.readUntil("\r\n"), kTurntableIdn);
  EXPECT_EQ(first.readUntil("\r\n"), "");
  EXPECT_TRUE(first.eof());

  const auto takeovers = log.takeovers();
  ASSERT_EQ(takeovers.size(), 1u);
  EXPECT_EQ(takeovers[0].instrument, "turntable");
  EXPECT_EQ(takeovers[0].host, second.localAddress());
  EXPECT_EQ(takeovers[0].other, first.localAddress());
  EXPECT_EQ(takeovers[0].endpoint, "127.0.0.1:" + std::to_string(served.port));
  const std::string text = describe(takeovers[0]);
  EXPECT_NE(text.find(second.localAddress()), std::string::npos) << text;
  EXPECT_NE(text.find(first.localAddress()), std::string::npos) << text;
  EXPECT_EQ(served.server->takeovers(), 1u);
}

TEST(ServedConnections, AHalfLineLeftByAClosedHostNeverJoinsTheNextHostsCommand) {
  SteadyClock clock;
  StarSimulatorSim starSimulator;
  auto served = serveOnTcp(starSimulator, clock, {"star_simulator"});
  for (int trial = 0; trial < 20; ++trial) {
    {
      RawClient leaving(served.port);
      ASSERT_TRUE(leaving.connected());
      leaving.send("LAMP O");
    }
    RawClient next(served.port);
    ASSERT_TRUE(next.connected());
    next.send("N\n");
    EXPECT_EQ(next.readUntil("\r\n"), "ERR -100,\"Command error\"\r\n") << "trial " << trial;
    next.send("LAMP?\n");
    EXPECT_EQ(next.readUntil("\r\n"), "OFF\r\n") << "trial " << trial;
  }
}

TEST(ServedConnections, RepliesDueToAHostThatLeftAreNotSentToTheNext) {
  SteadyClock clock;
  TurntableSim turntable;
  auto served = serveOnTcp(turntable, clock, {"turntable"});
  for (int trial = 0; trial < 10; ++trial) {
    {
      RawClient leaving(served.port);
      ASSERT_TRUE(leaving.connected());
      leaving.send("AX1:POS?\n");  // and gone before the reply is due
    }
    RawClient next(served.port);
    ASSERT_TRUE(next.connected());
    next.send("*IDN?\n");
    EXPECT_EQ(next.readUntil("\r\n"), kTurntableIdn) << "trial " << trial;
  }
}

TEST(ServedConnections, AHostThatHalfClosesGetsItsRepliesThenEof) {
  SteadyClock clock;
  TurntableSim turntable;
  auto served = serveOnTcp(turntable, clock, {"turntable"});
  for (int trial = 0; trial < 5; ++trial) {
    RawClient host(served.port);
    ASSERT_TRUE(host.connected());
    host.send("*IDN?\nAX2:LIM?\n");
    host.shutdownWrite();  // as `printf '*IDN?\n' | socat - TCP:...` does
    const std::string got = host.readUntil("never", 3000ms);
    EXPECT_EQ(got, std::string(kTurntableIdn) + "-90.0000,90.0000\r\n") << "trial " << trial;
    EXPECT_TRUE(host.eof());
  }
}

TEST(ServedConnections, AfterAPtyHostLeavesTheNextTcpReplyArrives) {
  SteadyClock clock;
  TurntableSim turntable;
  auto pty = PtyEndpoint::create(PtySettings{ptyPath("turntable"), 115200});
  ASSERT_TRUE(pty) << pty.error().message;
  const std::string ptyName = (*pty)->address();
  auto listener = TcpListener::create(TcpListenerSettings{});
  ASSERT_TRUE(listener) << listener.error().message;
  const std::uint16_t port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*pty));
  endpoints.push_back(std::move(*listener));
  InstrumentServer server(turntable, std::move(endpoints), clock, {"turntable"});
  server.start();
  for (int trial = 0; trial < 3; ++trial) {
    SerialTransport serial(SerialSettings{ptyName, 115200});
    ASSERT_TRUE(serial.open());
    ASSERT_TRUE(serial.writeAll(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>("*IDN?\n"), 6), 1s));
    std::string reply;
    std::vector<std::uint8_t> buffer(64);
    while (reply.find("\r\n") == std::string::npos) {
      auto n = serial.read(buffer, 3s);
      ASSERT_TRUE(n) << n.error().message;
      reply.append(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(*n));
    }
    EXPECT_EQ(reply, kTurntableIdn);
    serial.close();
    RawClient tcp(port);
    ASSERT_TRUE(tcp.connected());
    tcp.send("*IDN?\n");
    EXPECT_EQ(tcp.readUntil("\r\n"), kTurntableIdn) << "trial " << trial;
  }
}

TEST(ServedConnections, APtyHostsHalfLineDoesNotSwitchTheLampOn) {
  SteadyClock clock;
  StarSimulatorSim starSimulator;
  auto pty = PtyEndpoint::create(PtySettings{ptyPath("star_simulator"), 9600});
  ASSERT_TRUE(pty) << pty.error().message;
  const std::string ptyName = (*pty)->address();
  auto listener = TcpListener::create(TcpListenerSettings{});
  ASSERT_TRUE(listener) << listener.error().message;
  const std::uint16_t port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*pty));
  endpoints.push_back(std::move(*listener));
  // A pty is a serial line: a close and a re-open faster than the server can see the close are one
  // byte stream (docs/simulated-instruments.md). Once the close is seen, the half line is gone.
  std::atomic<int> ptyHostsLeft{0};
  InstrumentServerOptions options{"star_simulator"};
  options.onEvent = [&](const ServerEvent& event) {
    if (event.kind == ServerEvent::Kind::HostLeft && event.endpoint == ptyName) ++ptyHostsLeft;
  };
  InstrumentServer server(starSimulator, std::move(endpoints), clock, options);
  server.start();
  auto write = [](SerialTransport& t, const std::string& text) {
    return t.writeAll(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()), 1s);
  };
  for (int trial = 0; trial < 10; ++trial) {
    const int leftBefore = ptyHostsLeft.load();
    {
      SerialTransport leaving(SerialSettings{ptyName, 9600});
      ASSERT_TRUE(leaving.open());
      ASSERT_TRUE(write(leaving, "LAMP O"));
    }
    // Bounded wait for the event, not a timing assertion.
    for (int i = 0; i < 500 && ptyHostsLeft.load() == leftBefore; ++i) std::this_thread::sleep_for(2ms);
    ASSERT_GT(ptyHostsLeft.load(), leftBefore)
        << "trial " << trial << ": the server never saw the pty host leave";
    SerialTransport next(SerialSettings{ptyName, 9600});
    ASSERT_TRUE(next.open());
    ASSERT_TRUE(write(next, "N\n"));
    next.close();
    RawClient tcp(port);
    ASSERT_TRUE(tcp.connected());
    tcp.send("LAMP?\n");
    EXPECT_EQ(tcp.readUntil("\r\n"), "OFF\r\n") << "trial " << trial;
  }
}

// Counts the serving thread's calls into the instrument it wraps.
class CountingInstrument final : public SimulatedInstrument {
 public:
  explicit CountingInstrument(SimulatedInstrument& inner) : inner_(inner) {}
  void receive(std::span<const std::uint8_t> bytes, Nanos now) override {
    ++calls;
    inner_.receive(bytes, now);
  }
  void produce(Nanos now, std::vector<std::uint8_t>& out) override {
    ++calls;
    inner_.produce(now, out);
  }
  std::optional<Nanos> nextOutputAt() const override { return inner_.nextOutputAt(); }
  void linkReset(Nanos now) override { inner_.linkReset(now); }
  std::atomic<int> calls{0};

 private:
  SimulatedInstrument& inner_;
};

TEST(ServedConnections, AStreamingInstrumentNobodyListensToIsNotCalled) {
  SteadyClock clock;
  SimBench bench(SimBenchSettings{}, clock);
  auto sensor = SimulatedSensor::create(SensorSimParams{}, SimulatedSensorOptions{}, bench, clock.now());
  ASSERT_TRUE(sensor) << sensor.error().message;
  CountingInstrument counting(**sensor);
  ASSERT_TRUE(counting.nextOutputAt().has_value());  // it always has a next frame due
  InstrumentServerOptions options;
  options.name = "sensor";
  options.repliesToSender = false;
  options.instrumentMutex = &bench.mutex();
  auto served = serveOnTcp(counting, clock, options);
  // However long nobody connects, the frames nobody would receive are not computed.
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(counting.calls.load(), 0);
  RawClient host(served.port);
  ASSERT_TRUE(host.connected());
  const std::string frame = host.readUntil("\xEB\x90");
  EXPECT_NE(frame.find("\xEB\x90"), std::string::npos);
  EXPECT_GT(counting.calls.load(), 0);
}

TEST(RunDirectories, ThoseOfDeadProcessesAreRemovedAndOursKept) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  const fs::path dead = fs::temp_directory_path() / ("starbench-" + std::to_string(child));
  fs::create_directories(dead);
  std::ofstream(dead / "turntable") << "stale";
  const fs::path ours = fs::temp_directory_path() / ("starbench-" + std::to_string(::getpid()));
  fs::create_directories(ours);
  const fs::path notOne = fs::temp_directory_path() / ("starbench-" + std::to_string(child) + "x");
  fs::create_directories(notOne);

  EXPECT_GE(removeStalePtyDirectories(), 1u);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(ours));
  EXPECT_TRUE(fs::exists(notOne));
  fs::remove_all(notOne);
  std::error_code ignored;
  fs::remove(ours, ignored);  // only when empty: another test of this process may use it
}

}  // namespace
}  // namespace sb::devices::sim
