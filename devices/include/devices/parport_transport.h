#pragma once
// Host side of the star sensor's IEEE 1284 EPP link through Linux ppdev (/dev/parportN).
// Receive only (the link has no host-to-sensor command), so writeAll() is refused.
//
// Why a reader thread: a blocking ppdev read() busy-loops in the kernel, and poll() on a ppdev
// fd does not report data. So a dedicated thread polls an O_NONBLOCK read() with a short sleep
// and feeds a thread-safe queue that read() consumes with its timeout. A short read is normal.
//
// The open/ioctl/read/close calls sit behind PpdevSystem so that the reader thread and the open
// sequence are tested with a fake (odd chunks, EAGAIN, an error mid-stream) on machines without
// a parallel port.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "devices/transport.h"

namespace sb::devices {

// Thin seam over the system calls. Every call returns its result, or -errno on failure (so that
// no errno is read across a thread or a virtual call).
class PpdevSystem {
 public:
  virtual ~PpdevSystem() = default;
  virtual int open(const std::string& path, int flags) = 0;         // fd or -errno
  virtual int ioctl(int fd, unsigned long request, void* arg) = 0;  // >= 0 or -errno
  virtual long read(int fd, void* buffer, std::size_t size) = 0;    // bytes (0 = none now) or -errno
  virtual void close(int fd) = 0;
};

// The real system calls.
std::unique_ptr<PpdevSystem> makeLinuxPpdevSystem();

struct ParportSettings {
  std::string device = "/dev/parport0";
  std::chrono::microseconds pollInterval{500};  // reader thread's sleep when no data is there
  std::size_t queueCapacityBytes = 1u << 20;    // beyond it the oldest bytes are dropped, counted

  Status validate() const;
};

class ParportTransport final : public ByteTransport {
 public:
  // The transport owns its seam (unique_ptr gives): real or fake.
  ParportTransport(ParportSettings settings, std::unique_ptr<PpdevSystem> system);
  explicit ParportTransport(ParportSettings settings);  // the real system calls
  ~ParportTransport() override;
  ParportTransport(const ParportTransport&) = delete;
  ParportTransport& operator=(const ParportTransport&) = delete;

  // open, PPEXCL, PPCLAIM, PPSETMODE(EPP), then the reader thread starts. NotFound (no device
  // file, or not an IEEE 1284 port), Permission, Io (claimed by someone else, no EPP).
  Status open() override;
  // Stops and joins the reader thread, PPRELEASE, close.
  void close() override;
  bool isOpen() const override;
  // Queued bytes first; Disconnected / Io once the reader thread hit a device error and the
  // queue is empty.
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) override;
  // Always InvalidArgument: the sensor link is receive only.
  Status writeAll(std::span<const std::uint8_t> data, Nanos timeout) override;
  void discardInput() override;
  std::string describe() const override;

  // Bytes dropped because the consumer fell behind by more than queueCapacityBytes.
  std::uint64_t bytesOverflowed() const;

 private:
  void readerLoop();  // runs on reader_

  ParportSettings settings_;
  std::unique_ptr<PpdevSystem> system_;
  int fd_ = -1;
  bool claimed_ = false;
  std::thread reader_;

  mutable std::mutex mutex_;  // guards everything below
  std::condition_variable arrived_;
  std::deque<std::uint8_t> queue_;
  std::optional<Error> readerError_;
  bool stopRequested_ = false;
  std::uint64_t overflowed_ = 0;
};

}  // namespace sb::devices
