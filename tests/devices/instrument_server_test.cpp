// Simulated instruments served on a REAL pseudo-terminal and a REAL TCP port, driven by the
// host-side SerialTransport / TcpTransport: identify, move, query, reconnect.

#include "devices/sim/instrument_server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "devices/serial_transport.h"
#include "devices/sim/pty_endpoint.h"
#include "devices/sim/sim_bench.h"
#include "devices/sim/tcp_listener.h"
#include "devices/sim/turntable_sim.h"
#include "devices/tcp_transport.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// One exchange as a driver does it; generous timeout (a loaded CI machine), no timing asserts.
std::string ask(ByteTransport& link, const std::string& line) {
  if (auto w = link.writeAll(bytes(line + "\n"), 1s); !w) return "<write: " + w.error().message + ">";
  std::string reply;
  std::vector<std::uint8_t> buffer(64);
  while (reply.size() < 2 || reply.substr(reply.size() - 2) != "\r\n") {
    auto n = link.read(buffer, 2s);
    if (!n) return reply + "<" + std::string(toString(n.error().code)) + ">";
    reply.append(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(*n));
  }
  return reply;
}

// Enables axis 1, moves it and polls until in position (bounded by a count, not by a clock).
void moveAndCheck(ByteTransport& link, const std::string& target, const std::string& expectedPos) {
  ASSERT_EQ(ask(link, "AX1:ENAB ON"), "OK\r\n");
  ASSERT_EQ(ask(link, "AX1:RATE 50"), "OK\r\n");
  ASSERT_EQ(ask(link, "AX1:ACC 200"), "OK\r\n");
  ASSERT_EQ(ask(link, "AX1:POS " + target), "OK\r\n");
  bool inPosition = false;
  for (int i = 0; i < 500 && !inPosition; ++i) {
    const std::string status = ask(link, "AX1:STAT?");
    ASSERT_EQ(status.substr(status.size() - 2), "\r\n") << status;
    inPosition = (std::stoi(status) & 4) != 0;
    if (!inPosition) std::this_thread::sleep_for(10ms);
  }
  ASSERT_TRUE(inPosition);
  EXPECT_EQ(ask(link, "AX1:POS?"), expectedPos + "\r\n");
  EXPECT_EQ(ask(link, "AX1:TARG?"), expectedPos + "\r\n");
}

std::filesystem::path uniquePtyPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("starbench-simtest-" + std::to_string(::getpid())) / name;
}

TEST(InstrumentServer, ServesTheTurntableOnARealPty) {
  SteadyClock clock;
  TurntableSim turntable;
  auto pty = PtyEndpoint::create(PtySettings{uniquePtyPath("turntable"), 115200});
  ASSERT_TRUE(pty) << pty.error().message;
  const std::string path = (*pty)->address();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*pty));
  InstrumentServer server(turntable, std::move(endpoints), clock, {"turntable"});
  server.start();
  EXPECT_TRUE(server.running());

  SerialTransport host(SerialSettings{path, 115200});
  ASSERT_TRUE(host.open());
  EXPECT_EQ(ask(host, "*IDN?"), "StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n");
  moveAndCheck(host, "1.5", "1.500000");
  // The host goes away and comes back under the same name.
  host.close();
  ASSERT_TRUE(host.open());
  EXPECT_EQ(ask(host, "AX1:POS?"), "1.500000\r\n");
  server.stop();
  EXPECT_FALSE(server.running());
}

