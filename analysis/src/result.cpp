#include "analysis/result.h"

namespace sb {

std::string_view toString(Errc code) noexcept {
  switch (code) {
    case Errc::InvalidArgument:
      return "invalid argument";
    case Errc::NotUsable:
      return "not usable";
    case Errc::Timeout:
      return "timeout";
    case Errc::DeviceRefused:
      return "refused by device";
    case Errc::DeviceFault:
      return "device fault";
    case Errc::Protocol:
      return "protocol error";
    case Errc::Disconnected:
      return "disconnected";
    case Errc::Io:
      return "i/o error";
    case Errc::NotFound:
      return "not found";
    case Errc::Permission:
      return "permission denied";
    case Errc::Config:
      return "configuration error";
    case Errc::Storage:
      return "storage error";
    case Errc::Aborted:
      return "aborted";
  }
  return "unknown error";
}

std::string Error::describe() const {
  std::string text(toString(code));
  text += ": ";
  text += message;
  return text;
}

}  // namespace sb
