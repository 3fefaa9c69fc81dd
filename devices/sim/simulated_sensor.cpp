#include "devices/sim/simulated_sensor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "devices/sensor_codec.h"

namespace sb::devices::sim {
namespace {

constexpr Nanos kHealthPeriod = std::chrono::seconds{1};

bool probability(double p) {
  return p >= 0.0 && p <= 1.0;
}

bool anyContains(const std::vector<TimeRange>& ranges, Nanos t) {
  return std::any_of(ranges.begin(), ranges.end(), [t](const TimeRange& r) { return r.contains(t); });
}

Status badRanges(const std::vector<TimeRange>& ranges, const char* name) {
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (ranges[i].to < ranges[i].from)
      return fail(Errc::InvalidArgument,
                  fmt::format("simulated sensor faults: {}[{}] ends before it begins", name, i));
  }
  return {};
}

}  // namespace

Status SensorFaults::validate() const {
  if (!probability(starLostProbability))
    return fail(Errc::InvalidArgument,
                fmt::format("simulated sensor faults: starLostProbability {} is outside [0, 1]",
                            starLostProbability));
  if (!probability(spuriousStarProbability))
    return fail(Errc::InvalidArgument, fmt::format("simulated sensor faults: spuriousStarProbability {} is "
                                                   "outside [0, 1]",
                                                   spuriousStarProbability));
  if (!probability(dropProbability))
    return fail(
        Errc::InvalidArgument,
        fmt::format("simulated sensor faults: dropProbability {} is outside [0, 1]", dropProbability));
  if (!(std::abs(spuriousStar.dxPx) <= kMaxExtraSpotOffsetPx &&
        std::abs(spuriousStar.dyPx) <= kMaxExtraSpotOffsetPx && std::isfinite(spuriousStar.magnitude)))
    return fail(Errc::InvalidArgument,
                fmt::format("simulated sensor faults: spuriousStar offset ({}, {}) px must be within +-{} px "
                            "and its magnitude finite",
                            spuriousStar.dxPx, spuriousStar.dyPx, kMaxExtraSpotOffsetPx));
  if (auto ok = badRanges(starLostDuring, "starLostDuring"); !ok) return ok;
  return badRanges(dropDuring, "dropDuring");
}

Status SimulatedSensorOptions::validate() const {
  if (windowSidePx < 1 || windowSidePx > kMaxWindowSide || windowSidePx % 2 == 0)
    return fail(Errc::InvalidArgument, fmt::format("simulated sensor: windowSidePx {} must be odd, 1 .. {}",
                                                   windowSidePx, kMaxWindowSide));
  if (unthrottledBurst < 1 || unthrottledBurst > 4096)
    return fail(Errc::InvalidArgument,
                fmt::format("simulated sensor: unthrottledBurst {} is outside 1 .. 4096", unthrottledBurst));
  // The health frame carries 0.01 degC in an i16.
  if (!(temperatureC >= -100.0 && temperatureC <= 300.0) ||
      !(overTemperatureC >= -100.0 && overTemperatureC <= 300.0))
    return fail(Errc::InvalidArgument,
                fmt::format("simulated sensor: temperatures {} / {} degC are outside -100 .. 300",
                            temperatureC, overTemperatureC));
  return {};
}

Result<std::unique_ptr<SimulatedSensor>> SimulatedSensor::create(const SensorSimParams& params,
                                                                 const SimulatedSensorOptions& options,
                                                                 const BenchTruth& truth, Nanos start) {
  auto model = SensorModel::create(params);
  if (!model) return tl::unexpected(model.error());
  if (auto ok = options.validate(); !ok) return tl::unexpected(ok.error());
  if (start.count() < 0) return fail(Errc::InvalidArgument, "simulated sensor: start time must be >= 0");
  return std::unique_ptr<SimulatedSensor>(new SimulatedSensor(std::move(*model), options, truth, start));
}

SimulatedSensor::SimulatedSensor(SensorModel model, const SimulatedSensorOptions& options,
                                 const BenchTruth& truth, Nanos start)
    : model_(std::move(model)),
      options_(options),
      truth_(truth),
      pixelRandom_(analysis::Random(model_.params().seed).split(1)),
      jitterRandom_(analysis::Random(model_.params().seed).split(2)),
      faultRandom_(analysis::Random(model_.params().seed).split(3)),
      healthRandom_(analysis::Random(model_.params().seed).split(4)),
      truthRandom_(analysis::Random(model_.params().seed).split(5)),
      frame_(StarList{}),
      window_(StarWindow{}) {
  const auto& timing = model_.params().timing;
  period_ = timing.periodNs();
  exposure_ = std::chrono::duration_cast<Nanos>(timing.exposure);
  const Nanos s = sensorNs(start);
  // The first exposure that begins at or after `start`, and the next whole sensor second.
  exposureIndex_ = static_cast<std::uint64_t>((s.count() + period_.count() - 1) / period_.count());
  healthIndex_ = static_cast<std::uint64_t>((s.count() + kHealthPeriod.count() - 1) / kHealthPeriod.count());
  virtualSensorNs_ = Nanos{static_cast<Nanos::rep>(exposureIndex_) * period_.count()};
  lastNow_ = start;
  samples_.resize(static_cast<std::size_t>(model_.params().onBoard.subInstants));
  scheduleNextExposure();
}

