#include "serve_http.h"

#include <fmt/format.h>

#include <charconv>
#include <list>

#include "devices/asio.h"
// Beast after Asio: devices/asio.h brings <utility> in first (DESIGN.md, Boost 1.74 under C++20).
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "serve_assets.h"

namespace sb::app::serve {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

constexpr std::chrono::milliseconds kStopPoll{100};

}  // namespace

class Connection;

struct HttpServer::Impl {
  Impl(Handler& h, ServerLimits l) : handler(h), limits(l) {}
  // Declared before the io_context: a connection destroyed with it still finds these.
  Handler& handler;
  ServerLimits limits;
  std::size_t connections = 0;
  std::list<std::weak_ptr<Connection>> open;  // to close them at the stop
  bool stopping = false;
  asio::io_context io{1};
  tcp::acceptor acceptor{io};
  asio::steady_timer stopTimer{io};
  std::string urlHost;

  void accept();
  void watchStop(const std::atomic<bool>& stop);
};

// One client connection: read a request, answer it, and again while the client keeps it alive.
// Lives as long as an operation of its own is pending (shared_from_this in every handler).
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(tcp::socket socket, HttpServer::Impl& server) : stream_(std::move(socket)), server_(server) {
    ++server_.connections;
  }
  ~Connection() { --server_.connections; }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void start() { read(); }
  void close() {
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.close();
  }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(server_.limits.maxHeaderBytes);
    parser_->body_limit(server_.limits.maxBodyBytes);
    stream_.expires_after(server_.limits.idleTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->onRead(ec); });
  }

  void onRead(beast::error_code ec) {
    if (ec == http::error::end_of_stream || server_.stopping) return close();
    if (ec == http::error::header_limit) return refuse(431, "the request's headers are too large");
    if (ec == http::error::body_limit) return refuse(413, "the request has a body this server never needs");
    if (ec && ec.category() == http::make_error_code(http::error::bad_target).category())
      return refuse(400, fmt::format("not an HTTP request this server can read: {}", ec.message()));
    if (ec) return close();  // timeout, reset: nothing to answer
    const auto& request = parser_->get();
    Request plain{std::string(request.method_string()), std::string(request.target()),
                  std::string(request[http::field::host])};
    Response response = server_.handler.handle(plain);
    write(std::move(response), request.version(), request.keep_alive(), request.method() == http::verb::head);
  }

  void refuse(int status, std::string message) {
    Response response;
    response.status = status;
    response.contentType = "text/plain; charset=utf-8";
    response.body = std::move(message) + "\n";
    write(std::move(response), 11, false, false);
  }

  void write(Response response, unsigned version, bool keepAlive, bool head) {
    auto message = std::make_shared<http::response<http::string_body>>(
        static_cast<http::status>(response.status), version);
    message->set(http::field::server, "starbench");
    message->set(http::field::content_type, response.contentType);
    message->set("X-Content-Type-Options", "nosniff");
    message->set("Referrer-Policy", "no-referrer");
    message->set("Content-Security-Policy", std::string(kContentSecurityPolicy));
    for (const auto& [name, value] : response.headers) message->set(name, value);
    message->content_length(response.body.size());
    // HEAD: the headers GET would send, Content-Length included, and no body.
    if (!head) message->body() = std::move(response.body);
    message->keep_alive(keepAlive && !server_.stopping);
    const bool closeAfter = !message->keep_alive();
    stream_.expires_after(server_.limits.idleTimeout);
    http::async_write(stream_, *message,
                      [self = shared_from_this(), message, closeAfter](beast::error_code ec, std::size_t) {
                        if (ec || closeAfter) return self->close();
                        self->read();
                      });
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_{8 * 1024};
  std::optional<http::request_parser<http::string_body>> parser_;
  HttpServer::Impl& server_;
};

