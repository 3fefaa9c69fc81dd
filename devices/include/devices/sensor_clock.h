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
// Pure: no clock of its own, no threads; one thread feeds it.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>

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

  SensorClockEstimate estimate() const { return estimate_; }
  void reset();

 private:
  struct Sample {
    double xNs;  // sensor time since reference
    double rNs;  // arrival - host reference - xNs: what is left after the nominal rate
  };
  void refit();

  Options options_;
  std::deque<Sample> samples_;
  std::uint64_t referenceSensorNs_ = 0;
  Nanos referenceHost_{0};
  std::uint64_t lastSensorNs_ = 0;
  SensorClockEstimate estimate_;
};

}  // namespace sb::devices
