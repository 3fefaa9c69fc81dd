#pragma once
// The host's receiver of the star sensor's centroid stream: a ByteTransport (parport, RS-422
// test port, TCP bridge, or an in-process loopback) into the FrameDecoder (sensor_codec.h), with
// arrival times on the host clock, the running sensor clock estimate (sensor_clock.h) fed by star
// lists, and reconnect after a dropped link. docs/drivers.md lists its behaviour.
//
// Threading: one consumer thread calls open/close/next/discardPending; counters() and
// clockEstimate() may be read from any thread (they return snapshots under a mutex).

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <vector>

#include "devices/clock.h"
#include "devices/sensor_clock.h"
#include "devices/sensor_codec.h"
#include "devices/star_sensor_link.h"
#include "devices/transport.h"

namespace sb::devices {

struct SensorLinkReceiverOptions {
  std::size_t readBufferBytes = 8192;
  // A dropped link is re-opened for at most this long (every reconnectInterval) inside next().
  std::chrono::milliseconds reconnectTimeout{3000};
  std::chrono::milliseconds reconnectInterval{50};
  // Frames received and not yet taken beyond this are dropped oldest first (a consumer that
  // stalls must not grow memory without bound); counted in droppedPending().
  std::size_t maxPendingFrames = 100000;
  SensorClockEstimator::Options clockOptions;

  Status validate() const;
};

class SensorLinkReceiver final : public StarSensorLink {
 public:
  // Owns the transport, borrows the clock. Throws std::invalid_argument on bad options (setup).
  SensorLinkReceiver(std::unique_ptr<ByteTransport> transport, Clock& clock,
                     SensorLinkReceiverOptions options = {});

  Status open() override;
  void close() override;
  Result<ReceivedFrame> next(Nanos timeout) override;
  void discardPending() override;
  LinkCounters counters() const override;
  SensorClockEstimate clockEstimate() const override;

  std::uint64_t droppedPending() const;
  const ByteTransport& transport() const { return *transport_; }

 private:
  Status reconnect();
  void take(std::vector<ReceivedFrame>& frames);
  void publish();

  std::unique_ptr<ByteTransport> transport_;
  Clock& clock_;
  SensorLinkReceiverOptions options_;
  sensor_codec::FrameDecoder decoder_;
  SensorClockEstimator estimator_;  // under snapshotMutex_: clockEstimate() fits it from any thread
  std::vector<std::uint8_t> buffer_;
  std::vector<ReceivedFrame> scratch_;
  std::deque<ReceivedFrame> pending_;
  bool opened_ = false;
  std::uint64_t reconnects_ = 0;
  std::uint64_t droppedPending_ = 0;

  mutable std::mutex snapshotMutex_;  // guards estimator_ and the snapshots below
  LinkCounters countersSnapshot_;
  std::uint64_t droppedSnapshot_ = 0;
};

}  // namespace sb::devices
