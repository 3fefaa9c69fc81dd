#include "devices/sensor_clock.h"

#include <algorithm>
#include <cmath>
#include <variant>
#include <vector>

namespace sb::devices {

void SensorClockEstimator::add(const ReceivedFrame& frame) {
  if (const auto* list = std::get_if<StarList>(&frame.frame)) addStarList(*list, frame.arrivedAt);
}

void SensorClockEstimator::addStarList(const StarList& list, Nanos arrivedAt) {
  // Half the exposure in ns is exact (the exposure is whole microseconds).
  addSample(list.exposureMidUs * 1000u + static_cast<std::uint64_t>(list.exposureUs) * 500u, arrivedAt);
}

void SensorClockEstimator::addSample(std::uint64_t sensorEndNs, Nanos arrivedAt) {
  if (!samples_.empty()) {
    if (sensorEndNs == lastSensorNs_) return;
    if (sensorEndNs < lastSensorNs_) reset();
  }
  if (samples_.empty()) {
    referenceSensorNs_ = sensorEndNs;
    referenceHost_ = arrivedAt;
  }
  lastSensorNs_ = sensorEndNs;
  const double x = static_cast<double>(sensorEndNs - referenceSensorNs_);
  const double r = static_cast<double>((arrivedAt - referenceHost_).count()) - x;
  samples_.push_back(Sample{x, r});
  if (samples_.size() > options_.maxSamples) {
    samples_.pop_front();
    rebuild_ = true;  // the oldest sample may have hidden others from the hull
  }
  if (!rebuild_) {
    extendHull(samples_.back());
    sumX_ += x;
  }
  stale_ = true;
}

SensorClockEstimate SensorClockEstimator::estimate() const {
  if (stale_) refit();
  return estimate_;
}

void SensorClockEstimator::reset() {
  samples_.clear();
  referenceSensorNs_ = 0;
  referenceHost_ = Nanos{0};
  lastSensorNs_ = 0;
  estimate_ = SensorClockEstimate{};
  stale_ = false;
  hull_.clear();
  sumX_ = 0.0;
  rebuild_ = false;
  residualCount_ = 0;
}

void SensorClockEstimator::extendHull(const Sample& p) const {
  while (hull_.size() >= 2) {
    const Sample& a = hull_[hull_.size() - 2];
    const Sample& b = hull_.back();
    const double cross = (b.xNs - a.xNs) * (p.rNs - a.rNs) - (b.rNs - a.rNs) * (p.xNs - a.xNs);
    if (cross > 0.0) break;
    hull_.pop_back();
  }
  hull_.push_back(p);
}

void SensorClockEstimator::rebuild() const {
  // Lower convex hull (monotone chain; samples are in increasing x) and the sum of x, in order.
  hull_.clear();
  sumX_ = 0.0;
  for (const Sample& p : samples_) {
    sumX_ += p.xNs;
    extendHull(p);
  }
  residualCount_ = 0;
  rebuild_ = false;
}

void SensorClockEstimator::refit() const {
  stale_ = false;
  const std::size_t n = samples_.size();
  if (n == 0) {
    estimate_ = SensorClockEstimate{};
    return;
  }
  if (rebuild_) rebuild();
  const std::vector<Sample>& hull = hull_;
  const double meanX = sumX_ / static_cast<double>(n);

  double slope = 0.0;
  double intercept = hull.front().rNs;
  if (hull.size() >= 2) {
    std::size_t j = 0;
    while (j + 2 < hull.size() && hull[j + 1].xNs < meanX) ++j;
    const Sample& a = hull[j];
    const Sample& b = hull[j + 1];
    slope = (b.rNs - a.rNs) / (b.xNs - a.xNs);
    intercept = a.rNs - slope * a.xNs;
    const double maxSlope = options_.maxAbsDriftPpm * 1e-6;
    if (std::fabs(slope) > maxSlope) {
      slope = std::clamp(slope, -maxSlope, maxSlope);
      intercept = hull.front().rNs - slope * hull.front().xNs;
      for (const Sample& p : hull) intercept = std::min(intercept, p.rNs - slope * p.xNs);
    }
  }

  // The residual sums carry on from the last fit while its line is this one (the usual case: the
  // hull's edge at the mean changes rarely), else start again; either way in sample order.
  if (residualCount_ == 0 || residualCount_ > n || slope != residualSlope_ ||
      intercept != residualIntercept_) {
    residualCount_ = 0;
    residualSum_ = 0.0;
    residualSumSq_ = 0.0;
    residualSlope_ = slope;
    residualIntercept_ = intercept;
  }
  for (std::size_t i = residualCount_; i < n; ++i) {
    const Sample& p = samples_[i];
    const double d = p.rNs - (intercept + slope * p.xNs);
    residualSum_ += d;
    residualSumSq_ += d * d;
  }
  residualCount_ = n;
  const double meanD = residualSum_ / static_cast<double>(n);
  const double variance = std::max(0.0, residualSumSq_ / static_cast<double>(n) - meanD * meanD);

  SensorClockEstimate e;
  e.driftPpm = slope * 1e6;
  e.offsetNs = static_cast<double>(referenceHost_.count()) + intercept -
               static_cast<double>(referenceSensorNs_) * (1.0 + slope);
  e.samples = n;
  e.residualStdNs = std::sqrt(variance);
  const double spanNs = samples_.back().xNs - samples_.front().xNs;
  const double minSpanNs = static_cast<double>(std::chrono::duration_cast<Nanos>(options_.minSpan).count());
  e.valid = hull.size() >= 2 && n >= options_.minSamples && spanNs >= minSpanNs;
  estimate_ = e;
}

}  // namespace sb::devices
