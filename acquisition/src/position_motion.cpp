#include "position_motion.h"

#include <algorithm>
#include <chrono>

namespace sb::acq {

using devices::Nanos;

Step<devices::MoveReport> PositionMotion::moveTo(const PlannedPosition& pos) {
  auto& tt = turntable;
  const bool detourOuter =
      pos.approachOuterDeg &&
      (!lastOuterDeg || approachNeeded(*lastOuterDeg, pos.outerDeg, *pos.approachOuterDeg));
  const bool detourInner =
      pos.approachInnerDeg &&
      (!lastInnerDeg || approachNeeded(*lastInnerDeg, pos.innerDeg, *pos.approachInnerDeg));
  if (detourOuter || detourInner) {
    auto m = tt.move(detourOuter ? pos.approachOuterDeg : std::nullopt,
                     detourInner ? pos.approachInnerDeg : std::nullopt);
    if (!m) {
      lastOuterDeg.reset();
      lastInnerDeg.reset();
      return fault(Device::Turntable, Operation::Move, m.error());
    }
    if (detourOuter) lastOuterDeg = *pos.approachOuterDeg;
    if (detourInner) lastInnerDeg = *pos.approachInnerDeg;
  }
  const std::optional<double> outer =
      (!lastOuterDeg || *lastOuterDeg != pos.outerDeg) ? std::optional<double>(pos.outerDeg) : std::nullopt;
  const std::optional<double> inner =
      (!lastInnerDeg || *lastInnerDeg != pos.innerDeg) ? std::optional<double>(pos.innerDeg) : std::nullopt;
  if (!outer && !inner) {
    // Already there, reached from the right side: settled since the last move.
    devices::MoveReport still;
    still.commandedAt = still.settledAt = clock.now();
    return still;
  }
  auto m = tt.move(outer, inner);
  if (!m) {
    lastOuterDeg.reset();
    lastInnerDeg.reset();
    return fault(Device::Turntable, Operation::Move, m.error());
  }
  if (outer) lastOuterDeg = pos.outerDeg;
  if (inner) lastInnerDeg = pos.innerDeg;
  if (m->outer) readbackOuterDeg = m->outer->encoderDeg;
  if (m->inner) readbackInnerDeg = m->inner->encoderDeg;
  return *m;
}

// After the move: the extra settle, the star simulator's stable output; the instant from which
// exposures count (the discard rule's cut-off).
Step<Nanos> PositionMotion::settle(const devices::MoveReport& moved) {
  // Adaptive settling waits on the frames themselves (collectSettled), not on the clock.
  const auto extra = settling.mode == SettleMode::Fixed ? settling.extraSettle : std::chrono::milliseconds{0};
  clock.sleepFor(extra);
  Nanos cut = moved.settledAt + extra;
  if (settling.waitStarStable) {
    auto w = starSimulator.waitStable(settling.starStableTimeout);
    if (!w) return fault(Device::StarSimulator, Operation::WaitStable, w.error());
    if (w->count() > 0) cut = std::max(cut, clock.now());
  }
  return cut;
}

}  // namespace sb::acq
