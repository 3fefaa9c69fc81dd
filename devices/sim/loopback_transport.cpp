// In-process host link to a simulated instrument.

#include "devices/sim/loopback_transport.h"

#include <algorithm>
#include <utility>
#include <vector>

namespace sb::devices::sim {

LoopbackTransport::LoopbackTransport(SimulatedInstrument& instrument, Clock& clock, std::string name)
    : instrument_(instrument), clock_(clock), name_(std::move(name)) {}

Status LoopbackTransport::open() {
  if (open_) return {};
  if (!linkUp_) return fail(Errc::Disconnected, describe() + ": link is down");
  // The instrument sees a host re-opening its end (the first open is the power-up state).
  if (everOpened_) instrument_.linkReset(clock_.now());
  open_ = true;
  everOpened_ = true;
  broken_ = false;
  return {};
}

void LoopbackTransport::close() {
  open_ = false;
  broken_ = false;
  pending_.clear();
}

void LoopbackTransport::collect() {
  produced_.clear();
  instrument_.produce(clock_.now(), produced_);
  if (broken_) return;  // produce() itself may have dropped the link: those bytes never arrive
  pending_.insert(pending_.end(), produced_.begin(), produced_.end());
}

std::size_t LoopbackTransport::take(std::span<std::uint8_t> buffer) {
  const std::size_t n = std::min(buffer.size(), pending_.size());
  std::copy_n(pending_.begin(), n, buffer.begin());
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
  return n;
}

Result<std::size_t> LoopbackTransport::read(std::span<std::uint8_t> buffer, Nanos timeout) {
  if (buffer.empty()) return fail(Errc::InvalidArgument, describe() + ": read into an empty buffer");
  if (!open_) return fail(Errc::Disconnected, describe() + ": not open");
  if (!pending_.empty()) return take(buffer);
  if (broken_) return fail(Errc::Disconnected, describe() + ": link dropped");
  const Nanos deadline = clock_.now() + std::max(timeout, Nanos{0});
  for (;;) {
    collect();
    if (broken_) return fail(Errc::Disconnected, describe() + ": link dropped");
    if (!pending_.empty()) return take(buffer);
    const Nanos now = clock_.now();
    const std::optional<Nanos> next = instrument_.nextOutputAt();
    if (!next || *next > deadline || now >= deadline) break;
    // An instrument that reports a due time without producing must not spin us: step on.
    clock_.sleepUntil(std::max(*next, now + Nanos{1000}));
  }
  clock_.sleepUntil(deadline);
  return fail(Errc::Timeout, describe() + ": no bytes within the timeout");
}

Status LoopbackTransport::writeAll(std::span<const std::uint8_t> data, Nanos /*timeout*/) {
  if (!open_) return fail(Errc::Disconnected, describe() + ": not open");
  if (broken_) return fail(Errc::Disconnected, describe() + ": link dropped");
  instrument_.receive(data, clock_.now());
  if (broken_) return fail(Errc::Disconnected, describe() + ": link dropped");
  return {};
}

void LoopbackTransport::discardInput() {
  if (open_ && !broken_) collect();
  pending_.clear();
}

void LoopbackTransport::dropLink() {
  linkUp_ = false;
  if (open_) broken_ = true;
  pending_.clear();
}

void LoopbackTransport::restoreLink() {
  linkUp_ = true;
}

}  // namespace sb::devices::sim
