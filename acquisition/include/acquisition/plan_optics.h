#pragma once
// Plans checked against the optics: where each planned position images the star, from the bench
// geometry (benchGeometry(): the simulated sensor's optics, or a real bench's optics table), and
// whether the sensor's centroid window around it stays whole on the detector. A position whose
// window would leave the detector cannot give a valid sample (the sensor flags a clipped window),
// so the run would only pause there: expandPlan() refuses it up front. Rules: docs/runner.md,
// "Plans checked against the optics".

#include <optional>
#include <string>
#include <vector>

#include "acquisition/bench_config.h"
#include "acquisition/plan.h"
#include "analysis/optics.h"
#include "analysis/result.h"
#include "devices/turntable.h"

namespace sb::acq {

// Where a star's image centre may lie so that its centroid window (centroid_window_px, centred on
// the brightest pixel) stays whole: (window / 2 + 1) px inside the outermost pixel centres, the
// extra pixel because the brightest pixel may be the neighbour of the one nearest the centre.
struct UsableImageArea {
  double minXPx = 0.0;
  double maxXPx = 0.0;
  double minYPx = 0.0;
  double maxYPx = 0.0;
  int detectorPx = 0;
  int windowPx = 0;
  bool contains(const analysis::ImagePoint& p) const {
    return p.xPx >= minXPx && p.xPx <= maxXPx && p.yPx >= minYPx && p.yPx <= maxYPx;
  }
};
UsableImageArea usableImageArea(const BenchConfig& bench);

// The angles of `axis`, the other axis held at `otherDeg`, for which the star images inside
// `area` (an interval: the field angle grows monotonically either side of the centre); nullopt
// when no angle does.
std::optional<devices::AxisLimits> usableAngleRange(const analysis::BenchGeometry& geometry,
                                                    const UsableImageArea& area, devices::Axis axis,
                                                    double otherDeg);

// Every position of the plan images inside the usable area; else Errc::Config naming the
// procedure, the sequence, the position, where its star would image and the usable angle range
// of the axis that leaves it ("at inner 0 deg the outer axis keeps ... within -9.93 .. 9.94 deg").
Status checkPlanOptics(const Plan& plan, const BenchConfig& bench);

// The extremes of one procedure's positions, in pixels and turntable angles.
struct FieldCoverage {
  std::string procedure;
  int positions = 0;
  double minXPx = 0.0, maxXPx = 0.0, minYPx = 0.0, maxYPx = 0.0;
  double minOuterDeg = 0.0, maxOuterDeg = 0.0, minInnerDeg = 0.0, maxInnerDeg = 0.0;
};
// One entry per procedure that has positions, in campaign order (reference revisits are the
// campaign's, listed as "reference"). Fails as benchGeometry() or imagePoint() does.
Result<std::vector<FieldCoverage>> fieldCoverage(const Plan& plan, const BenchConfig& bench);

// The --dry-run lines: the usable area and each procedure's coverage.
std::string describeFieldCoverage(const Plan& plan, const BenchConfig& bench);

}  // namespace sb::acq
