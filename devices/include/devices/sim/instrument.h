#pragma once
// The device side of an instrument's ICD, on an injected time line.
//
// A simulated instrument is a byte machine: the host's bytes go in with the time they arrived,
// and the instrument's bytes come out when they are due. Nothing here knows how the bytes travel:
// the same instrument is driven in-process (a loopback transport on simulated time), or served on
// a pseudo-terminal or a TCP port (a serving thread on the steady clock). Fault injection wraps an
// instrument and works on these bytes, never inside a driver.
//
// Threading: one thread at a time calls an instrument (the loopback transport's caller, or the
// serving thread); implementations need no locks of their own.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "devices/clock.h"

namespace sb::devices::sim {

class SimulatedInstrument {
 public:
  virtual ~SimulatedInstrument() = default;

  // Host-to-device bytes that arrived at `now`. ASCII instruments parse lines and schedule
  // their replies (the ICD's reply latency); the star sensor ignores them (its link has no
  // host-to-sensor command).
  virtual void receive(std::span<const std::uint8_t> bytes, Nanos now) = 0;

  // Appends to `out` every device-to-host byte due at or before `now`, advancing the
  // instrument's physics (motion, settling, exposures) up to `now`.
  virtual void produce(Nanos now, std::vector<std::uint8_t>& out) = 0;

  // When the next output byte becomes due, if any is scheduled (a pending reply, the next frame).
  // Lets a loopback transport on simulated time jump straight to it instead of polling.
  virtual std::optional<Nanos> nextOutputAt() const = 0;

  // The host closed or re-opened its end of the link (a dropped link, a reconnect).
  virtual void linkReset(Nanos /*now*/) {}

  // When the instrument next changes the state of its link by itself (a simulated link drop
  // starting or ending), which needs a produce() call at that instant even with no output due and
  // no host listening. A served instrument is otherwise not called while nobody listens.
  virtual std::optional<Nanos> nextLinkEventAt() const { return std::nullopt; }
};

}  // namespace sb::devices::sim
