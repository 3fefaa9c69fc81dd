#pragma once
// What every Asio-stream transport (SerialTransport, TcpTransport) does the same way: reading,
// writing, discarding input and closing go through the stream's detail::StreamCore, so a
// subclass only opens its descriptor, names itself and owns its core.

#include <cstddef>
#include <cstdint>
#include <span>

#include "devices/transport.h"

namespace sb::devices {

namespace detail {
class StreamChannel;
}  // namespace detail

class StreamTransport : public ByteTransport {
 public:
  StreamTransport(const StreamTransport&) = delete;
  StreamTransport& operator=(const StreamTransport&) = delete;

  void close() final;
  bool isOpen() const final;
  // Disconnected "<describe()>: not open" before open() and after close().
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) final;
  Status writeAll(std::span<const std::uint8_t> data, Nanos timeout) final;
  void discardInput() override;

 protected:
  StreamTransport() = default;
  ~StreamTransport() override = default;  // a subclass closes in its own destructor, while its core lives

 private:
  // The subclass's core (devices/src/asio_stream_core.h), alive as long as the subclass.
  virtual detail::StreamChannel& channel() const = 0;
};

}  // namespace sb::devices
