#pragma once
// Host side of a raw TCP byte stream (the turntable controller's port 5025, the sensor link's
// network bridge, or a simulated instrument's TcpListener) through a Boost.Asio socket.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "devices/stream_transport.h"

namespace sb::devices {

struct TcpSettings {
  std::string host = "127.0.0.1";  // name or address
  std::uint16_t port = 0;
  std::chrono::milliseconds connectTimeout{2000};  // resolve + connect, one deadline

  Status validate() const;
};

class TcpTransport final : public StreamTransport {
 public:
  explicit TcpTransport(TcpSettings settings);
  ~TcpTransport() override;

  // NotFound (name does not resolve), Disconnected (refused), Timeout (no answer in time).
  Status open() override;
  std::string describe() const override;

 private:
  detail::StreamChannel& channel() const override;

  struct Impl;
  TcpSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sb::devices
