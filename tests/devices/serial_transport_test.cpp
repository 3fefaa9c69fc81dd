#include "devices/serial_transport.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "devices/sim/pty_endpoint.h"

namespace sb::devices {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

class SerialOverPty : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    auto endpoint =
        PtyEndpoint::create(PtySettings{defaultPtyLinkPath(std::string("serial-") + info->name()), 115200});
    ASSERT_TRUE(endpoint) << endpoint.error().message;
    device_ = std::move(*endpoint);
    host_ = std::make_unique<SerialTransport>(SerialSettings{device_->address(), 115200});
    auto opened = host_->open();
    ASSERT_TRUE(opened) << opened.error().message;
  }

  // Everything the host receives until `count` bytes or 200 reads.
  std::string hostReads(std::size_t count, std::size_t chunk = 64) {
    std::string out;
    std::vector<std::uint8_t> buffer(chunk);
    for (int attempt = 0; attempt < 200 && out.size() < count; ++attempt) {
      auto n = host_->read(buffer, 20ms);
      if (n)
        out.append(reinterpret_cast<const char*>(buffer.data()), *n);
      else if (n.error().code != Errc::Timeout)
        break;
    }
    return out;
  }

  std::string deviceReads(std::size_t count) {
    std::string out;
    std::array<std::uint8_t, 256> buffer{};
    for (int attempt = 0; attempt < 200 && out.size() < count; ++attempt) {
      auto n = device_->read(buffer, 20ms);
      if (n) out.append(reinterpret_cast<const char*>(buffer.data()), *n);
    }
    return out;
  }

  std::unique_ptr<PtyEndpoint> device_;
  std::unique_ptr<SerialTransport> host_;
};

TEST_F(SerialOverPty, RoundTrip) {
  EXPECT_TRUE(host_->isOpen());
  ASSERT_TRUE(host_->writeAll(bytes("AX1:POS?\n"), 50ms));
  EXPECT_EQ(deviceReads(9), "AX1:POS?\n");
  ASSERT_TRUE(device_->writeAll(bytes("12.345000\r\n"), 50ms));
  EXPECT_EQ(hostReads(11), "12.345000\r\n");
}

TEST_F(SerialOverPty, ReadsSplitArbitrarilyDeliverTheStreamIntact) {
  std::mt19937 rng(42);
  std::string sent(3000, '\0');
  for (auto& c : sent) c = static_cast<char>(rng() & 0xff);
  std::thread writer([&] {
    std::mt19937 chunks(7);
    for (std::size_t at = 0; at < sent.size();) {
      const std::size_t n = std::min<std::size_t>(1 + chunks() % 97, sent.size() - at);
      EXPECT_TRUE(device_->writeAll(bytes(sent.substr(at, n)), 200ms));
      at += n;
    }
  });
  std::string received;
  std::uniform_int_distribution<std::size_t> size(1, 13);
  for (int attempt = 0; attempt < 5000 && received.size() < sent.size(); ++attempt) {
    std::vector<std::uint8_t> buffer(size(rng));
    auto n = host_->read(buffer, 20ms);
    if (n) {
      ASSERT_GE(*n, 1u);
      ASSERT_LE(*n, buffer.size());
      received.append(reinterpret_cast<const char*>(buffer.data()), *n);
    }
  }
  writer.join();
  EXPECT_EQ(received, sent);
}

TEST_F(SerialOverPty, NothingArrivingIsATimeoutNamingThePort) {
  std::array<std::uint8_t, 4> buffer{};
  auto n = host_->read(buffer, 20ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Timeout);
  EXPECT_NE(n.error().message.find(device_->address()), std::string::npos);
  auto immediate = host_->read(buffer, 0ms);
  ASSERT_FALSE(immediate);
  EXPECT_EQ(immediate.error().code, Errc::Timeout);
}

TEST_F(SerialOverPty, ALateByteGoesToTheNextReadIntact) {
  std::array<std::uint8_t, 8> buffer{};
  for (int i = 0; i < 3; ++i) {
    auto n = host_->read(buffer, 20ms);
    ASSERT_FALSE(n);
    ASSERT_EQ(n.error().code, Errc::Timeout);
  }
  ASSERT_TRUE(device_->writeAll(bytes("late"), 50ms));
  EXPECT_EQ(hostReads(4), "late");
}

