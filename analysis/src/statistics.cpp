#include "analysis/statistics.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sb::analysis {

namespace {

Status check(std::span<const double> values, std::size_t minCount, const char* what) {
  if (values.size() < minCount) {
    return fail(Errc::InvalidArgument, std::string(what) + ": needs at least " + std::to_string(minCount) +
                                           (minCount == 1 ? " value" : " values") + ", got " +
                                           std::to_string(values.size()));
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]))
      return fail(Errc::InvalidArgument,
                  std::string(what) + ": value at index " + std::to_string(i) + " is not finite");
  }
  return {};
}

double meanOf(std::span<const double> v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

// Two-pass: subtracting the mean first keeps precision for centroids near 500 px whose spread is
// a few hundredths of a pixel.
double stdOf(std::span<const double> v, double m) {
  double ss = 0.0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

}  // namespace

Result<double> mean(std::span<const double> values) {
  if (auto s = check(values, 1, "mean"); !s) return tl::unexpected(s.error());
  return meanOf(values);
}

Result<double> sampleStd(std::span<const double> values) {
  if (auto s = check(values, 2, "sampleStd"); !s) return tl::unexpected(s.error());
  return stdOf(values, meanOf(values));
}

Result<double> rms(std::span<const double> values) {
  if (auto s = check(values, 1, "rms"); !s) return tl::unexpected(s.error());
  double ss = 0.0;
  for (double x : values) ss += x * x;
  return std::sqrt(ss / static_cast<double>(values.size()));
}

Result<double> minimum(std::span<const double> values) {
  if (auto s = check(values, 1, "minimum"); !s) return tl::unexpected(s.error());
  return *std::min_element(values.begin(), values.end());
}

Result<double> maximum(std::span<const double> values) {
  if (auto s = check(values, 1, "maximum"); !s) return tl::unexpected(s.error());
  return *std::max_element(values.begin(), values.end());
}

Result<double> peakToPeak(std::span<const double> values) {
  if (auto s = check(values, 1, "peakToPeak"); !s) return tl::unexpected(s.error());
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  return *hi - *lo;
}

Result<Summary> summarize(std::span<const double> values) {
  if (auto s = check(values, 2, "summarize"); !s) return tl::unexpected(s.error());
  Summary out;
  out.count = values.size();
  out.mean = meanOf(values);
  out.stdDev = stdOf(values, out.mean);
  out.rms = *rms(values);
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  out.min = *lo;
  out.max = *hi;
  out.peakToPeak = *hi - *lo;
  return out;
}

Result<double> positionRandomErrorPx(std::span<const double> samplesPx) {
  if (auto s = check(samplesPx, 2, "positionRandomErrorPx"); !s) return tl::unexpected(s.error());
  return stdOf(samplesPx, meanOf(samplesPx));
}

Result<RandomError> randomError(std::span<const std::vector<double>> samplesPerPositionPx) {
  if (samplesPerPositionPx.empty()) return fail(Errc::InvalidArgument, "randomError: no positions");
  RandomError out;
  out.positions = samplesPerPositionPx.size();
  out.perPositionStdPx.reserve(out.positions);
  for (std::size_t i = 0; i < samplesPerPositionPx.size(); ++i) {
    const std::string where = "randomError: position " + std::to_string(i);
    if (auto s = check(samplesPerPositionPx[i], 2, where.c_str()); !s) return tl::unexpected(s.error());
    out.perPositionStdPx.push_back(stdOf(samplesPerPositionPx[i], meanOf(samplesPerPositionPx[i])));
  }
  out.meanStdPx = meanOf(out.perPositionStdPx);
  return out;
}

}  // namespace sb::analysis