TEST(InstrumentServer, ServesTheTurntableOnARealTcpPortAndSurvivesReconnects) {
  SteadyClock clock;
  TurntableSim turntable;
  auto listener = TcpListener::create(TcpListenerSettings{});
  ASSERT_TRUE(listener) << listener.error().message;
  const std::uint16_t port = (*listener)->port();
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  endpoints.push_back(std::move(*listener));
  InstrumentServer server(turntable, std::move(endpoints), clock, {"turntable"});
  server.start();

  TcpTransport host(TcpSettings{"127.0.0.1", port, 2000ms});
  ASSERT_TRUE(host.open());
  EXPECT_EQ(ask(host, "*IDN?"), "StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n");
  moveAndCheck(host, "-2.25", "-2.250000");
  EXPECT_EQ(ask(host, "AX9:POS?"), "ERR -100,\"Command error\"\r\n");
  host.close();
  ASSERT_TRUE(host.open());
  EXPECT_EQ(ask(host, "SYST:ERR?"), "-100,\"Command error\"\r\n");
  // A pulled cable: the host sees the link die, reconnects once it is back.
  server.linkControl().dropLink();
  std::vector<std::uint8_t> buffer(16);
  bool sawDisconnect = false;
  for (int i = 0; i < 100 && !sawDisconnect; ++i) {
    (void)host.writeAll(bytes("*IDN?\n"), 100ms);
    auto r = host.read(buffer, 50ms);
    sawDisconnect = !r && r.error().code == Errc::Disconnected;
  }
  EXPECT_TRUE(sawDisconnect);
  server.linkControl().restoreLink();
  host.close();
  ASSERT_TRUE(host.open());
  EXPECT_EQ(ask(host, "*IDN?"), "StarBench,TT-2AX-SIM,SIM0001,1.0.0\r\n");
  // A host replacing another on TCP is not seen as a departure, so this counts at least the first.
  EXPECT_GE(server.hostConnects(), 1u);
}

TEST(BenchServer, ServesEveryInstrumentOnTcpAndPtyAndReportsWhere) {
  SteadyClock clock;
  SimBench bench(SimBenchSettings{}, clock);
  BenchServeOptions options;
  options.ptyDirectory = uniquePtyPath("bench");
  auto served = BenchServer::start(bench, options);
  ASSERT_TRUE(served) << served.error().message;
  const auto& where = (*served)->listening();
  ASSERT_EQ(where.size(), 2u);
  EXPECT_EQ(where[0].instrument, "turntable");
  EXPECT_EQ(where[1].instrument, "star_simulator");
  EXPECT_EQ(where[1].pty, (options.ptyDirectory / "star_simulator").string());
  EXPECT_EQ(where[0].tcp.rfind("127.0.0.1:", 0), 0u);
  const std::string json = toJson(where);
  EXPECT_EQ(json.rfind("[{\"instrument\": \"turntable\", \"tcp\": \"127.0.0.1:", 0), 0u) << json;
  EXPECT_NE(json.find("\"pty\": \"" + where[1].pty + "\"}]"), std::string::npos) << json;

  SerialTransport starSim(SerialSettings{where[1].pty, 9600});
  ASSERT_TRUE(starSim.open());
  EXPECT_EQ(ask(starSim, "*IDN?"), "StarBench,SS-1-SIM,SIM0002,1.0.0\r\n");
  EXPECT_EQ(ask(starSim, "MAG 6.125"), "OK\r\n");
  EXPECT_EQ(ask(starSim, "MAG?"), "6.13\r\n");
  const auto colon = where[0].tcp.find(':');
  TcpTransport turntable(TcpSettings{
      "127.0.0.1", static_cast<std::uint16_t>(std::stoi(where[0].tcp.substr(colon + 1))), 2000ms});
  ASSERT_TRUE(turntable.open());
  EXPECT_EQ(ask(turntable, "AX2:LIM?"), "-90.0000,90.0000\r\n");
  {
    std::lock_guard lock(bench.mutex());
    EXPECT_EQ(bench.starSimulator().commandedMagnitude(), 6.13);
  }
  (*served)->stop();
}

TEST(ServedInstrumentJson, WritesNullForAMissingAddressAndEscapesText) {
  EXPECT_EQ(toJson({{"sensor", "127.0.0.1:6100", ""}}),
            "[{\"instrument\": \"sensor\", \"tcp\": \"127.0.0.1:6100\", \"pty\": null}]");
  EXPECT_EQ(toJson({{"a\"b", "", "/tmp/x\\y"}}),
            "[{\"instrument\": \"a\\\"b\", \"tcp\": null, \"pty\": \"/tmp/x\\\\y\"}]");
  EXPECT_EQ(toJson({}), "[]");
}

}  // namespace
}  // namespace sb::devices::sim
