#pragma once
// Byte pipes, nothing else: no framing, no protocol knowledge. ByteTransport is the host's end
// (serial port, TCP client, ppdev parallel port); a driver is a codec on one of these. The
// simulated instrument's end of a link is DeviceEndpoint (devices/sim/device_endpoint.h).
//
// Lifecycle of a ByteTransport:
//   Closed --open()--> Open --peer gone / device vanished (read says Disconnected)--> Broken
//   Open or Broken --close()--> Closed --open()--> Open   (reopen after a dropped link)
// One thread uses a transport at a time; none of its calls blocks longer than its timeout.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "analysis/result.h"
#include "devices/clock.h"

namespace sb::devices {

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;

  // Errors name the device and why (NotFound, Permission, Config "not a tty" ...).
  virtual Status open() = 0;
  // Idempotent; after it, open() may be called again.
  virtual void close() = 0;
  virtual bool isOpen() const = 0;

  // What has arrived, at least one byte and at most buffer.size(), waiting up to `timeout`.
  // Errc::Timeout when nothing came; Errc::Disconnected when the peer closed or the device
  // vanished (after the bytes that arrived before it have been returned). Bytes never get lost
  // across a timeout: a byte that arrives late is returned by the next read.
  virtual Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) = 0;

  // Every byte, or Errc::Timeout / Errc::Disconnected.
  virtual Status writeAll(std::span<const std::uint8_t> data, Nanos timeout) = 0;

  // Drops whatever input is pending, without blocking (resynchronisation after a reply timeout).
  virtual void discardInput() = 0;

  // "serial /dev/ttyUSB0 @115200", "tcp 127.0.0.1:5025", "parport /dev/parport0".
  virtual std::string describe() const = 0;
};

}  // namespace sb::devices
