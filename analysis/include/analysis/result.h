#pragma once
// The project-wide vocabulary for expected failures: Result<T> = tl::expected<T, Error>.
//
// Why tl::expected and not std::expected: GCC 12 ships <expected> only under -std=c++23, and the
// clang 14 used for libFuzzer cannot compile libstdc++ 12's <expected> at all. tl::expected has
// the same API, so moving to std::expected later is a change of this one header.
//
// It lives in analysis/ because analysis is the root of the dependency graph: every other
// library links it, and it depends on nothing but the standard library and Eigen.

#include <string>
#include <string_view>
#include <tl/expected.hpp>
#include <utility>

namespace sb {

enum class Errc {
  InvalidArgument,  // a value the caller passed is outside what the function accepts
  NotUsable,        // the computation ran but its answer must not be used (degenerate data)
  Timeout,          // no reply (or no data) within the allowed time
  DeviceRefused,    // the instrument answered ERR <code>
  DeviceFault,      // the instrument reports a fault state (axis fault, lamp failure ...)
  Protocol,         // a reply or frame that does not follow the interface control document
  Disconnected,     // the link is down
  Io,               // an operating-system call failed
  NotFound,         // a device file, port, session or record that does not exist
  Permission,       // the operating system refused access
  Config,           // a configuration file or option is wrong
  Storage,          // the SQLite store refused an operation
  Aborted,          // stopped on request (signal, operator)
};

std::string_view toString(Errc code) noexcept;

struct Error {
  Errc code = Errc::InvalidArgument;
  std::string message;  // one sentence that names what and where
  int deviceCode = 0;   // the instrument's own code for DeviceRefused / DeviceFault, else 0

  // "timeout: turntable: no reply to AX1:POS? within 50 ms"
  std::string describe() const;
};

template <class T>
using Result = tl::expected<T, Error>;

// Status-only result.
using Status = tl::expected<void, Error>;

inline tl::unexpected<Error> fail(Errc code, std::string message, int deviceCode = 0) {
  return tl::unexpected<Error>(Error{code, std::move(message), deviceCode});
}

}  // namespace sb