Status SimulatedSensor::setFaults(const SensorFaults& faults) {
  if (auto ok = faults.validate(); !ok) return ok;
  faults_ = faults;
  return {};
}

Nanos SimulatedSensor::sensorNs(Nanos hostTime) const {
  const auto& t = model_.params().timing;
  const double drift = static_cast<double>(hostTime.count()) * t.clockDriftPpm * 1e-6;
  return t.powerUpOffset + hostTime + Nanos{static_cast<Nanos::rep>(std::llround(drift))};
}

Nanos SimulatedSensor::hostTimeOfSensor(Nanos sensorTime) const {
  const auto& t = model_.params().timing;
  const double since = static_cast<double>((sensorTime - t.powerUpOffset).count());
  return Nanos{static_cast<Nanos::rep>(std::llround(since / (1.0 + t.clockDriftPpm * 1e-6)))};
}

std::uint64_t SimulatedSensor::sensorTimeUs(Nanos hostTime) const {
  const Nanos s = sensorNs(hostTime);
  return s.count() <= 0 ? 0 : static_cast<std::uint64_t>(s.count() / 1000);
}

Nanos SimulatedSensor::starListDue() const {
  const Nanos end{static_cast<Nanos::rep>(exposureIndex_) * period_.count() + exposure_.count()};
  return hostTimeOfSensor(end) + model_.params().timing.outputLatency + jitter_;
}

Nanos SimulatedSensor::healthDue() const {
  return hostTimeOfSensor(Nanos{static_cast<Nanos::rep>(healthIndex_) * kHealthPeriod.count()});
}

void SimulatedSensor::scheduleNextExposure() {
  const auto maxJitter = model_.params().timing.outputJitterMax.count();
  jitter_ = Nanos{static_cast<Nanos::rep>(jitterRandom_.uniform() * static_cast<double>(maxJitter))};
}

std::optional<Nanos> SimulatedSensor::nextOutputAt() const {
  if (options_.unthrottled) return lastNow_;
  return std::min(starListDue(), healthDue());
}

void SimulatedSensor::produce(Nanos now, std::vector<std::uint8_t>& out) {
  lastNow_ = std::max(lastNow_, now);
  if (options_.unthrottled) {
    for (int i = 0; i < options_.unthrottledBurst; ++i) emitExposure(now, out);
    while (healthDue() <= now) emitHealth(out);
    return;
  }
  for (;;) {
    const Nanos list = starListDue();
    const Nanos health = healthDue();
    if (std::min(list, health) > now) break;
    if (health <= list) {
      emitHealth(out);
    } else {
      emitExposure(now, out);
    }
  }
}

void SimulatedSensor::linkReset(Nanos now) {
  lastNow_ = std::max(lastNow_, now);
  if (options_.unthrottled) return;
  while (starListDue() <= now) {
    ++exposureIndex_;
    scheduleNextExposure();
  }
  while (healthDue() <= now) ++healthIndex_;
}

std::uint16_t SimulatedSensor::statusWord(bool truncated) const {
  std::uint16_t status = faults_.forcedStatus;
  if (options_.temperatureC > options_.overTemperatureC) status |= sensor_status::kOverTemperature;
  if (truncated) status |= sensor_status::kStarListTruncated;
  return status;
}

