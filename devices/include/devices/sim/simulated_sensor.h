#pragma once
// The simulated star sensor: the device side of ../shared/protocols/star-sensor-link.md as a byte
// machine (instrument.h). It exposes continuously on its own free-running clock, renders every
// exposure from the bench truth (SensorModel), centroids it on board and writes the link's frames
// through the codec's encoders:
//   - a star list per exposure, frame counter +1 per exposure, leaving outputLatency + a seeded
//     jitter in [0, outputJitterMax) after the end of its exposure (within the ICD's 5 ms);
//   - in test mode, one star window (type 0x02) per star, right after its star list;
//   - a health frame at every whole second of the sensor clock.
// Sensor clock: sensorNs = powerUpOffset + hostNs * (1 + clockDriftPpm * 1e-6); exposure k spans
// [k P, k P + E) on it (P the frame period, E the exposure), so drift shows in the host-side spacing
// of frames as it would on the bench.
//
// The truth is read only through BenchTruth, at the exposure's sub-instants, which lie in the past
// of the produce() call that emits the frame (by up to the time since the previous call).
//
// Threading: one thread at a time (instrument.h). setFaults() is called from that same thread.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "analysis/random.h"
#include "analysis/result.h"
#include "devices/sensor_frames.h"
#include "devices/sim/bench_truth.h"
#include "devices/sim/instrument.h"
#include "devices/sim/sensor_model.h"

namespace sb::devices::sim {

// Half-open host-time interval [from, to).
struct TimeRange {
  Nanos from{0};
  Nanos to{0};
  bool contains(Nanos t) const { return t >= from && t < to; }
};

// Sensor-level fault injection, decided per exposure (by the host time of its mid-point). The
// random draws are made for every exposure whatever the settings, so changing a probability does
// not shift the other random streams.
struct SensorFaults {
  double starLostProbability = 0.0;  // an empty star list
  std::vector<TimeRange> starLostDuring;
  double spuriousStarProbability = 0.0;  // a second star in the image (1 = every exposure)
  ExtraSpot spuriousStar{12.0, -7.0, 5.0};
  double dropProbability = 0.0;  // no star list: the counter jumps, framesDropped counts it
  std::vector<TimeRange> dropDuring;
  std::uint16_t forcedStatus = 0;  // ORed into every status word (e.g. stray light)

  Status validate() const;
};

struct SimulatedSensorOptions {
  bool testMode = false;  // window frames after every star list
  int windowSidePx = 7;   // odd, 1 .. 15, centred on the star's brightest pixel
  // Benchmark mode: no frame-rate limit. Every produce() call emits unthrottledBurst star lists at
  // once, whatever `now`, and nextOutputAt() is always "now". Their exposures follow back to back
  // on a virtual sensor time line (one exposure time apart) and read the truth at the call's `now`.
  bool unthrottled = false;
  int unthrottledBurst = 64;
  double temperatureC = 24.0;      // detector temperature reported in health frames
  double overTemperatureC = 45.0;  // above it, status bit 0

  Status validate() const;
};

// What the sensor did at its last exposure (for tests and provenance, not on the link).
struct ExposureInfo {
  std::uint32_t frameCounter = 0;
  Nanos startHost{0};
  Nanos endHost{0};
  double trueXPx = 0.0;  // light-weighted true spot centre over the exposure
  double trueYPx = 0.0;
  bool starOnDetector = false;
  bool sent = false;
};

struct SimulatedSensorCounters {
  std::uint64_t exposures = 0;
  std::uint64_t starListsSent = 0;
  std::uint64_t windowsSent = 0;
  std::uint64_t healthSent = 0;
  std::uint32_t framesDroppedOnBoard = 0;
};

class SimulatedSensor final : public SimulatedInstrument {
 public:
  // A sensor powered and streaming from host time `start`. `truth` is borrowed and must outlive it.
  static Result<std::unique_ptr<SimulatedSensor>> create(const SensorSimParams& params,
                                                         const SimulatedSensorOptions& options,
                                                         const BenchTruth& truth, Nanos start);

  // The link has no host-to-sensor command: bytes are ignored.
  void receive(std::span<const std::uint8_t> /*bytes*/, Nanos /*now*/) override {}
  void produce(Nanos now, std::vector<std::uint8_t>& out) override;
  std::optional<Nanos> nextOutputAt() const override;
  // The sensor does not notice the host: frames due while the link was down are lost to it.
  void linkReset(Nanos now) override;

  Status setFaults(const SensorFaults& faults);
  const SensorFaults& faults() const { return faults_; }

  // The sensor clock.
  std::uint64_t sensorTimeUs(Nanos hostTime) const;
  Nanos hostTimeOfSensor(Nanos sensorTime) const;

  const SensorModel& model() const { return model_; }
  const SimulatedSensorOptions& options() const { return options_; }
  const ExposureInfo& lastExposure() const { return last_; }
  const SimulatedSensorCounters& counters() const { return counters_; }

 private:
  SimulatedSensor(SensorModel model, const SimulatedSensorOptions& options, const BenchTruth& truth,
                  Nanos start);

  Nanos sensorNs(Nanos hostTime) const;
  Nanos starListDue() const;
  Nanos healthDue() const;
  void scheduleNextExposure();
  void emitExposure(Nanos truthTime, std::vector<std::uint8_t>& out);
  void emitHealth(std::vector<std::uint8_t>& out);
  std::uint16_t statusWord(bool truncated) const;

  SensorModel model_;
  SimulatedSensorOptions options_;
  const BenchTruth& truth_;
  SensorFaults faults_;

  analysis::Random pixelRandom_;
  analysis::Random jitterRandom_;
  analysis::Random faultRandom_;
  analysis::Random healthRandom_;
  analysis::Random truthRandom_;  // the truth centroid mode's noise

  Nanos period_{0};                  // sensor clock
  Nanos exposure_{0};                // sensor clock
  std::uint64_t exposureIndex_ = 0;  // since power-up; the frame counter is its low 32 bits
  Nanos jitter_{0};                  // of the next exposure's star list
  std::uint64_t healthIndex_ = 0;    // whole sensor seconds
  Nanos virtualSensorNs_{0};         // unthrottled mode's time line
  Nanos lastNow_{0};

  std::vector<ExposureSample> samples_;
  RenderedExposure rendered_;
  OnBoardResult onBoard_;
  SensorFrame frame_;
  SensorFrame window_;
  ExposureInfo last_;
  SimulatedSensorCounters counters_;
};

}  // namespace sb::devices::sim
