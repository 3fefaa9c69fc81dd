#pragma once
// Private to devices/src: the read/write-with-deadline machinery shared by SerialTransport and
// TcpTransport (StreamTransport forwards to it through StreamChannel). Each transport owns a private
// io_context that runs only inside its own calls, on the caller's thread, so no handler ever runs
// concurrently with the transport's state.
//
// How a deadline works: every operation takes a new generation number and arms the timer with
// it. The timer handler only counts if its generation is still the current one, so a timer that
// expired just as the previous operation completed (its handler already queued, too late to
// cancel) can never cut the next operation short.
//
// Why a timed-out read is NOT cancelled: the async_read_some stays in flight into a buffer the
// core owns (never the caller's span), and whatever it brings lands in stash_, which the next
// read() returns first. A late byte therefore reaches the next read intact, and no completion
// ever writes into a buffer that belongs to a finished call. A timed-out write IS cancelled
// (the caller's data must not be referenced after writeAll returns) and drained before return;
// cancellation also aborts the in-flight read, whose aborted completion carries no bytes and is
// simply forgotten (the data stays in the kernel for the next read).

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>

#include "analysis/result.h"
#include "devices/asio.h"
#include "devices/clock.h"

namespace sb::devices::detail {

inline std::string formatMs(Nanos timeout) {
  return fmt::format("{} ms", std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count());
}

// A broken link (peer closed, cable or USB adapter gone) versus any other OS failure.
inline Error classifyLinkError(const boost::system::error_code& ec, const std::string& who) {
  namespace err = boost::asio::error;
  if (ec == err::eof) return Error{Errc::Disconnected, who + ": peer closed the link"};
  if (ec == err::connection_reset || ec == err::broken_pipe || ec == err::connection_aborted ||
      ec == err::not_connected || ec == err::bad_descriptor || ec == err::shut_down) {
    return Error{Errc::Disconnected, who + ": link lost (" + ec.message() + ")"};
  }
  if (ec.category() == boost::system::system_category() &&
      (ec.value() == EIO || ec.value() == ENXIO || ec.value() == ENODEV)) {
    return Error{Errc::Disconnected, who + ": device vanished (" + ec.message() + ")"};
  }
  return Error{Errc::Io, who + ": " + ec.message()};
}

// What StreamTransport calls, whatever the stream.
class StreamChannel {
 public:
  virtual ~StreamChannel() = default;
  virtual bool isOpen() const = 0;
  virtual Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout, const std::string& who) = 0;
  virtual Status writeAll(std::span<const std::uint8_t> data, Nanos timeout, const std::string& who) = 0;
  virtual void discardInput() = 0;
  virtual void close() = 0;
};

template <class Stream>
class StreamCore final : public StreamChannel {
 public:
  StreamCore() : stream_(io_), timer_(io_) {}
  StreamCore(const StreamCore&) = delete;
  StreamCore& operator=(const StreamCore&) = delete;

  boost::asio::io_context& io() { return io_; }
  Stream& stream() { return stream_; }
  bool isOpen() const override { return stream_.is_open(); }

  // Called once the stream is open: forget everything about the previous connection.
  void resetState() {
    stash_.clear();
    linkError_.reset();
    readInFlight_ = false;
  }

