#include "devices/stream_transport.h"

#include "asio_stream_core.h"

namespace sb::devices {

void StreamTransport::close() {
  channel().close();
}

bool StreamTransport::isOpen() const {
  return channel().isOpen();
}

Result<std::size_t> StreamTransport::read(std::span<std::uint8_t> buffer, Nanos timeout) {
  if (!isOpen()) return fail(Errc::Disconnected, describe() + ": not open");
  return channel().read(buffer, timeout, describe());
}

Status StreamTransport::writeAll(std::span<const std::uint8_t> data, Nanos timeout) {
  if (!isOpen()) return fail(Errc::Disconnected, describe() + ": not open");
  return channel().writeAll(data, timeout, describe());
}

void StreamTransport::discardInput() {
  if (isOpen()) channel().discardInput();
}

}  // namespace sb::devices
