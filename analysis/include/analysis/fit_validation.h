#pragma once
// Out-of-sample check of the S-curve's harmonic fit (issue 8): the fit's residual on positions it
// was not fitted on, so that over-fitting with many harmonics shows (K = 32 gave 0.00067 px in
// sample and 0.0010-0.0012 px on other sessions).
//
// Folds are interleaved: position i belongs to fold (i + its pixel index) mod k, so k = 2 is
// "alternate positions" and every fold samples the whole scan (contiguous blocks would leave phases
// of the pixel unseen when the scan covers only a few pixels). The turn by one per pixel keeps every
// sub-pixel phase in the training sets when k divides the positions per pixel (plain i mod 2 on a
// 0.02 px scan would train on 25 of its 50 phases, and could not fit more than 12 harmonics). Each fold is
// predicted from the K-harmonic fit of the others; the out-of-sample RMS is over all held-out predictions.
// For a correct model with noise s and p coefficients fitted on m points, it tends to s sqrt(1 + p / m),
// against s sqrt(1 - p / n) in sample: the gap grows with K, and a model too rich for the data shows as
// outOfSample >> inSample. On an extraction the true positions' offset was estimated from all positions (a
// one-parameter leak, negligible against 2K + 1 coefficients).

#include <cstddef>
#include <span>

#include "analysis/result.h"
#include "analysis/scurve.h"

namespace sb::analysis {

struct OutOfSampleCheck {
  int harmonics = 0;
  int folds = 0;
  std::size_t points = 0;
  double inSampleRmsPx = 0.0;     // sqrt(SSR / n) of the fit on all points
  double outOfSampleRmsPx = 0.0;  // RMS of the held-out residuals
  double ratio = 0.0;             // outOfSample / inSample (0 when inSample is 0)
};

// Refuses folds < 2 or > n, harmonics outside 1 .. kMaxHarmonics, and whatever fitHarmonics refuses
// for a fold (too few points for 2K + 1 coefficients plus one, all points at one phase).
Result<OutOfSampleCheck> outOfSampleResidual(std::span<const double> xPx, std::span<const double> deltaPx,
                                             int harmonics, int folds = 2);
Result<OutOfSampleCheck> outOfSampleResidual(const ScurveExtraction& extraction, int harmonics,
                                             int folds = 2);

}  // namespace sb::analysis
