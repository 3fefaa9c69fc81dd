#include "devices/parport_transport.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/parport.h>
#include <linux/ppdev.h>
#include <sys/ioctl.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <variant>
#include <vector>

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

// Scripted ppdev: open/ioctl results are set up front; reads replay a script of byte chunks and
// errno values (shared with the transport's reader thread, hence the mutex). An exhausted
// script reads as EAGAIN, as an idle port does.
class FakePpdev final : public PpdevSystem {
 public:
  struct State {
    std::mutex mutex;
    int openResult = 7;
    int openFlags = 0;
    std::string openedPath;
    std::vector<unsigned long> ioctls;
    int mode = -1;
    std::map<unsigned long, int> ioctlResults;
    std::deque<std::variant<std::string, int>> reads;  // bytes, or an errno to return
    int closes = 0;
    long readCalls = 0;

    void push(std::string chunk) {
      std::lock_guard lock(mutex);
      reads.emplace_back(std::move(chunk));
    }
    void pushError(int code) {
      std::lock_guard lock(mutex);
      reads.emplace_back(code);
    }
    bool drained() {
      std::lock_guard lock(mutex);
      return reads.empty();
    }
  };

  explicit FakePpdev(std::shared_ptr<State> state) : state_(std::move(state)) {}

  int open(const std::string& path, int flags) override {
    std::lock_guard lock(state_->mutex);
    state_->openedPath = path;
    state_->openFlags = flags;
    return state_->openResult;
  }
  int ioctl(int, unsigned long request, void* arg) override {
    std::lock_guard lock(state_->mutex);
    state_->ioctls.push_back(request);
    if (request == PPSETMODE && arg != nullptr) state_->mode = *static_cast<int*>(arg);
    const auto it = state_->ioctlResults.find(request);
    return it == state_->ioctlResults.end() ? 0 : it->second;
  }
  long read(int, void* buffer, std::size_t size) override {
    std::lock_guard lock(state_->mutex);
    ++state_->readCalls;
    if (state_->reads.empty()) return -EAGAIN;
    auto& step = state_->reads.front();
    if (auto* code = std::get_if<int>(&step)) {
      const int result = -*code;
      state_->reads.pop_front();
      return result;
    }
    auto& chunk = std::get<std::string>(step);
    const std::size_t n = std::min(size, chunk.size());  // a short read is normal
    std::memcpy(buffer, chunk.data(), n);
    chunk.erase(0, n);
    if (chunk.empty()) state_->reads.pop_front();
    return static_cast<long>(n);
  }
  void close(int) override {
    std::lock_guard lock(state_->mutex);
    ++state_->closes;
  }

 private:
  std::shared_ptr<State> state_;
};

class ParportWithFake : public ::testing::Test {
 protected:
  ParportTransport make(ParportSettings settings = {}) {
    return ParportTransport(std::move(settings), std::make_unique<FakePpdev>(state_));
  }
  std::string readAll(ParportTransport& port, std::size_t count, std::size_t chunk = 7) {
    std::string out;
    std::vector<std::uint8_t> buffer(chunk);
    for (int attempt = 0; attempt < 500 && out.size() < count; ++attempt) {
      auto n = port.read(buffer, 20ms);
      if (n)
        out.append(reinterpret_cast<const char*>(buffer.data()), *n);
      else if (n.error().code != Errc::Timeout)
        break;
    }
    return out;
  }
  void waitDrained() {
    for (int i = 0; i < 2000 && !state_->drained(); ++i) std::this_thread::sleep_for(1ms);
    ASSERT_TRUE(state_->drained());
  }
  std::shared_ptr<FakePpdev::State> state_ = std::make_shared<FakePpdev::State>();
};

TEST_F(ParportWithFake, OpenClaimsExclusivelyInEppModeAndCloseReleases) {
  auto port = make();
  ASSERT_TRUE(port.open());
  EXPECT_TRUE(port.isOpen());
  EXPECT_EQ(state_->openedPath, "/dev/parport0");
  EXPECT_NE(state_->openFlags & O_NONBLOCK, 0);
  port.close();
  EXPECT_FALSE(port.isOpen());
  const std::vector<unsigned long> expected{PPEXCL, PPCLAIM, PPSETMODE, PPRELEASE};
  EXPECT_EQ(state_->ioctls, expected);
  EXPECT_EQ(state_->mode, IEEE1284_MODE_EPP);
  EXPECT_EQ(state_->closes, 1);
  EXPECT_EQ(port.describe(), "parport /dev/parport0");
}

TEST_F(ParportWithFake, OddChunksAndEagainArriveAsOneStream) {
  std::mt19937 rng(1284);
  std::string sent;
  for (int i = 0; i < 60; ++i) {
    std::string chunk(1 + rng() % 50, '\0');
    for (auto& c : chunk) c = static_cast<char>(rng() & 0xff);
    sent += chunk;
    state_->push(chunk);
    if (i % 3 == 0) state_->pushError(EAGAIN);
    if (i % 7 == 0) state_->pushError(EINTR);
  }
  auto port = make();
  ASSERT_TRUE(port.open());
  EXPECT_EQ(readAll(port, sent.size()), sent);
  std::array<std::uint8_t, 4> buffer{};
  EXPECT_EQ(port.read(buffer, 20ms).error().code, Errc::Timeout);
}

