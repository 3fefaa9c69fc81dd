#include "devices/sim/pty_endpoint.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cctype>
#include <filesystem>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "devices/serial_transport.h"
#include "devices/sim/tcp_listener.h"
#include "devices/tcp_transport.h"

namespace sb::devices {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// A unique link path per test, under this process's own directory.
fs::path linkFor(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return defaultPtyLinkPath(std::string(info->name()) + "-" + name);
}

std::unique_ptr<PtyEndpoint> makePty(const std::string& name, unsigned baud = 115200) {
  auto endpoint = PtyEndpoint::create(PtySettings{linkFor(name), baud});
  if (!endpoint) ADD_FAILURE() << endpoint.error().message;
  return endpoint ? std::move(*endpoint) : nullptr;
}

// The host's end opened by hand, as a program other than SerialTransport would.
int openHost(const std::string& path) {
  return ::open(path.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
}

std::string readFromEndpoint(DeviceEndpoint& endpoint, std::size_t count) {
  std::string out;
  std::array<std::uint8_t, 64> buffer{};
  for (int attempt = 0; attempt < 200 && out.size() < count; ++attempt) {
    auto n = endpoint.read(buffer, 20ms);
    if (n) out.append(reinterpret_cast<const char*>(buffer.data()), *n);
  }
  return out;
}

std::string readFromFd(int fd, std::size_t count) {
  std::string out;
  for (int attempt = 0; attempt < 200 && out.size() < count; ++attempt) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) <= 0) continue;
    char buffer[64];
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    out.append(buffer, static_cast<std::size_t>(n));
  }
  return out;
}

TEST(PtyEndpoint, CreatesAStableSymlinkToTheSlave) {
  auto endpoint = makePty("link");
  ASSERT_TRUE(endpoint);
  const fs::path link = endpoint->address();
  ASSERT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(fs::read_symlink(link).string(), endpoint->slavePath());
  EXPECT_EQ(endpoint->slavePath().rfind("/dev/pts/", 0), 0u);
  EXPECT_NE(link.parent_path().filename().string().find(std::to_string(::getpid())), std::string::npos);
  EXPECT_TRUE(endpoint->linkUp());
}

TEST(PtyEndpoint, SlaveIsRawWithTheRequestedBaud) {
  auto endpoint = makePty("raw", 9600);
  ASSERT_TRUE(endpoint);
  const int host = openHost(endpoint->address());
  ASSERT_GE(host, 0);
  termios tio{};
  ASSERT_EQ(::tcgetattr(host, &tio), 0);
  EXPECT_EQ(::cfgetospeed(&tio), static_cast<speed_t>(B9600));
  EXPECT_EQ(tio.c_lflag & (ECHO | ICANON | ISIG), 0u);
  EXPECT_EQ(tio.c_oflag & OPOST, 0u);
  EXPECT_EQ(tio.c_iflag & (ICRNL | IXON), 0u);
  ::close(host);
}

// The default place (/tmp/starbench-<pid>) has a predictable name: one planted there beforehand
// (a symbolic link to somewhere else) is refused, and nothing is created where it points.
TEST(PtyEndpoint, RefusesADefaultDirectoryPlantedAsASymbolicLink) {
  const fs::path directory = defaultPtyLinkPath("x").parent_path();
  std::error_code ec;
  fs::remove_all(directory, ec);  // this test process's own default directory, if any
  const fs::path elsewhere = fs::temp_directory_path() / ("starbench-planted-" + std::to_string(::getpid()));
  fs::remove_all(elsewhere, ec);
  ASSERT_TRUE(fs::create_directory(elsewhere));
  fs::create_directory_symlink(elsewhere, directory, ec);
  ASSERT_FALSE(ec) << ec.message();
  auto pty = PtyEndpoint::create(PtySettings{defaultPtyLinkPath("turntable"), 9600});
  EXPECT_FALSE(pty);
  if (!pty) {
    EXPECT_EQ(pty.error().code, Errc::Permission);
    EXPECT_NE(pty.error().message.find("refused"), std::string::npos) << pty.error().message;
  }
  EXPECT_TRUE(fs::is_empty(elsewhere));
  fs::remove(directory, ec);
  fs::remove_all(elsewhere, ec);
}

TEST(PtyEndpoint, RefusesBadSettings) {
  auto noPath = PtyEndpoint::create(PtySettings{"", 9600});
  ASSERT_FALSE(noPath);
  EXPECT_EQ(noPath.error().code, Errc::InvalidArgument);
  auto badBaud = PtyEndpoint::create(PtySettings{linkFor("x"), 12345});
  ASSERT_FALSE(badBaud);
  EXPECT_EQ(badBaud.error().code, Errc::InvalidArgument);
  EXPECT_NE(badBaud.error().message.find("12345"), std::string::npos);
}

TEST(PtyEndpoint, WithoutAHostReadTimesOutAndWriteSaysDisconnected) {
  auto endpoint = makePty("nohost");
  ASSERT_TRUE(endpoint);
  std::array<std::uint8_t, 8> buffer{};
  auto n = endpoint->read(buffer, 20ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Timeout);
  auto written = endpoint->writeAll(bytes("hello"), 20ms);
  ASSERT_FALSE(written);
  EXPECT_EQ(written.error().code, Errc::Disconnected);
  EXPECT_FALSE(endpoint->waitForHost(10ms));
}