// Bytes arriving around the read deadline, again and again: none may be lost, duplicated or
// delivered out of order, whichever of "data" and "deadline" wins each race.
TEST_F(SerialOverPty, BytesRacingTheDeadlineAreNeitherLostNorDuplicated) {
  constexpr int kCount = 40;
  std::thread writer([&] {
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> pauseUs(0, 6000);
    for (int i = 0; i < kCount; ++i) {
      std::this_thread::sleep_for(std::chrono::microseconds(pauseUs(rng)));
      const std::string one(1, static_cast<char>('A' + i % 26));
      EXPECT_TRUE(device_->writeAll(bytes(one), 100ms));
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
  for (int i = 0; i < kCount; ++i) expected.push_back(static_cast<char>('A' + i % 26));
  EXPECT_EQ(received, expected);
  EXPECT_GT(timeouts, 0);  // the race was actually run
}

TEST_F(SerialOverPty, DiscardInputDropsWhatIsPending) {
  ASSERT_TRUE(device_->writeAll(bytes("stale reply\r\n"), 50ms));
  std::array<std::uint8_t, 1> one{};
  ASSERT_TRUE(host_->read(one, 100ms));  // the stale bytes have arrived
  host_->discardInput();
  ASSERT_TRUE(device_->writeAll(bytes("fresh\r\n"), 50ms));
  EXPECT_EQ(hostReads(7), "fresh\r\n");
}

TEST_F(SerialOverPty, LinkDropIsDisconnectedAndReopenUsesTheSamePath) {
  const std::string address = device_->address();
  device_->dropLink();
  std::array<std::uint8_t, 8> buffer{};
  auto n = host_->read(buffer, 50ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Disconnected) << n.error().message;
  // Stays disconnected, and writing says so as well.
  EXPECT_EQ(host_->read(buffer, 10ms).error().code, Errc::Disconnected);
  host_->close();
  EXPECT_FALSE(host_->isOpen());
  auto whileDown = host_->open();
  ASSERT_FALSE(whileDown);
  EXPECT_EQ(whileDown.error().code, Errc::NotFound) << whileDown.error().message;

  ASSERT_TRUE(device_->restoreLink());
  EXPECT_EQ(device_->address(), address);
  auto reopened = host_->open();
  ASSERT_TRUE(reopened) << reopened.error().message;
  ASSERT_TRUE(host_->writeAll(bytes("*IDN?\n"), 50ms));
  EXPECT_EQ(deviceReads(6), "*IDN?\n");
  ASSERT_TRUE(device_->writeAll(bytes("SIM\r\n"), 50ms));
  EXPECT_EQ(hostReads(5), "SIM\r\n");
}

TEST_F(SerialOverPty, CloseAndOpenAgainWorks) {
  for (int i = 0; i < 3; ++i) {
    host_->close();
    host_->close();  // idempotent
    auto opened = host_->open();
    ASSERT_TRUE(opened) << opened.error().message;
    ASSERT_TRUE(device_->writeAll(bytes("x"), 50ms));
    EXPECT_EQ(hostReads(1), "x");
  }
}

TEST_F(SerialOverPty, UseWhileClosedIsDisconnected) {
  host_->close();
  std::array<std::uint8_t, 4> buffer{};
  EXPECT_EQ(host_->read(buffer, 10ms).error().code, Errc::Disconnected);
  EXPECT_EQ(host_->writeAll(bytes("x"), 10ms).error().code, Errc::Disconnected);
  host_->discardInput();  // harmless
}

TEST_F(SerialOverPty, EmptyBufferIsRefused) {
  std::span<std::uint8_t> none;
  EXPECT_EQ(host_->read(none, 10ms).error().code, Errc::InvalidArgument);
  EXPECT_TRUE(host_->writeAll({}, 10ms));
}

TEST(SerialTransport, DescribeNamesDeviceAndBaud) {
  EXPECT_EQ(SerialTransport(SerialSettings{"/dev/ttyUSB0", 115200}).describe(),
            "serial /dev/ttyUSB0 @115200");
}

TEST(SerialTransport, MissingDeviceIsNotFoundNamingTheFile) {
  SerialTransport port(SerialSettings{"/dev/ttyDOESNOTEXIST9", 9600});
  auto opened = port.open();
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, Errc::NotFound);
  EXPECT_NE(opened.error().message.find("/dev/ttyDOESNOTEXIST9"), std::string::npos);
  EXPECT_FALSE(port.isOpen());
}

TEST(SerialTransport, ARegularFileIsNotATty) {
  const fs::path file = fs::temp_directory_path() / ("starbench-not-a-tty-" + std::to_string(::getpid()));
  std::ofstream(file) << "x";
  SerialTransport port(SerialSettings{file.string(), 9600});
  auto opened = port.open();
  fs::remove(file);
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, Errc::Config);
  EXPECT_NE(opened.error().message.find("not a tty"), std::string::npos);
}

TEST(SerialTransport, CharacterDeviceThatIsNoTtyIsRefused) {
  SerialTransport port(SerialSettings{"/dev/null", 9600});
  auto opened = port.open();
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, Errc::Config);
  EXPECT_NE(opened.error().message.find("/dev/null"), std::string::npos);
}

TEST(SerialTransport, BadSettingsAreRefused) {
  EXPECT_EQ(SerialTransport(SerialSettings{"", 9600}).open().error().code, Errc::InvalidArgument);
  EXPECT_EQ(SerialTransport(SerialSettings{"/dev/ttyS0", 0}).open().error().code, Errc::InvalidArgument);
}

TEST(SerialTransport, UnsupportedBaudIsRefusedOnARealTty) {
  auto device = PtyEndpoint::create(PtySettings{defaultPtyLinkPath("serial-baud"), 115200});
  ASSERT_TRUE(device) << device.error().message;
  SerialTransport port(SerialSettings{(*device)->address(), 12345});
  auto opened = port.open();
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, Errc::InvalidArgument);
  EXPECT_NE(opened.error().message.find("12345"), std::string::npos);
}

}  // namespace
}  // namespace sb::devices