TEST_F(ParportWithFake, BytesBeforeADeviceErrorAreDeliveredThenDisconnected) {
  state_->push("frame-1|");
  state_->pushError(EAGAIN);
  state_->push("frame-2|");
  state_->pushError(ENODEV);
  state_->push("never read");
  auto port = make();
  ASSERT_TRUE(port.open());
  EXPECT_EQ(readAll(port, 16), "frame-1|frame-2|");
  std::array<std::uint8_t, 4> buffer{};
  auto n = port.read(buffer, 20ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Disconnected);
  EXPECT_NE(n.error().message.find("/dev/parport0"), std::string::npos);

  // Reopen after the link came back: the remaining bytes flow again.
  port.close();
  ASSERT_TRUE(port.open());
  EXPECT_EQ(readAll(port, 10), "never read");
}

TEST_F(ParportWithFake, AnUnexpectedReadErrorIsIo) {
  state_->pushError(EFAULT);
  auto port = make();
  ASSERT_TRUE(port.open());
  std::array<std::uint8_t, 4> buffer{};
  auto n = port.read(buffer, 200ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Io);
}

TEST_F(ParportWithFake, NothingArrivingIsATimeout) {
  auto port = make();
  ASSERT_TRUE(port.open());
  std::array<std::uint8_t, 4> buffer{};
  auto n = port.read(buffer, 20ms);
  ASSERT_FALSE(n);
  EXPECT_EQ(n.error().code, Errc::Timeout);
  EXPECT_GT(state_->readCalls, 0);  // the reader thread is polling
}

TEST_F(ParportWithFake, DiscardInputAndOverflowDropBytes) {
  ParportSettings settings;
  settings.queueCapacityBytes = 10;
  auto port = make(settings);
  state_->push("0123456789abcdefghijklmno");  // 25 bytes, nobody reading
  ASSERT_TRUE(port.open());
  waitDrained();
  EXPECT_EQ(readAll(port, 10, 64), "fghijklmno");
  EXPECT_EQ(port.bytesOverflowed(), 15u);

  state_->push("stale");
  waitDrained();
  port.discardInput();
  state_->push("fresh");
  EXPECT_EQ(readAll(port, 5), "fresh");
}

TEST_F(ParportWithFake, WritingIsRefusedTheLinkIsReceiveOnly) {
  auto port = make();
  ASSERT_TRUE(port.open());
  const std::array<std::uint8_t, 1> one{1};
  auto written = port.writeAll(one, 10ms);
  ASSERT_FALSE(written);
  EXPECT_EQ(written.error().code, Errc::InvalidArgument);
}

TEST_F(ParportWithFake, OpenErrorsNameTheFileAndWhy) {
  struct Case {
    int openResult;
    unsigned long failingIoctl;
    int ioctlErrno;
    Errc expected;
    const char* words;
  };
  const std::vector<Case> cases{
      {-ENOENT, 0, 0, Errc::NotFound, "no such device file"},
      {-EACCES, 0, 0, Errc::Permission, "permission denied"},
      {-ENXIO, 0, 0, Errc::NotFound, "not an IEEE 1284 port"},
      {7, PPEXCL, ENOTTY, Errc::NotFound, "not an IEEE 1284 port"},
      {7, PPCLAIM, ENXIO, Errc::NotFound, "not an IEEE 1284 port"},
      {7, PPCLAIM, EBUSY, Errc::Io, "busy"},
      {7, PPSETMODE, EIO, Errc::Io, "EPP"},
  };
  for (const auto& c : cases) {
    state_ = std::make_shared<FakePpdev::State>();
    state_->openResult = c.openResult;
    if (c.failingIoctl != 0) state_->ioctlResults[c.failingIoctl] = -c.ioctlErrno;
    ParportSettings settings;
    settings.device = "/dev/parport3";
    auto port = make(settings);
    auto opened = port.open();
    ASSERT_FALSE(opened) << c.words;
    EXPECT_EQ(opened.error().code, c.expected) << opened.error().message;
    EXPECT_NE(opened.error().message.find("/dev/parport3"), std::string::npos) << opened.error().message;
    EXPECT_NE(opened.error().message.find(c.words), std::string::npos) << opened.error().message;
    EXPECT_FALSE(port.isOpen());
    // A file that was opened is closed again, and a claimed port released.
    EXPECT_EQ(state_->closes, c.openResult >= 0 ? 1 : 0) << c.words;
    const bool claimed = c.failingIoctl == PPSETMODE;
    EXPECT_EQ(std::count(state_->ioctls.begin(), state_->ioctls.end(), PPRELEASE), claimed ? 1 : 0)
        << c.words;
  }
}

TEST(ParportTransport, BadSettingsAreRefused) {
  ParportSettings settings;
  settings.device = "";
  EXPECT_EQ(ParportTransport(settings).open().error().code, Errc::InvalidArgument);
  settings.device = "/dev/parport0";
  settings.pollInterval = std::chrono::microseconds{0};
  EXPECT_EQ(ParportTransport(settings).open().error().code, Errc::InvalidArgument);
}

// The real system calls, on a machine that has no parallel port.
TEST(ParportTransport, RealMissingDeviceIsNotFound) {
  ParportSettings settings;
  settings.device = "/dev/parport-does-not-exist";
  ParportTransport port(settings);
  auto opened = port.open();
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, Errc::NotFound);
  EXPECT_NE(opened.error().message.find("/dev/parport-does-not-exist"), std::string::npos);
}

TEST(ParportTransport, RealFileThatIsNoPortIsSaidSo) {
  ParportSettings settings;
  settings.device = "/dev/null";
  ParportTransport port(settings);
  auto opened = port.open();
  ASSERT_FALSE(opened);
  EXPECT_EQ(opened.error().code, Errc::NotFound);
  EXPECT_NE(opened.error().message.find("not an IEEE 1284 port"), std::string::npos)
      << opened.error().message;
}

}  // namespace
}  // namespace sb::devices