  // Runs handlers until done() or the deadline; true when done() (done wins a tie).
  template <class Done>
  bool runUntil(Done done, Nanos timeout) {
    if (io_.stopped()) io_.restart();
    if (timeout <= Nanos{0}) {
      io_.poll();
      return done();
    }
    const std::uint64_t generation = ++generation_;
    timer_.expires_after(timeout);
    timer_.async_wait([this, generation](const boost::system::error_code& ec) {
      if (!ec && generation == generation_) expiredGeneration_ = generation;
    });
    while (!done() && expiredGeneration_ != generation) {
      if (io_.run_one() == 0) break;  // out of work: cannot happen while the timer is armed
    }
    const bool finished = done();
    timer_.cancel();
    return finished;
  }

  Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout, const std::string& who) override {
    if (buffer.empty()) return fail(Errc::InvalidArgument, who + ": read into an empty buffer");
    if (stash_.empty() && !linkError_) {
      startRead();
      runUntil([this] { return !stash_.empty() || linkError_.has_value(); }, timeout);
    }
    if (!stash_.empty()) {
      const std::size_t n = std::min(buffer.size(), stash_.size());
      std::copy_n(stash_.begin(), n, buffer.begin());
      stash_.erase(stash_.begin(), stash_.begin() + static_cast<std::ptrdiff_t>(n));
      return n;
    }
    if (linkError_) return tl::unexpected(*linkError_);
    return fail(Errc::Timeout, who + ": no data within " + formatMs(timeout));
  }

  Status writeAll(std::span<const std::uint8_t> data, Nanos timeout, const std::string& who) override {
    if (linkError_) return tl::unexpected(*linkError_);
    if (data.empty()) return {};
    bool done = false;
    boost::system::error_code writeError;
    std::size_t written = 0;
    // The handler captures locals: safe because this function never returns before it ran.
    boost::asio::async_write(stream_, boost::asio::buffer(data.data(), data.size()),
                             [&](const boost::system::error_code& ec, std::size_t n) {
                               done = true;
                               writeError = ec;
                               written = n;
                             });
    if (!runUntil([&] { return done; }, timeout)) {
      // async_write is a composed operation: a cancel that lands while one of its write_some
      // completions is already queued misses the write_some it starts next, so cancel again
      // until the whole operation has finished.
      while (!done) {
        boost::system::error_code ignored;
        stream_.cancel(ignored);
        if (io_.stopped()) io_.restart();
        io_.run_one_for(std::chrono::milliseconds(5));
      }
      if (!writeError) return {};  // finished while being cancelled
      if (writeError != boost::asio::error::operation_aborted) {
        linkError_ = classifyLinkError(writeError, who);
        return tl::unexpected(*linkError_);
      }
      return fail(Errc::Timeout, fmt::format("{}: wrote {} of {} bytes within {}", who, written, data.size(),
                                             formatMs(timeout)));
    }
    if (writeError) {
      linkError_ = classifyLinkError(writeError, who);
      return tl::unexpected(*linkError_);
    }
    return {};
  }

  // Non-blocking: poll() runs only handlers that are ready now.
  void discardInput() override {
    stash_.clear();
    for (int round = 0; round < 1024 && !linkError_; ++round) {
      startRead();
      if (io_.stopped()) io_.restart();
      io_.poll();
      if (stash_.empty()) break;
      stash_.clear();
    }
  }

  // Cancels what is in flight and lets the aborted handlers run, so that nothing of this
  // connection survives into the next open().
  void close() override {
    boost::system::error_code ignored;
    timer_.cancel();
    if (stream_.is_open()) {
      stream_.cancel(ignored);
      stream_.close(ignored);
    }
    if (io_.stopped()) io_.restart();
    io_.poll();
    readInFlight_ = false;
    stash_.clear();
    linkError_.reset();
  }

 private:
  void startRead() {
    if (readInFlight_ || linkError_ || !stream_.is_open()) return;
    readInFlight_ = true;
    stream_.async_read_some(
        boost::asio::buffer(rx_), [this](const boost::system::error_code& ec, std::size_t n) {
          readInFlight_ = false;
          stash_.insert(stash_.end(), rx_.begin(), rx_.begin() + static_cast<std::ptrdiff_t>(n));
          if (ec && ec != boost::asio::error::operation_aborted) {
            linkError_ = classifyLinkError(ec, who_);
          }
        });
  }

 public:
  // Set by the owner so that errors raised inside handlers name the link.
  void setName(std::string who) { who_ = std::move(who); }

 private:
  boost::asio::io_context io_;
  Stream stream_;
  boost::asio::steady_timer timer_;
  std::uint64_t generation_ = 0;
  std::uint64_t expiredGeneration_ = 0;
  bool readInFlight_ = false;
  std::array<std::uint8_t, 4096> rx_{};
  std::deque<std::uint8_t> stash_;
  std::optional<Error> linkError_;
  std::string who_;
};

}  // namespace sb::devices::detail
