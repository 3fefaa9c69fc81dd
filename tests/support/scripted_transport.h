#pragma once
// A byte transport to a controller that answers from a script (line -> reply) and records every
// byte it was sent, on a SimulatedClock: a reply is due at once, an unanswered read sleeps out its
// timeout. Header-only; the targets that include it link devices.

#include <algorithm>
#include <functional>
#include <span>
#include <string>

#include "devices/clock.h"
#include "devices/transport.h"

namespace sb::testing {

using devices::ByteTransport;
using devices::Clock;
using devices::Nanos;

// A controller answering from a script (line -> reply), recording what it was sent; time is the
// SimulatedClock's, a reply is due at once.
class ScriptedTransport final : public ByteTransport {
 public:
  ScriptedTransport(Clock& clock, std::function<std::string(const std::string&)> answer, std::string& sent)
      : clock_(clock), answer_(std::move(answer)), sent_(sent) {}
  Status open() override {
    open_ = true;
    return {};
  }
  void close() override { open_ = false; }
  bool isOpen() const override { return open_; }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) override {
    if (out_.empty()) {
      clock_.sleepFor(timeout);
      return fail(Errc::Timeout, "scripted: nothing");
    }
    const std::size_t n = std::min(buffer.size(), out_.size());
    std::copy_n(out_.begin(), n, buffer.begin());
    out_.erase(0, n);
    return n;
  }
  Status writeAll(std::span<const std::uint8_t> data, Nanos) override {
    sent_.append(data.begin(), data.end());
    line_.append(data.begin(), data.end());
    for (auto lf = line_.find('\n'); lf != std::string::npos; lf = line_.find('\n')) {
      out_ += answer_(line_.substr(0, lf));
      line_.erase(0, lf + 1);
    }
    return {};
  }
  void discardInput() override { out_.clear(); }
  std::string describe() const override { return "scripted"; }

 private:
  Clock& clock_;
  std::function<std::string(const std::string&)> answer_;
  std::string& sent_;
  std::string line_;
  std::string out_;
  bool open_ = false;
};

}  // namespace sb::testing