TEST(PtyEndpoint, BytesFlowBothWaysAndTheHostMayLeaveAndReturn) {
  auto endpoint = makePty("both");
  ASSERT_TRUE(endpoint);
  for (int visit = 0; visit < 3; ++visit) {
    const int host = openHost(endpoint->address());
    ASSERT_GE(host, 0);
    EXPECT_TRUE(endpoint->waitForHost(100ms));
    const std::string command = "AX1:POS?\n" + std::to_string(visit);
    ASSERT_EQ(::write(host, command.data(), command.size()), static_cast<ssize_t>(command.size()));
    EXPECT_EQ(readFromEndpoint(*endpoint, command.size()), command);
    ASSERT_TRUE(endpoint->writeAll(bytes("12.5\r\n"), 50ms));
    EXPECT_EQ(readFromFd(host, 6), "12.5\r\n");
    ::close(host);
    // The host's close is EIO on the master: served as "no data", never as a failure.
    std::array<std::uint8_t, 8> buffer{};
    auto n = endpoint->read(buffer, 20ms);
    ASSERT_FALSE(n);
    EXPECT_EQ(n.error().code, Errc::Timeout);
    EXPECT_FALSE(endpoint->waitForHost(0ms));
  }
}

TEST(PtyEndpoint, LinkDropAndReturnKeepsTheSymlinkPath) {
  auto endpoint = makePty("drop");
  ASSERT_TRUE(endpoint);
  const std::string address = endpoint->address();
  const int host = openHost(address);
  ASSERT_GE(host, 0);
  endpoint->dropLink();
  EXPECT_FALSE(endpoint->linkUp());
  EXPECT_EQ(endpoint->slavePath(), "");
  // The host sees its end hung up: a read returns end of file or EIO, never data.
  char c = 0;
  EXPECT_LE(::read(host, &c, 1), 0);
  ::close(host);
  auto written = endpoint->writeAll(bytes("x"), 10ms);
  ASSERT_FALSE(written);
  EXPECT_EQ(written.error().code, Errc::Disconnected);

  ASSERT_TRUE(endpoint->restoreLink());
  EXPECT_TRUE(endpoint->linkUp());
  EXPECT_EQ(endpoint->address(), address);
  EXPECT_EQ(fs::read_symlink(address).string(), endpoint->slavePath());
  const int again = openHost(address);
  ASSERT_GE(again, 0);
  ASSERT_EQ(::write(again, "ok", 2), 2);
  EXPECT_EQ(readFromEndpoint(*endpoint, 2), "ok");
  ::close(again);
}

TEST(PtyEndpoint, DestructionRemovesTheSymlink) {
  fs::path link;
  {
    auto endpoint = makePty("gone");
    ASSERT_TRUE(endpoint);
    link = endpoint->address();
    ASSERT_TRUE(fs::is_symlink(link));
  }
  EXPECT_FALSE(fs::is_symlink(link));
}

// The same tiny instrument serves either endpoint without knowing which: it echoes each chunk
// back upper-cased, until asked to stop.
void serveEcho(DeviceEndpoint& endpoint, const std::stop_token& stop) {
  std::array<std::uint8_t, 32> buffer{};
  while (!stop.stop_requested()) {
    auto n = endpoint.read(buffer, 10ms);
    if (!n) continue;
    for (std::size_t i = 0; i < *n; ++i) buffer[i] = static_cast<std::uint8_t>(std::toupper(buffer[i]));
    (void)endpoint.writeAll(std::span<const std::uint8_t>(buffer.data(), *n), 50ms);
  }
}

std::string roundTrip(ByteTransport& host, const std::string& text) {
  if (!host.writeAll(bytes(text), 100ms)) return "<write failed>";
  std::string reply;
  std::array<std::uint8_t, 16> buffer{};
  for (int attempt = 0; attempt < 50 && reply.size() < text.size(); ++attempt) {
    auto n = host.read(buffer, 20ms);
    if (n) reply.append(reinterpret_cast<const char*>(buffer.data()), *n);
  }
  return reply;
}

TEST(DeviceEndpoint, OneInstrumentServesPtyAndTcpAlike) {
  auto pty = makePty("echo");
  ASSERT_TRUE(pty);
  auto tcp = TcpListener::create({});
  ASSERT_TRUE(tcp) << tcp.error().message;
  std::vector<DeviceEndpoint*> endpoints{pty.get(), tcp->get()};
  std::vector<std::unique_ptr<ByteTransport>> hosts;
  hosts.push_back(std::make_unique<SerialTransport>(SerialSettings{pty->address(), 115200}));
  hosts.push_back(std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", (*tcp)->port(), 500ms}));
  for (std::size_t i = 0; i < endpoints.size(); ++i) {
    // jthread: stopped and joined on every way out of the scope, a failed ASSERT included.
    std::jthread instrument([&, i](const std::stop_token& stop) { serveEcho(*endpoints[i], stop); });
    ASSERT_TRUE(hosts[i]->open()) << hosts[i]->describe();
    EXPECT_EQ(roundTrip(*hosts[i], "star*idn?\n"), "STAR*IDN?\n") << hosts[i]->describe();
    hosts[i]->close();
  }
}

}  // namespace
}  // namespace sb::devices
