#pragma once
// Holds a simulated time line to the wall clock, for what a person watches live (`starbench
// monitor` on the in-process simulated bench): a simulated sensor delivers its frames as fast as
// the host can compute them, so without pacing a 5 Hz sensor prints thousands of lines a second.
//
// Threading: one thread (the caller's).

#include <optional>

#include "devices/clock.h"

namespace sb::devices {

class RealTimePacer {
 public:
  // Borrows both clocks: `paced` is the simulated time line, `wall` the one to keep it to (a
  // SteadyClock in the program, a SimulatedClock in tests).
  // `speed` > 0: paced time runs that many times faster than the wall (a replay at --speed K).
  RealTimePacer(const Clock& paced, Clock& wall, double speed = 1.0)
      : paced_(paced), wall_(wall), speed_(speed) {}

  // The first call sets the common origin; each later one sleeps on `wall` until as much wall time
  // has passed since the origin as paced time has. Never sleeps when the wall is ahead already
  // (a slow terminal): the paced line then catches up rather than drifting for ever.
  void pace();

 private:
  struct Origin {
    Nanos paced{0};
    Nanos wall{0};
  };
  const Clock& paced_;
  Clock& wall_;
  double speed_;
  std::optional<Origin> origin_;
};

}  // namespace sb::devices
