#pragma once
// The HTTP layer of `starbench serve` (Boost.Beast): accepts connections, parses requests within
// fixed limits, hands each to the Handler and writes its response. It adds nothing but transport
// headers and the security headers, and drops the body of a HEAD response.
//
// One thread: the acceptor and every connection run asynchronously on one io_context, which is
// the thread that calls run(). That is the Store's rule (one connection, one thread at a time)
// without a lock, and enough here: a request is a few short SQLite reads (milliseconds), clients
// are a few browser tabs polling once a second, and a positions response is capped in size
// (HandlerOptions::maxPositionsPerResponse), so no request holds the others up for long.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "analysis/result.h"
#include "serve_handler.h"

namespace sb::app::serve {

struct ListenAddress {
  std::string host = "127.0.0.1";  // an IPv4 or IPv6 literal, or "localhost"
  std::uint16_t port = 8080;       // 0: a free port the system picks
};

// "host:port" ("127.0.0.1:8080", "localhost:0", "[::1]:8080", "0.0.0.0:8080"). Errc::Config with
// one sentence naming the text and what is wrong.
Result<ListenAddress> parseListenAddress(std::string_view text);

// Whether connections can only come from this machine (a loopback address or "localhost").
bool isLoopbackAddress(const ListenAddress& address);

struct ServerLimits {
  std::uint32_t maxHeaderBytes = 8 * 1024;  // request line and headers; beyond: 431
  std::uint64_t maxBodyBytes = 1024;        // GET and HEAD need none; beyond: 413
  std::size_t maxConnections = 64;          // more are closed at once
  std::chrono::seconds idleTimeout{30};     // a connection silent this long is closed
};

class HttpServer {
 public:
  // Binds and listens (Errc::Io naming the address when it cannot: in use, not an address of
  // this machine, no permission). Nothing is accepted before run().
  static Result<std::unique_ptr<HttpServer>> listen(const ListenAddress& address, Handler& handler,
                                                    ServerLimits limits = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // "http://127.0.0.1:40123/": the address actually bound (port 0 resolved).
  std::string url() const;
  std::uint16_t port() const;

  // Serves on the calling thread until `stop` is set (checked every 100 ms); then closes the
  // listening socket and every connection and returns.
  void run(const std::atomic<bool>& stop);

 private:
  friend class Connection;  // serve_http.cpp: one client's connection, on Impl's io_context
  struct Impl;
  explicit HttpServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sb::app::serve
