#pragma once
// S-curve compensation: given a fitted error model delta(x) (error as a function of the TRUE
// position) and a measured centroid xm = x + delta(x), recover x by solving x = xm - delta(x) with
// the fixed-point iteration x_{n+1} = xm - delta(x_n), x_0 = xm. It is a contraction when
// max |delta'| < 1 (for a sine, 2 pi A < 1, i.e. A < 0.159 px); a model beyond that is refused.
// Naive subtraction xm - delta(xm) is off by about -delta'(x) delta(x), second order in A.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "analysis/scurve.h"
#include "analysis/sine_fit.h"

namespace sb::analysis {

struct CompensationOptions {
  double tolerancePx = 1e-12;  // stop when |x_{n+1} - x_n| <= tolerance
  int maxIterations = 100;
};

struct CompensatedPoint {
  double xPx = 0.0;
  int iterations = 0;
  bool converged = false;
};

// Refuses a non-finite measurement, bad options, and models with max |delta'| >= 1.
// Non-convergence within maxIterations is reported in the result (converged = false), not an error.
Result<CompensatedPoint> compensate(const HarmonicModel& model, double measuredPx,
                                    const CompensationOptions& options = {});
Result<CompensatedPoint> compensate(const SineModel& model, double measuredPx,
                                    const CompensationOptions& options = {});
// All-or-nothing: an error names the first point that failed or did not converge.
Result<std::vector<double>> compensateAll(const HarmonicModel& model, std::span<const double> measuredPx,
                                          const CompensationOptions& options = {});

// (before - after) / before * 100; refuses before <= 0 or non-finite values.
Result<double> improvementPercent(double stdBeforePx, double stdAfterPx);

struct CompensationReport {
  std::vector<double> compensatedPx;    // per position
  std::vector<double> residualErrorPx;  // compensated - true
  double stdBeforePx = 0.0;             // sample std of the extraction's errors
  double stdAfterPx = 0.0;              // sample std of residualErrorPx
  double improvementPercent = 0.0;
  int maxIterations = 0;  // the most iterations any point needed
};

// Compensates every position of an extracted S-curve with the model and compares the stds before
// and after, as the paper's section 4 does (centre: 0.048 -> 0.027 px, 43.8 %).
Result<CompensationReport> compensateScurve(const ScurveExtraction& extraction, const HarmonicModel& model,
                                            const CompensationOptions& options = {});

}  // namespace sb::analysis
