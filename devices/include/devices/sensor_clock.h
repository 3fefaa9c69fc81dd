#pragma once
// A running estimate of the star sensor's free-running clock against the host's, from the arrival
// times of star lists (../shared/protocols/star-sensor-link.md: a star list leaves the sensor
// within 5 ms of the end of its exposure; the sensor clock may be up to 50 ppm off).
//
// Model: arrival = offset + exposureEnd * (1 + drift) + delay, delay >= 0 (on-board latency plus
// transport). Delays are one-sided, so least squares would put the line through the middle of the
// delays (a bias of their mean, ~2.5 ms). Instead the estimator fits the lower envelope: the
// line below every point that is highest at the samples' mean time, which is the edge of the
// points' lower convex hull spanning that mean (the linear program "max sum of line values subject
// to line <= every point"). Its bias is the smallest delay actually seen, which shrinks with the
// number of frames. With the drift bounded (Options::maxAbsDriftPpm), the same linear program's
// solution is the highest line of the clamped slope below every point. The estimate therefore maps a sensor
// time to the host time at which an event would have arrived with zero delay, i.e. to the host time line
// itself.
//
// Pure: no clock of its own, no threads; one thread feeds it. The fit is made when it is asked for
// (estimate()), and, until the window first slides, from running state: the hull, the sum of the
// sensor times and the residual sums are extended sample by sample in the order a fit from scratch
// would add them, so the figures are the same to the bit, at a cost independent of the samples held.
// Once the window slides (maxSamples) the oldest sample leaves and each fit starts from scratch.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "devices/clock.h"
#include "devices/sensor_frames.h"
#include "devices/star_sensor_link.h"

namespace sb::devices {

class SensorClockEstimator {
 public:
  struct Options {
    std::size_t maxSamples = 4096;            // sliding window: the fit follows a slowly changing drift
    std::size_t minSamples = 10;              // before this the estimate is not valid
    std::chrono::milliseconds minSpan{2000};  // sensor time the samples must span to be valid
    // The fitted drift is constrained to +-this (twice the ICD's 50 ppm): over the first seconds
    // the delays alone could tilt the envelope by thousands of ppm.
    double maxAbsDriftPpm = 100.0;
  };

  SensorClockEstimator() : SensorClockEstimator(Options{}) {}
  explicit SensorClockEstimator(Options options) : options_(options) {}

  // Star lists feed the fit (exposure end = mid + exposure / 2); other frames are ignored, since
  // the ICD bounds the latency of star lists only.
  void add(const ReceivedFrame& frame);
  void addStarList(const StarList& list, Nanos arrivedAt);
  // One sample: the sensor time at which the frame left (in ns since sensor power-up) and when
  // it arrived. A sensor time earlier than the previous sample's means the sensor restarted: the
  // fit starts again from this sample. A repeated sensor time is ignored.
  void addSample(std::uint64_t sensorEndNs, Nanos arrivedAt);

  SensorClockEstimate estimate() const;
  void reset();

 private:
  struct Sample {
    double xNs;  // sensor time since reference
    double rNs;  // arrival - host reference - xNs: what is left after the nominal rate
  };
  void refit() const;
  void rebuild() const;
  void extendHull(const Sample& p) const;

  Options options_;
  std::deque<Sample> samples_;
  // Running state of the fit over samples_ (valid unless rebuild_): the lower convex hull (monotone
  // chain), the in-order sum of xNs, and the residual sums of the first residualCount_ samples
  // about the line (residualSlope_, residualIntercept_).
  mutable std::vector<Sample> hull_;
  mutable double sumX_ = 0.0;
  mutable bool rebuild_ = false;
  mutable std::size_t residualCount_ = 0;
  mutable double residualSlope_ = 0.0;
  mutable double residualIntercept_ = 0.0;
  mutable double residualSum_ = 0.0;
  mutable double residualSumSq_ = 0.0;
  std::uint64_t referenceSensorNs_ = 0;
  Nanos referenceHost_{0};
  std::uint64_t lastSensorNs_ = 0;
  // The fit of samples_, made by estimate() when a sample came since (a cache of a pure function).
  mutable SensorClockEstimate estimate_;
  mutable bool stale_ = false;
};

}  // namespace sb::devices
