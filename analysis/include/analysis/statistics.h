#pragma once
// Descriptive statistics of centroid data. Every function refuses an empty span and non-finite
// values (naming the index), and a standard deviation needs at least two samples.

#include <cstddef>
#include <span>
#include <vector>

#include "analysis/result.h"

namespace sb::analysis {

struct Summary {
  std::size_t count = 0;
  double mean = 0.0;
  double stdDev = 0.0;  // sample standard deviation (n - 1)
  double rms = 0.0;     // sqrt(mean of squares), about zero, not about the mean
  double min = 0.0;
  double max = 0.0;
  double peakToPeak = 0.0;
};

Result<double> mean(std::span<const double> values);
Result<double> sampleStd(std::span<const double> values);  // needs >= 2 values
Result<double> rms(std::span<const double> values);
Result<double> minimum(std::span<const double> values);
Result<double> maximum(std::span<const double> values);
Result<double> peakToPeak(std::span<const double> values);
Result<Summary> summarize(std::span<const double> values);  // needs >= 2 values (it has a std)

// The paper's random-error metric (section 4, item 2): at each position the sample std of its
// repeated centroid readings; the metric is the mean of those stds over the positions (0.0036 px
// in the paper's lab, 100 positions x 20 readings).
struct RandomError {
  std::vector<double> perPositionStdPx;
  double meanStdPx = 0.0;
  std::size_t positions = 0;
};

Result<double> positionRandomErrorPx(std::span<const double> samplesPx);  // = sampleStd
Result<RandomError> randomError(std::span<const std::vector<double>> samplesPerPositionPx);

}  // namespace sb::analysis
