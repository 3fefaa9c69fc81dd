#include "analysis/result.h"

#include "analysis/enum_names.h"

namespace sb {

constexpr EnumNames<Errc, 13> kErrcNames{{
    {Errc::InvalidArgument, "invalid argument"},
    {Errc::NotUsable, "not usable"},
    {Errc::Timeout, "timeout"},
    {Errc::DeviceRefused, "refused by device"},
    {Errc::DeviceFault, "device fault"},
    {Errc::Protocol, "protocol error"},
    {Errc::Disconnected, "disconnected"},
    {Errc::Io, "i/o error"},
    {Errc::NotFound, "not found"},
    {Errc::Permission, "permission denied"},
    {Errc::Config, "configuration error"},
    {Errc::Storage, "storage error"},
    {Errc::Aborted, "aborted"},
}};
static_assert(listsEveryEnumerator(kErrcNames));

std::string_view toString(Errc code) noexcept {
  return nameOf(kErrcNames, code, "unknown error");
}

std::string Error::describe() const {
  std::string text(toString(code));
  text += ": ";
  text += message;
  return text;
}

}  // namespace sb
