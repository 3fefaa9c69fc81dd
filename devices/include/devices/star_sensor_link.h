#pragma once
// The star sensor's centroid stream as the rest of the bench sees it
// (../shared/protocols/star-sensor-link.md). Receive only: the link has no host-to-sensor command.
//
// Lifecycle: Closed --open()--> Streaming --link drop--> Reconnecting --> Streaming
//   any --close()--> Closed
// One consumer thread calls next(); counters() and clockEstimate() may be read from any thread.

#include <cstdint>

#include "analysis/result.h"
#include "devices/clock.h"
#include "devices/sensor_frames.h"

namespace sb::devices {

// hostNs = offsetNs + sensorUs * 1000 * (1 + driftPpm * 1e-6), fitted from arrival times.
struct SensorClockEstimate {
  double offsetNs = 0.0;
  double driftPpm = 0.0;
  std::uint64_t samples = 0;
  bool valid = false;  // enough frames seen for the fit to be used
  double residualStdNs = 0.0;
  Nanos toHost(std::uint64_t sensorUs) const {
    const double ns = offsetNs + static_cast<double>(sensorUs) * 1000.0 * (1.0 + driftPpm * 1e-6);
    return Nanos{static_cast<Nanos::rep>(ns)};
  }
};

// One decoded frame and when its last byte reached the host.
struct ReceivedFrame {
  SensorFrame frame;
  Nanos arrivedAt{0};  // host clock
};

class StarSensorLink {
 public:
  virtual ~StarSensorLink() = default;

  virtual Status open() = 0;
  virtual void close() = 0;

  // The next decoded frame, waiting at most `timeout`. Timeout is an error value (Errc::Timeout);
  // a dropped link is re-opened inside, counted in counters().reconnects.
  virtual Result<ReceivedFrame> next(Nanos timeout) = 0;

  // Drops every frame already received and not yet returned by next().
  virtual void discardPending() = 0;

  virtual LinkCounters counters() const = 0;
  virtual SensorClockEstimate clockEstimate() const = 0;
};

}  // namespace sb::devices
