#include "devices/sim/ascii_instrument.h"

#include <algorithm>
#include <utility>

namespace sb::devices::sim {

AsciiInstrument::AsciiInstrument(const ascii::Dialect& dialect, std::chrono::microseconds replyLatency)
    : dialect_(dialect), replyLatency_(replyLatency) {}

void AsciiInstrument::receive(std::span<const std::uint8_t> bytes, Nanos now) {
  advance(now);
  std::vector<ascii::Line> lines;
  splitter_.feed(bytes, lines);
  for (const ascii::Line& line : lines) {
    if (line.overLength) {
      queueReply(Answer{refuse(ascii::kCommandError), replyLatency_}, now);
    } else if (auto a = answer(line.text, now)) {
      queueReply(std::move(*a), now);
    }
  }
}

void AsciiInstrument::produce(Nanos now, std::vector<std::uint8_t>& out) {
  while (!replies_.empty() && replies_.front().due <= now) {
    const std::string& reply = replies_.front().bytes;
    out.insert(out.end(), reply.begin(), reply.end());
    replies_.pop_front();
  }
}

std::optional<Nanos> AsciiInstrument::nextOutputAt() const {
  if (replies_.empty()) return std::nullopt;
  return replies_.front().due;
}

void AsciiInstrument::linkReset(Nanos /*now*/) {
  splitter_.reset();
  replies_.clear();
}

std::string AsciiInstrument::refuse(int code) {
  errorQueue_.push(code);
  return ascii::formatErrorReply(dialect_, code);
}

std::string AsciiInstrument::refuse(const Error& error) {
  return refuse(error.deviceCode != 0 ? error.deviceCode : ascii::kCommandError);
}

std::string AsciiInstrument::nextQueuedError() {
  return ascii::formatErrorQueueReply(dialect_, errorQueue_.pop());
}

void AsciiInstrument::queueReply(Answer answer, Nanos now) {
  Nanos due = now + std::chrono::duration_cast<Nanos>(answer.latency);
  // Replies leave in command order, even when a quick one follows a slow *RST.
  if (!replies_.empty()) due = std::max(due, replies_.back().due);
  replies_.push_back(PendingReply{due, std::move(answer.reply)});
}

}  // namespace sb::devices::sim
