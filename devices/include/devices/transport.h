#pragma once
// Byte pipes, nothing else: no framing, no protocol knowledge. Two sides:
//  - ByteTransport: the host's end (serial port, TCP client, ppdev parallel port). A driver is a
//    codec on one of these.
//  - DeviceEndpoint: the simulated instrument's end (a pseudo-terminal or a loopback TCP
//    listener), so an instrument serves either without knowing which.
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

// The device side of a link. The link exists from construction; the host comes and goes.
// Thread-safety: read/writeAll/waitForHost from the instrument's serving thread; dropLink() and
// restoreLink() may be called from any other thread (a test or a fault injector) meanwhile.
class DeviceEndpoint {
 public:
  virtual ~DeviceEndpoint() = default;

  // What the host opens: the stable pty symlink path, or "127.0.0.1:<port>".
  virtual std::string address() const = 0;

  // True once a host is connected, waiting up to `timeout` for one.
  virtual bool waitForHost(Nanos timeout) = 0;

  // Bytes from the host. Errc::Timeout when none came, also when no host is connected or the
  // link is dropped: an instrument just keeps serving. The host leaving is never fatal.
  virtual Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) = 0;

  // Errc::Disconnected when no host is there to receive (the bytes are lost, as on a wire).
  virtual Status writeAll(std::span<const std::uint8_t> data, Nanos timeout) = 0;

  // Simulates a cable pull: the host sees Disconnected, and cannot reconnect until restoreLink(),
  // which brings the link back under the same address().
  virtual void dropLink() = 0;
  virtual Status restoreLink() = 0;
  virtual bool linkUp() const = 0;
};

}  // namespace sb::devices
