#pragma once
// Host side of an RS-232/RS-422 link (or of a simulated instrument's pseudo-terminal) through a
// Boost.Asio serial_port. libserialport is used for discovery only (serial_ports.h): Debian's
// libserialport 0.1.1 cannot open a pty, and the tests run the real byte path against ptys.

#include <cstdint>
#include <memory>
#include <string>

#include "devices/stream_transport.h"

namespace sb::devices {

// Always 8 data bits, no parity, 1 stop bit, no flow control: every ICD of the bench says so.
struct SerialSettings {
  std::string device;  // "/dev/ttyUSB0", or a pty symlink such as /tmp/starbench-42/turntable
  unsigned baudRate = 115200;

  // InvalidArgument naming the field when the settings cannot work.
  Status validate() const;
};

class SerialTransport final : public StreamTransport {
 public:
  explicit SerialTransport(SerialSettings settings);
  ~SerialTransport() override;

  Status open() override;
  // Also drops what the UART driver holds that Asio has not read yet.
  void discardInput() override;
  std::string describe() const override;

 private:
  detail::StreamChannel& channel() const override;

  struct Impl;
  SerialSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sb::devices
