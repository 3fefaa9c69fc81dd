#include "devices/tcp_transport.h"

#include <fmt/format.h>

#include <memory>

#include "asio_stream_core.h"

namespace sb::devices {

namespace asio = boost::asio;
using asio::ip::tcp;

Status TcpSettings::validate() const {
  if (host.empty()) return fail(Errc::InvalidArgument, "tcp: no host given");
  if (port == 0) return fail(Errc::InvalidArgument, "tcp " + host + ": port 0 is not a port to connect to");
  if (connectTimeout <= std::chrono::milliseconds{0}) {
    return fail(Errc::InvalidArgument, "tcp " + host + ": connect timeout must be > 0");
  }
  return {};
}

struct TcpTransport::Impl {
  detail::StreamCore<tcp::socket> core;
  tcp::resolver resolver{core.io()};
};

TcpTransport::TcpTransport(TcpSettings settings)
    : settings_(std::move(settings)), impl_(std::make_unique<Impl>()) {
  impl_->core.setName(describe());
}

TcpTransport::~TcpTransport() {
  close();
}

std::string TcpTransport::describe() const {
  return fmt::format("tcp {}:{}", settings_.host, settings_.port);
}

Status TcpTransport::open() {
  const std::string who = describe();
  if (auto valid = settings_.validate(); !valid) return valid;
  close();
  auto& core = impl_->core;
  auto& socket = core.stream();

  // Resolve and connect under one deadline; both are asynchronous so the timer can end them.
  // The handlers hold the attempt's state by shared_ptr: a resolve stuck in getaddrinfo may
  // complete long after a timed-out open() returned, and must then find `abandoned` and do nothing.
  struct Attempt {
    bool done = false;
    bool abandoned = false;
    boost::system::error_code failure;
    const char* stage = "resolve";
  };
  auto attempt = std::make_shared<Attempt>();
  impl_->resolver.async_resolve(
      settings_.host, std::to_string(settings_.port),
      [attempt, &socket](const boost::system::error_code& ec, const tcp::resolver::results_type& endpoints) {
        if (attempt->abandoned) return;
        if (ec) {
          attempt->failure = ec;
          attempt->done = true;
          return;
        }
        attempt->stage = "connect";
        asio::async_connect(socket, endpoints,
                            [attempt](const boost::system::error_code& cec, const tcp::endpoint&) {
                              attempt->failure = cec;
                              attempt->done = true;
                            });
      });
  const bool finished = core.runUntil([&] { return attempt->done; }, settings_.connectTimeout);
  if (!finished) {
    attempt->abandoned = true;
    impl_->resolver.cancel();
    core.close();  // closing the socket aborts a connect in progress
    return fail(Errc::Timeout,
                fmt::format("{}: no {} within {} ms", who, attempt->stage, settings_.connectTimeout.count()));
  }
  const boost::system::error_code failure = attempt->failure;
  const char* stage = attempt->stage;
  if (failure) {
    core.close();
    if (failure == asio::error::connection_refused) {
      return fail(Errc::Disconnected, who + ": connection refused (is the instrument listening?)");
    }
    if (failure == asio::error::host_not_found || failure == asio::error::host_not_found_try_again ||
        failure == asio::error::no_data) {
      return fail(Errc::NotFound, who + ": host name does not resolve (" + failure.message() + ")");
    }
    if (failure == asio::error::network_unreachable || failure == asio::error::host_unreachable) {
      return fail(Errc::Disconnected, who + ": " + failure.message());
    }
    return fail(Errc::Io, fmt::format("{}: {} failed: {}", who, stage, failure.message()));
  }

  // Commands are a few bytes each: Nagle would hold every one of them back for an ACK.
  boost::system::error_code ec;
  socket.set_option(tcp::no_delay(true), ec);
  if (ec) {
    core.close();
    return fail(Errc::Io, who + ": cannot set TCP_NODELAY: " + ec.message());
  }
  core.resetState();
  return {};
}

detail::StreamChannel& TcpTransport::channel() const {
  return impl_->core;
}

}  // namespace sb::devices
