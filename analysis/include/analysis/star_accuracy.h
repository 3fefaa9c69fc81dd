#pragma once
// Single-star accuracy, the paper's section 5 definition, and the calibration before and after
// S-curve compensation.
//
// At each grid position the measured star vector is the centroid back-projected through the fitted
// intrinsics (principal point, focal length, distortion removed); the reference vector is the star
// direction the turntable's commanded angles give through the fitted mounting and collimator (the
// same BenchGeometry). With (xn, yn) the normalised image coordinates of each vector, the angle
// components are
//     ex = atan(xn_measured) - atan(xn_reference),   ey = likewise in y,
//     e  = the angle between the two vectors (sqrt(ex^2 + ey^2) to second order),
// and the accuracy is their RMS over the positions, in arcsec (the paper, 81 positions on a 16 deg
// grid: 3.1 / 2.7 / 4.1" before compensation, 2.0 / 1.9 / 2.8" after).
//
// "After": every centroid compensated with the x and y S-curve models (compensation.h: the fixed
// point x = xm - delta(x), per axis), the grid recalibrated, the accuracy recomputed.

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "analysis/calibration.h"
#include "analysis/compensation.h"
#include "analysis/optics.h"
#include "analysis/result.h"
#include "analysis/sine_fit.h"

namespace sb::analysis {

struct AngleComponents {
  double xArcsec = 0.0;
  double yArcsec = 0.0;
  double totalArcsec = 0.0;
};

struct SingleStarAccuracy {
  AngleComponents rms;                       // over the present positions
  std::vector<AngleComponents> perPosition;  // one per record, measured - reference; 0 if missing
  std::vector<bool> present;                 // false for a missing record (count 0)
  std::size_t positions = 0;                 // present positions
};

// Refuses records with non-finite values, no present position, and centroids the geometry's
// distortion cannot invert. Missing records (count 0) are skipped and marked.
Result<SingleStarAccuracy> singleStarAccuracy(std::span<const GridRecord> records,
                                              const BenchGeometry& geometry);

// One centroid compensated on both axes: x with xModel, y with yModel (delta as a function of the
// true position in px, pixel centres at integers). Fails as compensate() does, and when either
// axis does not converge.
Result<ImagePoint> compensateCentroid(const HarmonicModel& xModel, const HarmonicModel& yModel,
                                      ImagePoint measured, const CompensationOptions& options = {});
// Every present record's mean centroid compensated; stds, counts and missing records kept.
Result<std::vector<GridRecord>> compensateGrid(std::span<const GridRecord> records,
                                               const HarmonicModel& xModel, const HarmonicModel& yModel,
                                               const CompensationOptions& options = {});

struct CalibrationAssessment {
  CalibrationResult calibration;
  std::optional<SingleStarAccuracy> accuracy;  // absent when the calibration is not usable
};

struct CalibrationBeforeAfter {
  CalibrationAssessment before;
  std::optional<CalibrationAssessment> after;     // absent without models
  std::optional<AngleComponents> improvementPct;  // (before - after) / before * 100, per component
};

struct ScurveModels {
  HarmonicModel x;
  HarmonicModel y;
};

// The paper's flow: calibrate the raw grid, assess it; with models, compensate, recalibrate,
// assess again. Errors only for malformed input; an unusable calibration is reported in its result.
Result<CalibrationBeforeAfter> calibrateBeforeAfter(std::span<const GridRecord> records,
                                                    const CalibrationOptions& options,
                                                    const std::optional<ScurveModels>& models = std::nullopt,
                                                    const CompensationOptions& compensation = {});

}  // namespace sb::analysis