void SimulatedSensor::emitExposure(Nanos now, std::vector<std::uint8_t>& out) {
  const bool unthrottled = options_.unthrottled;
  const Nanos startSensor =
      unthrottled ? virtualSensorNs_ : Nanos{static_cast<Nanos::rep>(exposureIndex_) * period_.count()};
  const Nanos midSensor = startSensor + exposure_ / 2;
  const Nanos midHost = unthrottled ? now : hostTimeOfSensor(midSensor);

  // Drawn for every exposure, so that the fault settings never shift the random streams.
  const double uLost = faultRandom_.uniform();
  const double uSpurious = faultRandom_.uniform();
  const double uDrop = faultRandom_.uniform();

  last_.frameCounter = static_cast<std::uint32_t>(exposureIndex_);
  last_.startHost = unthrottled ? now : hostTimeOfSensor(startSensor);
  last_.endHost = unthrottled ? now : hostTimeOfSensor(startSensor + exposure_);
  last_.sent = false;
  ++counters_.exposures;
  const auto advance = [&] {
    ++exposureIndex_;
    if (unthrottled) virtualSensorNs_ += exposure_;
    scheduleNextExposure();
  };

  if (uDrop < faults_.dropProbability || anyContains(faults_.dropDuring, midHost)) {
    ++counters_.framesDroppedOnBoard;
    last_.starOnDetector = false;
    advance();
    return;
  }

  const auto n = samples_.size();
  for (std::size_t i = 0; i < n; ++i) {
    // Sub-instants at the centres of n equal slices of the exposure.
    const Nanos offset{static_cast<Nanos::rep>((static_cast<double>(i) + 0.5) / static_cast<double>(n) *
                                               static_cast<double>(exposure_.count()))};
    const Nanos t = unthrottled ? now : hostTimeOfSensor(startSensor + offset);
    samples_[i] = ExposureSample{truth_.trueAngles(t), truth_.starLight(t)};
  }
  const bool spurious = uSpurious < faults_.spuriousStarProbability;
  const std::span<const ExtraSpot> extra =
      spurious ? std::span<const ExtraSpot>(&faults_.spuriousStar, 1) : std::span<const ExtraSpot>();
  const auto& params = model_.params();
  if (auto ok = model_.renderExposure(samples_, params.timing.exposure, pixelRandom_, rendered_, extra); ok) {
    model_.centroidOnBoard(rendered_, onBoard_);
    model_.applyCentroidMode(rendered_, truthRandom_, onBoard_);
  } else {
    // Truth the optics cannot image (non-finite angles): the sensor sees no star.
    onBoard_.spots.clear();
    onBoard_.truncated = false;
    rendered_.starOnDetector = false;
  }
  last_.trueXPx = rendered_.trueXPx;
  last_.trueYPx = rendered_.trueYPx;
  last_.starOnDetector = rendered_.starOnDetector;
  if (uLost < faults_.starLostProbability || anyContains(faults_.starLostDuring, midHost)) {
    onBoard_.spots.clear();
    onBoard_.truncated = false;
  }

  auto& list = std::get<StarList>(frame_);
  list.frameCounter = static_cast<std::uint32_t>(exposureIndex_);
  list.exposureMidUs = static_cast<std::uint64_t>(midSensor.count() / 1000);
  list.exposureUs = static_cast<std::uint32_t>(params.timing.exposure.count());
  list.status = statusWord(onBoard_.truncated);
  list.stars.clear();
  for (const auto& spot : onBoard_.spots) list.stars.push_back(spot.record);
  if (sensor_codec::encodeInto(frame_, out)) {
    ++counters_.starListsSent;
    last_.sent = true;
  }

  if (options_.testMode) {
    const int half = options_.windowSidePx / 2;
    const auto& w = rendered_.window;
    auto& win = std::get<StarWindow>(window_);
    for (std::size_t i = 0; i < onBoard_.spots.size(); ++i) {
      const auto& spot = onBoard_.spots[i];
      const int c0 = std::max(w.col0, spot.peakCol - half),
                c1 = std::min(w.col0 + w.width - 1, spot.peakCol + half);
      const int r0 = std::max(w.row0, spot.peakRow - half),
                r1 = std::min(w.row0 + w.height - 1, spot.peakRow + half);
      win.frameCounter = list.frameCounter;
      win.starIndex = static_cast<std::uint8_t>(i);
      win.col0 = static_cast<std::uint16_t>(c0);
      win.row0 = static_cast<std::uint16_t>(r0);
      win.width = static_cast<std::uint8_t>(c1 - c0 + 1);
      win.height = static_cast<std::uint8_t>(r1 - r0 + 1);
      model_.realise(rendered_, analysis::PixelWindow{c0, r0, c1 - c0 + 1, r1 - r0 + 1});
      win.grey.clear();
      for (int r = r0; r <= r1; ++r) {
        for (int c = c0; c <= c1; ++c)
          win.grey.push_back(rendered_.grey[static_cast<std::size_t>((r - w.row0) * w.width + (c - w.col0))]);
      }
      if (sensor_codec::encodeInto(window_, out)) ++counters_.windowsSent;
    }
  }
  advance();
}

void SimulatedSensor::emitHealth(std::vector<std::uint8_t>& out) {
  HealthFrame health;
  health.sensorTimeUs = healthIndex_ * 1'000'000u;
  // A few millikelvin of sensor noise on the reading, as a real thermistor channel shows.
  const double temperature = options_.temperatureC + 0.005 * healthRandom_.normal();
  health.temperatureCentiC =
      static_cast<std::int16_t>(std::clamp(std::lround(temperature * 100.0), -32768L, 32767L));
  health.status = statusWord(false);
  health.framesDroppedOnBoard = counters_.framesDroppedOnBoard;
  if (sensor_codec::encodeInto(SensorFrame{health}, out)) ++counters_.healthSent;
  ++healthIndex_;
}

}  // namespace sb::devices::sim
