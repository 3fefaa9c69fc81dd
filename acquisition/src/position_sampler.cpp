#include "acquisition/position_sampler.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <variant>

namespace sb::acq {

using devices::Nanos;

std::string_view toString(Rejection rejection) {
  return nameOf(kRejectionNames, rejection, "no_star");
}

std::optional<Rejection> rejectionFromString(std::string_view text) {
  return valueOf(kRejectionNames, text);
}

std::optional<Rejection> rejectionReason(const devices::StarList& list, const ValidationPolicy& policy) {
  namespace flags = devices::star_flags;
  if (list.stars.empty()) return Rejection::NoStar;
  if (list.stars.size() > 1 && policy.requireSingleStar) return Rejection::MultipleStars;
  const std::uint8_t f = list.stars.front().flags;
  if (policy.rejectSaturated && (f & flags::kSaturated) != 0) return Rejection::Saturated;
  if (policy.rejectFlagged && (f & (flags::kTouchesWindowEdge | flags::kBlended)) != 0)
    return Rejection::FlaggedStar;
  if (policy.rejectFlagged && list.status != 0) return Rejection::SensorStatus;
  return std::nullopt;
}

Nanos exposureStartHost(const devices::StarList& list, Nanos arrivedAt,
                        const devices::SensorClockEstimate& estimate,
                        std::chrono::milliseconds latencyBound) {
  const std::uint64_t halfUs = list.exposureUs / 2;
  if (estimate.valid) {
    const std::uint64_t startUs = list.exposureMidUs > halfUs ? list.exposureMidUs - halfUs : 0;
    return estimate.toHost(startUs);
  }
  // Arrival is at most latencyBound after the exposure's end, so this is never later than the
  // true start: a frame is discarded rather than kept when in doubt.
  return arrivedAt - std::chrono::microseconds(list.exposureUs) - latencyBound;
}

db::SampleRecord toSampleRecord(const devices::StarList& list, Nanos arrivedAt, std::int64_t index) {
  const devices::StarRecord& star = list.stars.front();
  db::SampleRecord s;
  s.index = index;
  s.frameCounter = list.frameCounter;
  s.sensorTimeUs = list.exposureMidUs;
  s.hostTimeNs = arrivedAt.count();
  s.exposureUs = list.exposureUs;
  s.sensorStatus = list.status;
  s.starCount = static_cast<std::uint32_t>(list.stars.size());
  s.xPx = star.xPx;
  s.yPx = star.yPx;
  s.greySum = star.greySum;
  s.peak = star.peak;
  s.pixelCount = star.pixelCount;
  s.flags = star.flags;
  return s;
}

PositionSampler::PositionSampler(devices::StarSensorLink& link, devices::Clock& clock,
                                 SamplerSettings settings)
    : link_(link), clock_(clock), settings_(settings) {}

int PositionSampler::rejectedCount() const {
  int n = 0;
  for (const auto& [reason, count] : rejections_) n += count;
  return n;
}

void PositionSampler::reset() {
  rejections_.clear();
  discardedEarly_ = 0;
}

bool PositionSampler::stopNowRequested() const {
  return settings_.stopNow != nullptr && settings_.stopNow->load(std::memory_order_relaxed);
}

namespace {

tl::unexpected<Fault> fault(Device device, Operation operation, Errc code, std::string message) {
  return tl::unexpected<Fault>(Fault{device, operation, Error{code, std::move(message)}});
}

}  // namespace

std::optional<double> settleScore(std::span<const db::SampleRecord> frames, const AdaptiveSettling& test,
                                  double noisePx) {
  const auto w = static_cast<std::size_t>(test.windowFrames);
  if (w == 0 || frames.size() < 2 * w || !(noisePx > 0.0)) return std::nullopt;
  const auto recent = frames.subspan(frames.size() - 2 * w);
  double score = 0.0;
  for (const bool xAxis : {true, false}) {
    const auto value = [&](std::size_t i) { return xAxis ? recent[i].xPx : recent[i].yPx; };
    double older = 0.0, newer = 0.0;
    for (std::size_t i = 0; i < w; ++i) {
      older += value(i);
      newer += value(w + i);
    }
    older /= static_cast<double>(w);
    newer /= static_cast<double>(w);
    const double mean = 0.5 * (older + newer);
    double squares = 0.0;
    for (std::size_t i = 0; i < 2 * w; ++i) squares += (value(i) - mean) * (value(i) - mean);
    const double variance = squares / static_cast<double>(2 * w - 1);
    score = std::max(score, std::fabs(newer - older) / (test.driftFraction * noisePx));
    score = std::max(score, variance / (test.maxVarianceRatio * noisePx * noisePx));
  }
  return score;
}

template <class Done>
tl::expected<void, Fault> PositionSampler::readFrames(int wanted, Nanos cut, std::string_view where,
                                                      db::PositionBatch& batch, Done done) {
  // Everything buffered now arrived before the settle instant's frames could: drop it unread.
  link_.discardPending();
  wanted = std::max(wanted, 0);
  const int maxFrames = settings_.validation.maxFramesPerPosition;
  const Nanos frameTimeout = settings_.frameTimeout;
  starLists_ = 0;
  Nanos lastFrameAt = clock_.now();
  batch.samples.reserve(static_cast<std::size_t>(wanted));
  while (!done()) {
    if (stopNowRequested()) {
      return fault(Device::Runner, Operation::ReadFrame, Errc::Aborted,
                   fmt::format("stop now requested at {}", where));
    }
    if (starLists_ >= maxFrames) {
      std::string why;
      for (const auto& [reason, count] : rejections_) why += fmt::format(", {} {}", toString(reason), count);
      if (discardedEarly_ > 0) why += fmt::format(", early {}", discardedEarly_);
      return fault(Device::Sensor, Operation::Sampling, Errc::NotUsable,
                   fmt::format("sensor: only {} valid sample(s) of {} in {} frames at {}{}",
                               batch.samples.size(), wanted, starLists_, where, why));
    }
    const Nanos waited = clock_.now() - lastFrameAt;
    if (waited >= frameTimeout) {
      return fault(
          Device::Sensor, Operation::ReadFrame, Errc::Timeout,
          fmt::format("sensor: no frame within {} ms at {}",
                      std::chrono::duration_cast<std::chrono::milliseconds>(frameTimeout).count(), where));
    }
    const Nanos slice = std::min<Nanos>(settings_.stopPollInterval, frameTimeout - waited);
    auto received = link_.next(slice);
    if (!received) {
      if (received.error().code == Errc::Timeout) continue;  // the loop's own deadline decides
      return tl::unexpected<Fault>(Fault{Device::Sensor, Operation::ReadFrame, received.error()});
    }
    lastFrameAt = clock_.now();
    take(*received, cut, batch);
  }
  // In test mode the last sample's window follows its star list at once: pick it up (a few
  // milliseconds at most) rather than leave it to the next position's discardPending().
  if (settings_.storeWindows && !batch.windows.empty() && !batch.samples.empty() &&
      batch.windows.back().frameCounter != batch.samples.back().frameCounter) {
    constexpr Nanos kWindowGrace = std::chrono::milliseconds(20);
    if (auto received = link_.next(kWindowGrace)) {
      if (const auto* window = std::get_if<devices::StarWindow>(&received->frame)) keepWindow(*window, batch);
    }
  }
  return {};
}

tl::expected<void, Fault> PositionSampler::collect(int wanted, Nanos cut, std::string_view where,
                                                   db::PositionBatch& batch) {
  const auto target = static_cast<std::size_t>(std::max(wanted, 0));
  return readFrames(wanted, cut, where, batch, [&] { return batch.samples.size() >= target; });
}

namespace {

// Drops the first `count` samples (frames looked at while settling) and their windows; the rest
// are renumbered from 0.
void dropLeadingSamples(db::PositionBatch& batch, std::size_t count) {
  if (count == 0) return;
  const bool all = count >= batch.samples.size();
  const std::uint32_t firstKept = all ? 0 : batch.samples[count].frameCounter;
  batch.samples.erase(batch.samples.begin(), batch.samples.begin() + static_cast<std::ptrdiff_t>(std::min(
                                                                         count, batch.samples.size())));
  for (std::size_t i = 0; i < batch.samples.size(); ++i)
    batch.samples[i].index = static_cast<std::int64_t>(i);
  std::erase_if(batch.windows, [&](const db::WindowRecord& w) { return all || w.frameCounter < firstKept; });
}

}  // namespace

tl::expected<db::SettleDecisionRecord, Fault> PositionSampler::collectSettled(int wanted, Nanos cut,
                                                                              const SettleRequest& request,
                                                                              std::string_view where,
                                                                              db::PositionBatch& batch) {
  const auto target = static_cast<std::size_t>(std::max(wanted, 0));
  const auto window = 2 * static_cast<std::size_t>(request.test.windowFrames);
  // Not keeping the test's frames is a lead of 2W at least.
  const auto lead = std::max(static_cast<std::size_t>(std::max(request.leadFrames, 0)),
                             request.test.keepTestFrames ? std::size_t{0} : window);
  const Nanos deadline = request.inPosition + Nanos(request.test.maxSettle);
  db::SettleDecisionRecord decision;
  decision.noisePx = request.noisePx;
  droppedLead_.clear();
  // Judging: each new frame is judged with the ones before it; skipping: the test passed and the
  // lead still wants frames dropped; sampling: the position's samples.
  enum class Phase { Judging, Skipping, Sampling } phase = Phase::Judging;
  std::size_t toSkip = 0;
  int listsBefore = 0;  // star lists read while judging: not counted towards the frame bound
  std::size_t judged = 0;
  // From here on the kept frames count towards the frame bound, the settling ones do not.
  const auto startSampling = [&] {
    phase = Phase::Sampling;
    starLists_ = static_cast<int>(batch.samples.size());
  };
  const auto done = [&] {
    if (phase == Phase::Sampling) return batch.samples.size() >= target;
    if (phase == Phase::Skipping) {
      // Skipping has a frame bound of its own (the count starts again with the samples): a stream
      // of rejected frames cannot hold it forever.
      if (batch.samples.empty()) return false;
      droppedLead_.insert(droppedLead_.end(), batch.samples.begin(), batch.samples.end());
      toSkip -= std::min(toSkip, batch.samples.size());
      dropLeadingSamples(batch, batch.samples.size());
      if (toSkip == 0) {
        decision.framesLookedAt += starLists_;
        startSampling();
      }
      return false;
    }
    if (batch.samples.size() == judged) return false;  // nothing new to judge
    judged = batch.samples.size();
    const db::SampleRecord& last = batch.samples.back();
    if (request.noisePx) {
      decision.statistic = settleScore(batch.samples, request.test, *request.noisePx);
      if (decision.statistic && *decision.statistic <= 1.0) {
        const std::size_t windowStart = batch.samples.size() - window;
        const std::size_t keepFrom = std::min(windowStart + lead, batch.samples.size());
        droppedLead_.assign(batch.samples.begin() + static_cast<std::ptrdiff_t>(windowStart),
                            batch.samples.begin() + static_cast<std::ptrdiff_t>(keepFrom));
        decision.framesLookedAt = static_cast<std::int64_t>(keepFrom) + listsBefore + starLists_ -
                                  static_cast<std::int64_t>(batch.samples.size());
        toSkip = windowStart + lead - keepFrom;
        dropLeadingSamples(batch, keepFrom);
        decision.outcome = db::SettleOutcome::Settled;
        if (toSkip == 0) {
          startSampling();
          return batch.samples.size() >= target;
        }
        phase = Phase::Skipping;
        starLists_ = 0;
        return false;
      }
    }
    // The cap: a frame that arrived after it and no pass (or no noise to judge against).
    if (Nanos(last.hostTimeNs) >= deadline) {
      decision.framesLookedAt = listsBefore + starLists_;
      dropLeadingSamples(batch, batch.samples.size());
      decision.outcome = request.noisePx ? db::SettleOutcome::Capped : db::SettleOutcome::NoNoiseEstimate;
      startSampling();
      return batch.samples.size() >= target;
    }
    // Settling frames never exhaust the frame bound: the cap bounds them.
    listsBefore += starLists_;
    starLists_ = 0;
    return false;
  };
  if (auto s = readFrames(wanted, cut, where, batch, done); !s) return tl::unexpected(s.error());
  if (!batch.samples.empty()) {
    const db::SampleRecord& first = batch.samples.front();
    const Nanos exposureStart = Nanos(first.hostTimeNs) - std::chrono::microseconds(first.exposureUs);
    decision.waitedNs = std::max<std::int64_t>(0, (exposureStart - request.inPosition).count());
  }
  return decision;
}

void PositionSampler::take(const devices::ReceivedFrame& received, Nanos cut, db::PositionBatch& batch) {
  const Nanos arrived = received.arrivedAt;
  if (const auto* list = std::get_if<devices::StarList>(&received.frame)) {
    ++starLists_;
    if (settings_.discardEarlyExposures &&
        exposureStartHost(*list, arrived, link_.clockEstimate(), settings_.starListLatencyBound) < cut) {
      ++discardedEarly_;
      return;
    }
    if (const auto reason = rejectionReason(*list, settings_.validation)) {
      ++rejections_[*reason];
      return;
    }
    batch.samples.push_back(toSampleRecord(*list, arrived, static_cast<std::int64_t>(batch.samples.size())));
  } else if (const auto* window = std::get_if<devices::StarWindow>(&received.frame)) {
    keepWindow(*window, batch);
  } else if (const auto* health = std::get_if<devices::HealthFrame>(&received.frame)) {
    if (settings_.storeHealth) {
      batch.health.push_back(db::HealthRecord{arrived.count(), health->sensorTimeUs,
                                              health->temperatureCentiC, health->status,
                                              health->framesDroppedOnBoard});
    }
  }
}

void PositionSampler::keepWindow(const devices::StarWindow& window, db::PositionBatch& batch) const {
  if (!settings_.storeWindows || batch.samples.empty() || window.starIndex != 0 ||
      window.frameCounter != batch.samples.back().frameCounter) {
    return;
  }
  batch.windows.push_back(db::WindowRecord{window.frameCounter, window.starIndex, window.col0, window.row0,
                                           window.width, window.height, window.grey});
}

}  // namespace sb::acq
