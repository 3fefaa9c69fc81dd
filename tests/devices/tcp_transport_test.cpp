#include "devices/tcp_transport.h"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <thread>
#include <vector>

#include "devices/sim/tcp_listener.h"

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

std::string readSome(DeviceEndpoint& endpoint, std::size_t count) {
  std::string out;
  std::array<std::uint8_t, 4096> buffer{};
  for (int attempt = 0; attempt < 400 && out.size() < count; ++attempt) {
    auto n = endpoint.read(buffer, 20ms);
    if (n) out.append(reinterpret_cast<const char*>(buffer.data()), *n);
  }
  return out;
}

std::string readSome(ByteTransport& host, std::size_t count, std::size_t chunk = 64) {
  std::string out;
  std::vector<std::uint8_t> buffer(chunk);
  for (int attempt = 0; attempt < 400 && out.size() < count; ++attempt) {
    auto n = host.read(buffer, 20ms);
    if (n)
      out.append(reinterpret_cast<const char*>(buffer.data()), *n);
    else if (n.error().code != Errc::Timeout)
      break;
  }
  return out;
}

class TcpLoopback : public ::testing::Test {
 protected:
  void SetUp() override {
    auto listener = TcpListener::create({});
    ASSERT_TRUE(listener) << listener.error().message;
    device_ = std::move(*listener);
    host_ = std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", device_->port(), 500ms});
    auto opened = host_->open();
    ASSERT_TRUE(opened) << opened.error().message;
    ASSERT_TRUE(device_->waitForHost(500ms));
  }

  std::unique_ptr<TcpListener> device_;
  std::unique_ptr<TcpTransport> host_;
};

TEST_F(TcpLoopback, ListenerReportsItsEphemeralPort) {
  EXPECT_NE(device_->port(), 0);
  EXPECT_EQ(device_->address(), "127.0.0.1:" + std::to_string(device_->port()));
  EXPECT_EQ(host_->describe(), "tcp 127.0.0.1:" + std::to_string(device_->port()));
}

TEST_F(TcpLoopback, RoundTrip) {
  ASSERT_TRUE(host_->writeAll(bytes("*IDN?\n"), 50ms));
  EXPECT_EQ(readSome(*device_, 6), "*IDN?\n");
  ASSERT_TRUE(device_->writeAll(bytes("STARBENCH,TT-SIM,1,0.1\r\n"), 50ms));
  EXPECT_EQ(readSome(*host_, 24), "STARBENCH,TT-SIM,1,0.1\r\n");
}

TEST_F(TcpLoopback, ReadsSplitArbitrarilyAndLargeWritesArriveIntact) {
  std::mt19937 rng(11);
  std::string sent(200000, '\0');
  for (auto& c : sent) c = static_cast<char>(rng() & 0xff);
  std::string atDevice;
  std::thread device([&] { atDevice = readSome(*device_, sent.size()); });
  ASSERT_TRUE(host_->writeAll(bytes(sent), 2s));
  device.join();
  EXPECT_EQ(atDevice, sent);

  const std::string back = sent.substr(0, 5000);
  std::thread writer([&] {
    std::mt19937 chunks(5);
    for (std::size_t at = 0; at < back.size();) {
      const std::size_t n = std::min<std::size_t>(1 + chunks() % 301, back.size() - at);
      EXPECT_TRUE(device_->writeAll(bytes(back.substr(at, n)), 200ms));
      at += n;
    }
  });
  std::string received;
  std::uniform_int_distribution<std::size_t> size(1, 17);
  for (int attempt = 0; attempt < 10000 && received.size() < back.size(); ++attempt) {
    std::vector<std::uint8_t> buffer(size(rng));
    auto n = host_->read(buffer, 20ms);
    if (n) received.append(reinterpret_cast<const char*>(buffer.data()), *n);
  }
  writer.join();
  EXPECT_EQ(received, back);
}

TEST_F(TcpLoopback, NothingArrivingIsATimeout) {
  std::array<std::uint8_t, 4> buffer{};
  auto n = host_->read(buffer, 20ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Timeout);
  EXPECT_NE(n.error().message.find(device_->address()), std::string::npos);
}

TEST_F(TcpLoopback, ALateByteGoesToTheNextReadIntact) {
  std::array<std::uint8_t, 8> buffer{};
  for (int i = 0; i < 3; ++i) ASSERT_EQ(host_->read(buffer, 20ms).error().code, Errc::Timeout);
  ASSERT_TRUE(device_->writeAll(bytes("late\r\n"), 50ms));
  EXPECT_EQ(readSome(*host_, 6), "late\r\n");
}

TEST_F(TcpLoopback, BytesRacingTheDeadlineAreNeitherLostNorDuplicated) {
  constexpr int kCount = 40;
  std::thread writer([&] {
    std::mt19937 rng(9);
    std::uniform_int_distribution<int> pauseUs(0, 6000);
    for (int i = 0; i < kCount; ++i) {
      std::this_thread::sleep_for(std::chrono::microseconds(pauseUs(rng)));
      EXPECT_TRUE(device_->writeAll(bytes(std::string(1, static_cast<char>('a' + i % 26))), 100ms));
    }
  });
  std::string received;
  int timeouts = 0;
  std::array<std::uint8_t, 1> buffer{};
  for (int attempt = 0; attempt < 20000 && received.size() < kCount; ++attempt) {
    auto n = host_->read(buffer, 2ms);
    if (n)
      received.push_back(static_cast<char>(buffer[0]));
    else if (n.error().code == Errc::Timeout)
      ++timeouts;
    else
      FAIL() << n.error().message;
  }
  writer.join();
  std::string expected;
  for (int i = 0; i < kCount; ++i) expected.push_back(static_cast<char>('a' + i % 26));
  EXPECT_EQ(received, expected);
  EXPECT_GT(timeouts, 0);
}

