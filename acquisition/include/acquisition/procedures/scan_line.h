#pragma once
// The line an S-curve scan steps along: shared by the single scan and the scans at field points.

#include "devices/turntable.h"

namespace sb::acq {

struct ScanLine {
  devices::Axis axis = devices::Axis::Outer;  // the scanned axis
  double startDeg = 0.0;                      // absolute, or an offset from a field point
  double stepDeg = 0.0004;
  int count = 150;  // positions (count - 1 steps)
};

}  // namespace sb::acq
