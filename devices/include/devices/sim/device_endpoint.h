#pragma once
// The device side of a link, for the simulated instruments: what a pseudo-terminal
// (PtyEndpoint) and a loopback TCP listener (TcpListener) have in common, so that an instrument
// serves either without knowing which. The host's side is ByteTransport (devices/transport.h).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "analysis/result.h"
#include "devices/clock.h"

namespace sb::devices {

// What an endpoint reports to an event-driven server (InstrumentServer), in the order it happened
// on the wire: a host's arrival before its first byte, its last byte before its leaving.
class HostEvents {
 public:
  virtual ~HostEvents() = default;
  // `host` names the connection ("127.0.0.1:40712", "pty host on /dev/pts/7"); `replaced` names
  // the host it took the line over from ("" when the line was free).
  virtual void hostArrived(const std::string& host, const std::string& replaced) = 0;
  virtual void hostBytes(std::span<const std::uint8_t> bytes) = 0;
  // The host will send nothing more (a TCP half-close) but can still receive until closeHost().
  virtual void hostFinished() = 0;
  // The host is gone; `why` says how ("closed", "link dropped", "taken over by ...").
  virtual void hostLeft(const std::string& host, const std::string& why) = 0;
};

// The device side of a link. The link exists from construction; the host comes and goes.
// Thread-safety: read/writeAll/waitForHost/service from the instrument's serving thread;
// dropLink() and restoreLink() may be called from any other thread (a test or a fault injector)
// meanwhile.
//
// Two ways to serve: the blocking calls (waitForHost, read) for simple loops and tests, or the
// event-driven pair readinessFd()/service() that costs nothing while nothing happens. A server
// uses one way or the other, never both.
class DeviceEndpoint {
 public:
  virtual ~DeviceEndpoint() = default;

  // A descriptor that polls readable (POLLIN) whenever service() has something to report; it
  // stays the same across dropLink()/restoreLink().
  virtual int readinessFd() const = 0;
  // Reports whatever is ready to `events` without blocking. Called without the endpoint's lock
  // held while `events` runs, so an event handler may call dropLink().
  virtual void service(HostEvents& events) = 0;
  // Ends the connection of `host` (a half-closed host, once its replies are out), if it is still
  // the current one. The endpoint reports no hostLeft for it: the caller knows.
  virtual void closeHost(const std::string& host) = 0;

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
