#pragma once
// The paper's S-curve scans run straight on a SensorModel (no link, no turntable): 150 steps of
// 0.0004 deg of the outer frame from a field point, 20 exposures a position, the error against the
// true positions from the turntable angles (the optics truth), the centre scan's sine as the
// compensation model for every field point. Shared by the lab-sensor tests and the seed study.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/compensation.h"
#include "analysis/random.h"
#include "analysis/scurve.h"
#include "devices/sim/sensor_model.h"

namespace sb::testing {

struct LabScan {
  analysis::ScurveExtraction extraction;
  double randomErrorPx = 0.0;       // mean over positions of the sample std along the scan
  double randomErrorOtherPx = 0.0;  // the same across the scan
};

inline LabScan labScan(const devices::sim::SensorModel& model, analysis::Random& random, double outerDeg,
                       double innerDeg, analysis::ScanAxis axis, int positions = 150, int samples = 20) {
  using namespace devices::sim;
  std::vector<analysis::ScanPosition> scan;
  RenderedExposure exposure;
  OnBoardResult result;
  double stdSum = 0.0, otherSum = 0.0;
  for (int i = 0; i < positions; ++i) {
    const double step = 0.0004 * i;
    const FrameAngles angles = axis == analysis::ScanAxis::Outer ? FrameAngles{outerDeg + step, innerDeg}
                                                                 : FrameAngles{outerDeg, innerDeg + step};
    const ExposureSample sample{angles, {true, 4.0, 560, 820}};
    double s = 0, ss = 0, o = 0, oo = 0;
    int n = 0;
    for (int k = 0; k < samples * 5 && n < samples; ++k) {
      if (!model.renderExposure({&sample, 1}, model.params().timing.exposure, random, exposure))
        throw std::runtime_error("render failed");
      model.centroidOnBoard(exposure, result);
      if (result.spots.size() != 1 || result.spots[0].record.flags != 0) continue;  // as the campaign rejects
      const double v =
          axis == analysis::ScanAxis::Outer ? result.spots[0].record.xPx : result.spots[0].record.yPx;
      const double w =
          axis == analysis::ScanAxis::Outer ? result.spots[0].record.yPx : result.spots[0].record.xPx;
      s += v;
      ss += v * v;
      o += w;
      oo += w * w;
      ++n;
    }
    if (n < 2)
      throw std::runtime_error("too few usable frames at (" + std::to_string(angles.outerDeg) + ", " +
                               std::to_string(angles.innerDeg) +
                               ") deg: " + std::to_string(result.spots.size()) + " spots, flags " +
                               std::to_string(result.spots.empty() ? -1 : result.spots[0].record.flags));
    const double mean = s / n, omean = o / n;
    const double sd = std::sqrt(std::max(0.0, (ss - n * mean * mean) / (n - 1)));
    const double osd = std::sqrt(std::max(0.0, (oo - n * omean * omean) / (n - 1)));
    stdSum += sd;
    otherSum += osd;
    scan.push_back({axis == analysis::ScanAxis::Outer ? angles.outerDeg : angles.innerDeg,
                    axis == analysis::ScanAxis::Outer ? angles.innerDeg : angles.outerDeg, mean, sd,
                    static_cast<std::size_t>(n)});
  }
  auto extraction = analysis::extractScurveOptics(scan, axis, model.geometry());
  if (!extraction) throw std::runtime_error(extraction.error().describe());
  return {*extraction, stdSum / positions, otherSum / positions};
}

// std after compensating `scan` with `model` (the centre model).
inline double stdAfter(const analysis::ScurveExtraction& scan, const analysis::HarmonicModel& model) {
  auto report = analysis::compensateScurve(scan, model);
  if (!report) throw std::runtime_error(report.error().describe());
  return report->stdAfterPx;
}

inline analysis::HarmonicModel centreModel(const analysis::ScurveExtraction& centre) {
  auto fit = analysis::fitScurve(centre);
  if (!fit) throw std::runtime_error(fit.error().describe());
  return fit->model();
}

}  // namespace sb::testing
