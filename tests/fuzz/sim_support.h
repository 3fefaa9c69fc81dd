#pragma once
// Drives a simulated instrument's device side with hostile bytes, as a host on a link would:
// the input's first byte sets the size of each write, its second the time (ms) between writes
// (so motion, settling and reply latencies run), a third byte value 0x00 at a chunk start is a link
// reset. Every reply the device produces must be ASCII text ending in CR LF.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "devices/sim/instrument.h"
#include "fuzz_support.h"

namespace sb::fuzz {

using devices::Nanos;

inline void checkReplies(const std::vector<std::uint8_t>& out) {
  for (std::uint8_t c : out) FUZZ_CHECK(c == '\r' || c == '\n' || (c >= 0x20 && c < 0x7f));
  if (!out.empty()) FUZZ_CHECK(out.size() >= 2 && out[out.size() - 2] == '\r' && out.back() == '\n');
}

// Produces everything due at or before `now`.
inline void drainUntil(devices::sim::SimulatedInstrument& device, Nanos now) {
  std::vector<std::uint8_t> out;
  for (int guard = 0; guard < 100000; ++guard) {
    const std::optional<Nanos> due = device.nextOutputAt();
    if (!due || *due > now) break;
    device.produce(now, out);
  }
  checkReplies(out);
}

inline void driveWithBytes(devices::sim::SimulatedInstrument& device, const std::uint8_t* data,
                           std::size_t size) {
  if (size < 2) return;
  const std::size_t chunk = 1 + data[0];
  const Nanos step{static_cast<std::int64_t>(data[1]) * 1'000'000};
  const std::span<const std::uint8_t> stream(data + 2, size - 2);
  Nanos now{0};
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    const auto piece = stream.subspan(at, std::min(chunk, stream.size() - at));
    if (piece.size() > 1 && piece[0] == 0x00) device.linkReset(now);
    device.receive(piece, now);
    now += step;
    drainUntil(device, now);
  }
  // Everything still owed, however late (a move ending, a settle): a bounded wait.
  for (int guard = 0; guard < 1000; ++guard) {
    const std::optional<Nanos> due = device.nextOutputAt();
    if (!due) break;
    now = std::max(now, *due);
    drainUntil(device, now);
  }
}

}  // namespace sb::fuzz