TEST_F(TcpLoopback, DiscardInputDropsWhatIsPending) {
  ASSERT_TRUE(device_->writeAll(bytes("stale\r\n"), 50ms));
  std::array<std::uint8_t, 1> one{};
  ASSERT_TRUE(host_->read(one, 200ms));
  host_->discardInput();
  ASSERT_TRUE(device_->writeAll(bytes("fresh\r\n"), 50ms));
  EXPECT_EQ(readSome(*host_, 7), "fresh\r\n");
}

TEST_F(TcpLoopback, PeerCloseIsDisconnectedAfterTheLastBytes) {
  ASSERT_TRUE(device_->writeAll(bytes("bye"), 50ms));
  EXPECT_EQ(readSome(*host_, 3), "bye");
  device_->dropLink();
  std::array<std::uint8_t, 8> buffer{};
  auto n = host_->read(buffer, 100ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Disconnected) << n.error().message;
  EXPECT_EQ(host_->read(buffer, 10ms).error().code, Errc::Disconnected);
}

TEST_F(TcpLoopback, RefusedWhileDroppedThenReopenWorks) {
  const auto port = device_->port();
  device_->dropLink();
  EXPECT_FALSE(device_->linkUp());
  host_->close();
  auto refused = host_->open();
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::Disconnected);
  EXPECT_NE(refused.error().message.find("refused"), std::string::npos);

  ASSERT_TRUE(device_->restoreLink());
  EXPECT_EQ(device_->port(), port);
  auto reopened = host_->open();
  ASSERT_TRUE(reopened) << reopened.error().message;
  ASSERT_TRUE(host_->writeAll(bytes("*IDN?\n"), 50ms));
  EXPECT_EQ(readSome(*device_, 6), "*IDN?\n");
  ASSERT_TRUE(device_->writeAll(bytes("ok\r\n"), 50ms));
  EXPECT_EQ(readSome(*host_, 4), "ok\r\n");
}

TEST_F(TcpLoopback, ANewClientReplacesTheOldOne) {
  TcpTransport second(TcpSettings{"127.0.0.1", device_->port(), 500ms});
  ASSERT_TRUE(second.open());
  ASSERT_TRUE(second.writeAll(bytes("two\n"), 50ms));
  EXPECT_EQ(readSome(*device_, 4), "two\n");
  ASSERT_TRUE(device_->writeAll(bytes("to two\r\n"), 50ms));
  EXPECT_EQ(readSome(second, 8), "to two\r\n");
  std::array<std::uint8_t, 8> buffer{};
  auto old = host_->read(buffer, 100ms);
  ASSERT_FALSE(old);
  EXPECT_EQ(old.error().code, Errc::Disconnected);
}

TEST_F(TcpLoopback, HostLeavingIsNoFailureForTheDevice) {
  host_->close();
  std::array<std::uint8_t, 8> buffer{};
  auto n = device_->read(buffer, 20ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Timeout);
  EXPECT_FALSE(device_->waitForHost(10ms));
  EXPECT_EQ(device_->writeAll(bytes("x"), 10ms).error().code, Errc::Disconnected);
  ASSERT_TRUE(host_->open());
  EXPECT_TRUE(device_->waitForHost(200ms));
  ASSERT_TRUE(device_->writeAll(bytes("back"), 50ms));
  EXPECT_EQ(readSome(*host_, 4), "back");
}

TEST_F(TcpLoopback, AWriteNobodyReadsTimesOut) {
  const std::string flood(64u << 20, 'z');
  auto written = host_->writeAll(bytes(flood), 50ms);
  ASSERT_FALSE(written);
  EXPECT_EQ(written.error().code, Errc::Timeout);
  EXPECT_NE(written.error().message.find("of 67108864 bytes"), std::string::npos);
}

TEST(TcpTransport, BadSettingsAreRefused) {
  EXPECT_EQ(TcpTransport(TcpSettings{"", 5025, 100ms}).open().error().code, Errc::InvalidArgument);
  EXPECT_EQ(TcpTransport(TcpSettings{"127.0.0.1", 0, 100ms}).open().error().code, Errc::InvalidArgument);
  EXPECT_EQ(TcpTransport(TcpSettings{"127.0.0.1", 5025, 0ms}).open().error().code, Errc::InvalidArgument);
}

TEST(TcpTransport, UseWhileClosedIsDisconnected) {
  TcpTransport host(TcpSettings{"127.0.0.1", 5025, 100ms});
  std::array<std::uint8_t, 4> buffer{};
  EXPECT_FALSE(host.isOpen());
  EXPECT_EQ(host.read(buffer, 10ms).error().code, Errc::Disconnected);
  EXPECT_EQ(host.writeAll(bytes("x"), 10ms).error().code, Errc::Disconnected);
}

TEST(TcpListener, BadAddressIsRefused) {
  auto listener = TcpListener::create(TcpListenerSettings{"localhost-ish", 0});
  ASSERT_FALSE(listener);
  EXPECT_EQ(listener.error().code, Errc::InvalidArgument);
}

TEST(TcpListener, APortInUseIsAnErrorNamingIt) {
  auto first = TcpListener::create({});
  ASSERT_TRUE(first);
  auto second = TcpListener::create(TcpListenerSettings{"127.0.0.1", (*first)->port()});
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, Errc::Io);
  EXPECT_NE(second.error().message.find(std::to_string((*first)->port())), std::string::npos);
}

}  // namespace
}  // namespace sb::devices
