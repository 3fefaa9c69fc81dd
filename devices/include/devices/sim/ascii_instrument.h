#pragma once
// What the two simulated ASCII instruments (turntable_sim.h, star_simulator_sim.h) share: the
// device side of a strict request/response line link. Received bytes are cut into lines, an
// over-length line is answered ERR -100, each other non-empty line is the derived instrument's to
// answer; replies leave after their latency and in command order, and refused codes wait in the
// SYST:ERR? queue. The derived class keeps its command set and its physics.
//
// Time and threading: as SimulatedInstrument (instrument.h).

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"
#include "devices/ascii_line.h"
#include "devices/clock.h"
#include "devices/sim/instrument.h"

namespace sb::devices::sim {

class AsciiInstrument : public SimulatedInstrument {
 public:
  void receive(std::span<const std::uint8_t> bytes, Nanos now) override;
  void produce(Nanos now, std::vector<std::uint8_t>& out) override;
  std::optional<Nanos> nextOutputAt() const override;
  // Whatever was on the wire is gone: a half-received line and replies not yet sent.
  void linkReset(Nanos now) override;

 protected:
  // `dialect` must outlive the instrument (the codecs' kDialect does).
  AsciiInstrument(const ascii::Dialect& dialect, std::chrono::microseconds replyLatency);

  // What one line is answered with, and after how long.
  struct Answer {
    std::string reply;  // CR LF terminated
    std::chrono::microseconds latency{0};
  };
  // One received line, neither over length nor empty as the lexer sees it. nullopt: no reply
  // (the codec found it empty). Called in arrival order, with the time it arrived.
  virtual std::optional<Answer> answer(std::string_view line, Nanos now) = 0;
  // Runs before received bytes are handled, so the physics has caught up with `now`.
  virtual void advance(Nanos /*now*/) {}

  // Queues `code` for SYST:ERR? and returns its ERR reply.
  std::string refuse(int code);
  // A line the codec refused: its Error::deviceCode (-100 when it carries none), as refuse().
  std::string refuse(const Error& error);
  // The SYST:ERR? reply: the oldest queued code, `0,"No error"` when none.
  std::string nextQueuedError();
  // *RST: the error queue is emptied.
  void clearErrors() { errorQueue_.clear(); }
  std::chrono::microseconds replyLatency() const { return replyLatency_; }

 private:
  void queueReply(Answer answer, Nanos now);

  const ascii::Dialect& dialect_;
  std::chrono::microseconds replyLatency_;
  ascii::LineSplitter splitter_;
  ascii::ErrorQueue errorQueue_;
  struct PendingReply {
    Nanos due{0};
    std::string bytes;
  };
  std::deque<PendingReply> replies_;
};

}  // namespace sb::devices::sim
