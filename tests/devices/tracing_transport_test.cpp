// The wire trace: every byte both ways through a real transport (TCP on 127.0.0.1), text escaped
// for ASCII links, hex for binary ones, time since the first open on the given clock.

#include "devices/tracing_transport.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "devices/tcp_transport.h"
#include "support/line_peer.h"

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

TEST(TraceFormat, TextEscapesWhatIsNotPrintableAndHexShowsEveryByte) {
  const std::string raw = std::string("OK \"a\"\\\r\n\t") + '\x01' + '\xff';
  EXPECT_EQ(traceText(bytes(raw)), R"("OK \"a\"\\\r\n\t\x01\xff")");
  EXPECT_EQ(traceHex(bytes(std::string("\x55\xaa\x01\x00", 4))), "55 aa 01 00");
  EXPECT_EQ(traceHex(bytes("")), "");
}

struct Traced {
  testing::LinePeer peer{[](const std::string& line) {
    return line == "*IDN?" ? std::string("STARBENCH,TT-SIM,1,0.1\r\n") : std::string();
  }};
  SimulatedClock clock{Nanos{5s}};  // time zero of the trace is the open, not the clock's epoch
  std::vector<std::string> lines;
  TracingTransport transport{std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", peer.port(), 500ms}),
                             clock, "turntable", TraceFormat::Text,
                             [this](const std::string& line) { lines.push_back(line); }};

  std::string readLine() {
    std::string got;
    std::array<std::uint8_t, 64> buffer{};
    for (int i = 0; i < 100 && got.find('\n') == std::string::npos; ++i) {
      auto n = transport.read(buffer, 20ms);
      if (n) got.append(reinterpret_cast<const char*>(buffer.data()), *n);
    }
    return got;
  }
};

TEST(TracingTransport, LogsTheExchangeBothWaysWithTimeSinceOpen) {
  Traced t;
  ASSERT_TRUE(t.transport.open());
  t.clock.sleepFor(1500us);
  ASSERT_TRUE(t.transport.writeAll(bytes("*IDN?\n"), 100ms));
  t.clock.sleepFor(2ms);
  EXPECT_EQ(t.readLine(), "STARBENCH,TT-SIM,1,0.1\r\n");
  t.transport.close();
  t.transport.close();  // idempotent, traced once

  const std::string tcp = "tcp 127.0.0.1:" + std::to_string(t.peer.port());
  ASSERT_GE(t.lines.size(), 4u);
  EXPECT_EQ(t.lines.front(), "turntable +0.000000 s open " + tcp);
  EXPECT_EQ(t.lines[1], R"(turntable +0.001500 s > "*IDN?\n")");
  // The reply may come in more than one read: every one is a line, together the whole reply.
  std::string reply;
  for (std::size_t i = 2; i + 1 < t.lines.size(); ++i) {
    const std::string prefix = "turntable +0.003500 s < \"";
    ASSERT_EQ(t.lines[i].rfind(prefix, 0), 0u) << t.lines[i];
    reply += t.lines[i].substr(prefix.size(), t.lines[i].size() - prefix.size() - 1);
  }
  EXPECT_EQ(reply, R"(STARBENCH,TT-SIM,1,0.1\r\n)");
  EXPECT_EQ(t.lines.back(), "turntable +0.003500 s close");
  EXPECT_EQ(t.transport.describe(), tcp);  // the wrapped transport's name, unchanged
}

TEST(TracingTransport, BinaryLinksAreTracedInHexAndAFailedOpenSaysWhy) {
  SimulatedClock clock;
  std::vector<std::string> lines;
  // Nothing listens on the peer's port once it is gone.
  std::uint16_t port = 0;
  {
    port = testing::LinePeer([](const std::string&) { return std::string(); }).port();
  }
  TracingTransport transport(std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", port, 200ms}), clock,
                             "sensor", TraceFormat::Hex,
                             [&](const std::string& line) { lines.push_back(line); });
  EXPECT_FALSE(transport.open());
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("sensor +0.000000 s open failed: ", 0), 0u) << lines[0];

  testing::LinePeer peer([](const std::string&) { return std::string(); });
  TracingTransport link(std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", peer.port(), 500ms}), clock,
                        "sensor", TraceFormat::Hex, [&](const std::string& line) { lines.push_back(line); });
  ASSERT_TRUE(link.open());
  ASSERT_TRUE(link.writeAll(bytes(std::string("\x55\xaa\x01\n", 4)), 100ms));
  EXPECT_EQ(lines.back(), "sensor +0.000000 s > 55 aa 01 0a");
}

}  // namespace
}  // namespace sb::devices