void HttpServer::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (stopping || !acceptor.is_open()) return;
    if (!ec) {
      if (connections >= limits.maxConnections) {
        beast::error_code ignored;
        socket.close(ignored);  // over the limit: refused at once, the others keep being served
      } else {
        auto connection = std::make_shared<Connection>(std::move(socket), *this);
        open.remove_if([](const std::weak_ptr<Connection>& c) { return c.expired(); });
        open.push_back(connection);
        connection->start();
      }
    }
    accept();
  });
}

void HttpServer::Impl::watchStop(const std::atomic<bool>& stop) {
  stopTimer.expires_after(kStopPoll);
  stopTimer.async_wait([this, &stop](beast::error_code) {
    if (!stop.load(std::memory_order_relaxed)) return watchStop(stop);
    // Close everything; run() returns once the aborted operations have finished.
    stopping = true;
    beast::error_code ignored;
    acceptor.close(ignored);
    for (const auto& weak : open) {
      if (auto connection = weak.lock()) connection->close();
    }
  });
}

Result<ListenAddress> parseListenAddress(std::string_view text) {
  const auto bad = [&](std::string_view why) {
    return fail(Errc::Config, fmt::format("--listen '{}': {} (expected HOST:PORT, e.g. 127.0.0.1:8080, "
                                          "[::1]:8080 or localhost:0 for a free port)",
                                          text, why));
  };
  std::string_view host;
  std::string_view port;
  if (text.starts_with('[')) {
    const auto close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':')
      return bad("an IPv6 address must be [ADDRESS]:PORT");
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string_view::npos) return bad("no port");
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (host.find(':') != std::string_view::npos) return bad("an IPv6 address must be in brackets");
  }
  if (host.empty()) return bad("no host");
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc{} || end != port.data() + port.size() || value > 65535)
    return bad("the port must be a number 0..65535");
  if (host != "localhost") {
    beast::error_code error;
    asio::ip::make_address(std::string(host), error);
    if (error) return bad(fmt::format("'{}' is not an IP address (or localhost)", host));
  }
  return ListenAddress{std::string(host), static_cast<std::uint16_t>(value)};
}

bool isLoopbackAddress(const ListenAddress& address) {
  if (address.host == "localhost") return true;
  beast::error_code error;
  const auto ip = asio::ip::make_address(address.host, error);
  return !error && ip.is_loopback();
}

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HttpServer::~HttpServer() = default;

Result<std::unique_ptr<HttpServer>> HttpServer::listen(const ListenAddress& address, Handler& handler,
                                                       ServerLimits limits) {
  auto impl = std::make_unique<Impl>(handler, limits);
  const std::string host = address.host == "localhost" ? "127.0.0.1" : address.host;
  beast::error_code ec;
  const auto ip = asio::ip::make_address(host, ec);
  const auto failed = [&](std::string_view step) {
    return fail(Errc::Io, fmt::format("cannot listen on {}:{}: {} failed: {}", address.host, address.port,
                                      step, ec.message()));
  };
  if (ec) return failed("the address");
  const tcp::endpoint endpoint(ip, address.port);
  if (impl->acceptor.open(endpoint.protocol(), ec); ec) return failed("open");
  // A restart right after a stop need not wait for the old connections' TIME_WAIT.
  if (impl->acceptor.set_option(asio::socket_base::reuse_address(true), ec); ec)
    return failed("SO_REUSEADDR");
  if (impl->acceptor.bind(endpoint, ec); ec) return failed("bind");
  if (impl->acceptor.listen(asio::socket_base::max_listen_connections, ec); ec) return failed("listen");
  impl->urlHost = ip.is_v6() ? "[" + host + "]" : host;
  return std::unique_ptr<HttpServer>(new HttpServer(std::move(impl)));
}

std::uint16_t HttpServer::port() const {
  beast::error_code ec;
  return impl_->acceptor.local_endpoint(ec).port();
}

std::string HttpServer::url() const {
  return fmt::format("http://{}:{}/", impl_->urlHost, port());
}

void HttpServer::run(const std::atomic<bool>& stop) {
  impl_->accept();
  impl_->watchStop(stop);
  impl_->io.run();
}

}  // namespace sb::app::serve
