#include "devices/serial_transport.h"

#include <fmt/format.h>
#include <sys/stat.h>
#include <termios.h>

#include <cerrno>
#include <cstring>

#include "asio_stream_core.h"

namespace sb::devices {

namespace asio = boost::asio;

Status SerialSettings::validate() const {
  if (device.empty()) return fail(Errc::InvalidArgument, "serial: no device file given");
  if (baudRate == 0) return fail(Errc::InvalidArgument, "serial " + device + ": baud rate must be > 0");
  return {};
}

struct SerialTransport::Impl {
  detail::StreamCore<asio::serial_port> core;
};

SerialTransport::SerialTransport(SerialSettings settings)
    : settings_(std::move(settings)), impl_(std::make_unique<Impl>()) {
  impl_->core.setName(describe());
}

SerialTransport::~SerialTransport() {
  close();
}

std::string SerialTransport::describe() const {
  return fmt::format("serial {} @{}", settings_.device, settings_.baudRate);
}

namespace {

// Why open failed, in words an operator can act on.
Error openError(const std::string& who, const boost::system::error_code& ec) {
  if (ec.category() == boost::system::system_category()) {
    switch (ec.value()) {
      case ENOENT:
        return Error{Errc::NotFound, who + ": no such device file (unplugged, or a wrong name?)"};
      case EACCES:
      case EPERM:
        return Error{Errc::Permission, who + ": permission denied (is the user in the 'dialout' group?)"};
      case ENOTTY:
        return Error{Errc::Config, who + ": not a serial device (not a tty)"};
      case EBUSY:
        return Error{Errc::Io, who + ": device busy"};
      case ENXIO:
      case ENODEV:
      case EIO:
        return Error{Errc::NotFound, who + ": device not present (" + ec.message() + ")"};
      default:
        break;
    }
  }
  return Error{Errc::Io, who + ": cannot open: " + ec.message()};
}

}  // namespace

Status SerialTransport::open() {
  const std::string who = describe();
  if (auto valid = settings_.validate(); !valid) return valid;
  close();
  auto& port = impl_->core.stream();

  // Asio opens a directory or a regular file and only fails at tcgetattr with a confusing
  // message; stat() first gives the reason in the operator's terms.
  struct stat info {};
  if (::stat(settings_.device.c_str(), &info) != 0) {
    return tl::unexpected(openError(who, boost::system::error_code(errno, boost::system::system_category())));
  }
  if (!S_ISCHR(info.st_mode))
    return fail(Errc::Config, who + ": not a serial device (not a tty: not even a character device)");

  boost::system::error_code ec;
  port.open(settings_.device, ec);
  if (ec) return tl::unexpected(openError(who, ec));

  using base = asio::serial_port_base;
  port.set_option(base::baud_rate(settings_.baudRate), ec);
  if (ec) {
    boost::system::error_code ignored;
    port.close(ignored);
    return fail(Errc::InvalidArgument,
                fmt::format("{}: baud rate {} not supported ({})", who, settings_.baudRate, ec.message()));
  }
  const auto setOrFail = [&](const auto& option, const char* what) -> Status {
    port.set_option(option, ec);
    if (!ec) return {};
    boost::system::error_code ignored;
    port.close(ignored);
    return fail(Errc::Io, fmt::format("{}: cannot set {} ({})", who, what, ec.message()));
  };
  if (auto s = setOrFail(base::character_size(8), "8 data bits"); !s) return s;
  if (auto s = setOrFail(base::parity(base::parity::none), "no parity"); !s) return s;
  if (auto s = setOrFail(base::stop_bits(base::stop_bits::one), "1 stop bit"); !s) return s;
  if (auto s = setOrFail(base::flow_control(base::flow_control::none), "no flow control"); !s) return s;

  // Bytes queued before we opened belong to nobody's request.
  ::tcflush(port.native_handle(), TCIFLUSH);
  impl_->core.resetState();
  return {};
}

detail::StreamChannel& SerialTransport::channel() const {
  return impl_->core;
}

void SerialTransport::discardInput() {
  if (isOpen()) ::tcflush(impl_->core.stream().native_handle(), TCIFLUSH);
  StreamTransport::discardInput();
}

}  // namespace sb::devices
