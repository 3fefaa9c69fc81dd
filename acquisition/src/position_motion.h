#pragma once
// Moving to a planned position and settling there (docs/runner.md, "Per position"): the approach
// detour when the axis was not reached from the planned side, no move when already there, the
// extra settle and the star simulator's stable output. It keeps what the runner stores of the
// move (the encoder readbacks). Threading: the runner's thread only.

#include <optional>

#include "acquisition/campaign_config.h"
#include "acquisition/plan.h"
#include "devices/clock.h"
#include "devices/star_simulator.h"
#include "devices/turntable.h"
#include "runner_step.h"

namespace sb::acq {

struct PositionMotion {
  // Borrowed for the run: the runner's instruments and its plan's settling policy.
  PositionMotion(devices::Turntable& turntableIn, devices::StarSimulator& starSimulatorIn,
                 devices::Clock& clockIn, const SettlingPolicy& settlingIn)
      : turntable(turntableIn), starSimulator(starSimulatorIn), clock(clockIn), settling(settlingIn) {}

  Step<devices::MoveReport> moveTo(const PlannedPosition& pos);
  Step<devices::Nanos> settle(const devices::MoveReport& moved);

  devices::Turntable& turntable;
  devices::StarSimulator& starSimulator;
  devices::Clock& clock;
  const SettlingPolicy& settling;
  // The last commanded angle of each axis, when the side it was reached from is known; absent at
  // the start, after a fault or failed move, so the next move makes its approach detour.
  std::optional<double> lastOuterDeg;
  std::optional<double> lastInnerDeg;
  std::optional<double> readbackOuterDeg;
  std::optional<double> readbackInnerDeg;
};

}  // namespace sb::acq
