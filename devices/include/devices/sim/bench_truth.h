#pragma once
// One physical truth for the simulated bench: what the simulated star sensor sees at an instant.
//
// The simulated turntable owns the frames' motion (and their repeatable angle-dependent error),
// the simulated star simulator owns the source's light; the simulated sensor reads both through
// this interface at the instants of its exposures, so a commanded rotation moves the simulated
// star on the detector by exactly what the optics give.

#include <optional>

#include "devices/clock.h"

namespace sb::devices::sim {

struct FrameAngles {
  double outerDeg = 0.0;  // TRUE angle of the outer frame (encoder reading + the frame's error)
  double innerDeg = 0.0;  // TRUE angle of the inner frame
};

struct StarLight {
  bool lit = false;        // lamp on and not failed
  double magnitude = 4.0;  // visual magnitude presented (including any settling transient)
  int bandLoNm = 560;
  int bandHiNm = 820;
};

class BenchTruth {
 public:
  virtual ~BenchTruth() = default;
  virtual FrameAngles trueAngles(Nanos t) const = 0;
  virtual StarLight starLight(Nanos t) const = 0;
};

}  // namespace sb::devices::sim
