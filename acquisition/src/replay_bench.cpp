#include "acquisition/replay_bench.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

#include "device_records.h"

namespace sb::acq {

using devices::Axis;
using devices::Nanos;

namespace {

// The largest approach overshoot a campaign may ask for (campaign_config.cpp: overshoot_deg <= 10):
// a leg within it of the next recorded position is an approach to it.
constexpr double kMaxApproachDeg = 10.0;
// Star lists the store kept no trace of, between two stored samples: no more than this are made up.
constexpr std::uint32_t kMaxGapFrames = 10000;
constexpr Nanos kLatencyAllowance = std::chrono::milliseconds(50);
// How long after the runner begins reading the first stored exposure starts, at the earliest.
constexpr Nanos kStartMargin = std::chrono::milliseconds(1);

struct TimedFrame {
  std::int64_t recordedArrivalNs = 0;
  devices::SensorFrame frame;
};

devices::StarList starList(const db::SampleRecord& s) {
  devices::StarList list;
  list.frameCounter = s.frameCounter;
  list.exposureMidUs = s.sensorTimeUs;
  list.exposureUs = s.exposureUs;
  list.status = s.sensorStatus;
  // Only the first star was stored: the others of the list are copies of it, so the list counts as
  // many stars as it did (the stored star count) and validates as it did.
  const devices::StarRecord star{s.xPx, s.yPx, s.greySum, s.peak, s.pixelCount, s.flags};
  list.stars.assign(std::max<std::uint32_t>(s.starCount, 1), star);
  return list;
}

// The position's frames in arrival order: each sample's list, its window, the frames between two
// samples whose counters the store skipped (star lists with no star, evenly spaced), health frames.
std::vector<TimedFrame> framesOf(const db::RecordedFrames& recorded) {
  std::vector<TimedFrame> out;
  const auto& samples = recorded.samples;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const db::SampleRecord& s = samples[i];
    if (i > 0) {
      const db::SampleRecord& prev = samples[i - 1];
      const std::uint32_t gap = s.frameCounter - prev.frameCounter;
      if (gap > 1 && gap <= kMaxGapFrames && s.hostTimeNs > prev.hostTimeNs) {
        for (std::uint32_t k = 1; k < gap; ++k) {
          const double f = static_cast<double>(k) / gap;
          devices::StarList empty;
          empty.frameCounter = prev.frameCounter + k;
          empty.exposureMidUs =
              prev.sensorTimeUs +
              static_cast<std::uint64_t>(f * static_cast<double>(s.sensorTimeUs - prev.sensorTimeUs));
          empty.exposureUs = s.exposureUs;
          const auto at = prev.hostTimeNs +
                          static_cast<std::int64_t>(f * static_cast<double>(s.hostTimeNs - prev.hostTimeNs));
          out.push_back(TimedFrame{at, empty});
        }
      }
    }
    out.push_back(TimedFrame{s.hostTimeNs, starList(s)});
    for (const db::WindowRecord& w : recorded.windows) {
      if (w.frameCounter != s.frameCounter) continue;
      out.push_back(TimedFrame{s.hostTimeNs, devices::StarWindow{w.frameCounter, w.starIndex, w.col0, w.row0,
                                                                 w.width, w.height, w.pixels}});
    }
  }
  // Health frames merged in by time (they are stored by time; the samples arrived in index order).
  std::vector<TimedFrame> merged;
  merged.reserve(out.size() + recorded.health.size());
  std::size_t next = 0;
  for (const db::HealthRecord& h : recorded.health) {
    while (next < out.size() && out[next].recordedArrivalNs <= h.hostTimeNs)
      merged.push_back(std::move(out[next++]));
    merged.push_back(TimedFrame{h.hostTimeNs, devices::HealthFrame{h.sensorTimeUs, h.temperatureCentiC,
                                                                   h.status, h.framesDroppedOnBoard}});
  }
  while (next < out.size()) merged.push_back(std::move(out[next++]));
  return merged;
}

std::string anglesText(double outerDeg, double innerDeg) {
  return fmt::format("outer {:.5f}, inner {:.5f} deg", outerDeg, innerDeg);
}

}  // namespace

struct ReplayBench::State {
  db::Store store;
  db::RecordedSession recorded;
  devices::Clock& clock;
  BenchConfig bench;
  std::string name;  // "replay of session 3 (FILE)"

  std::size_t next = 0;        // the first position whose frames were not all delivered
  std::optional<Nanos> shift;  // replay time - recorded time

  // Turntable.
  double outerDeg = 0.0;
  double innerDeg = 0.0;
  std::optional<double> outerEncoderDeg;
  std::optional<double> innerEncoderDeg;
  devices::MotionProfile outerProfile;
  devices::MotionProfile innerProfile;

  // Star simulator.
  std::optional<double> magnitude;
  std::optional<devices::SpectralBand> band;
  bool lamp = false;

  // Sensor link: the position being read.
  std::optional<std::size_t> reading;
  std::vector<TimedFrame> frames;
  std::size_t delivered = 0;
  std::string notRecorded;  // why the turntable's place has no frames ("" none)
  devices::LinkCounters counters;
  devices::SensorClockEstimate estimate;

  State(db::Store s, db::RecordedSession r, devices::Clock& c, const BenchConfig& b, std::string n)
      : store(std::move(s)), recorded(std::move(r)), clock(c), bench(b), name(std::move(n)) {
    outerProfile = bench.turntable.outer.profile;
    innerProfile = bench.turntable.inner.profile;
  }

  const db::RecordedPosition* nextPosition() const {
    return next < recorded.positions.size() ? &recorded.positions[next] : nullptr;
  }

  bool at(const db::RecordedPosition& p) const {
    return p.record.commandedOuterDeg == outerDeg && p.record.commandedInnerDeg == innerDeg;
  }

  // The replay's time line follows the record's from the first position's start on.
  void anchor(const db::RecordedPosition& p) {
    if (!shift) shift = clock.now() - Nanos{p.record.startedHostNs};
  }
  // Between positions: the next starts at its recorded offset, unless the record's time ran
  // backwards (a resumed session's fresh clock): then the time line starts again here.
  void holdUntilStartOf(const db::RecordedPosition& p) {
    const Nanos start = Nanos{p.record.startedHostNs} + *shift;
    if (start < clock.now()) {
      shift = clock.now() - Nanos{p.record.startedHostNs};
    } else {
      clock.sleepUntil(start);
    }
  }

  std::string nothingRecordedAt(double outer, double inner) const {
    const db::RecordedPosition* p = nextPosition();
    if (p == nullptr) {
      return fmt::format("{}: no recorded position at {}: all {} position(s) it recorded were replayed{}",
                         name, anglesText(outer, inner), recorded.positions.size(),
                         recorded.session.status == db::SessionStatus::Completed
                             ? ""
                             : fmt::format(" (the session is {})", db::toString(recorded.session.status)));
    }
    return fmt::format("{}: no recorded position at {}; the next it recorded is {} position {} at {}", name,
                       anglesText(outer, inner), p->sequenceName, p->record.ordinal,
                       anglesText(p->record.commandedOuterDeg, p->record.commandedInnerDeg));
  }

  Result<devices::MoveReport> move(std::optional<double> outer, std::optional<double> inner) {
    const double toOuter = outer.value_or(outerDeg);
    const double toInner = inner.value_or(innerDeg);
    const db::RecordedPosition* p = nextPosition();
    devices::MoveReport report;
    report.commandedAt = clock.now();
    if (p != nullptr && p->record.commandedOuterDeg == toOuter && p->record.commandedInnerDeg == toInner) {
      anchor(*p);
      report.commandedAt = clock.now();
      report.settledAt = report.commandedAt + Nanos{p->record.settleTimeNs};
      clock.sleepUntil(report.settledAt);
      if (outer) outerEncoderDeg = p->record.readbackOuterDeg.value_or(toOuter);
      if (inner) innerEncoderDeg = p->record.readbackInnerDeg.value_or(toInner);
    } else {
      const bool approach = p != nullptr &&
                            (!outer || std::abs(*outer - p->record.commandedOuterDeg) <= kMaxApproachDeg) &&
                            (!inner || std::abs(*inner - p->record.commandedInnerDeg) <= kMaxApproachDeg);
      if (!approach) return fail(Errc::DeviceRefused, nothingRecordedAt(toOuter, toInner));
      report.settledAt = report.commandedAt;
      if (outer) outerEncoderDeg = toOuter;
      if (inner) innerEncoderDeg = toInner;
    }
    outerDeg = toOuter;
    innerDeg = toInner;
    if (outer) report.outer = devices::AxisMoveReport{Axis::Outer, toOuter, *outerEncoderDeg};
    if (inner) report.inner = devices::AxisMoveReport{Axis::Inner, toInner, *innerEncoderDeg};
    return report;
  }

  // The runner begins reading a position: the frames of the recorded one the turntable is at.
  void beginReading() {
    runnerReads = true;
    load(true);
  }
  // Until a runner reads positions (`monitor`, `check`: nobody moves the turntable), the sensor
  // plays the record back as it was measured, position after position at the recorded pace.
  bool runnerReads = false;

  void load(bool atTheTurntable) {
    reading.reset();
    frames.clear();
    delivered = 0;
    notRecorded.clear();
    const db::RecordedPosition* p = nextPosition();
    if (p == nullptr || (atTheTurntable && !at(*p))) {
      notRecorded = nothingRecordedAt(outerDeg, innerDeg);
      return;
    }
    auto recordedFrames = db::readRecordedFrames(store, p->id);
    if (!recordedFrames) {
      notRecorded = fmt::format("{}: reading {} position {}: {}", name, p->sequenceName, p->record.ordinal,
                                recordedFrames.error().message);
      return;
    }
    anchor(*p);
    reading = next;
    frames = framesOf(*recordedFrames);
    frameShift = framesShift(*recordedFrames);
    estimate = devices::SensorClockEstimate{};
    if (const auto& e = recordedFrames->clockEstimate) {
      estimate.offsetNs = e->offsetNs + static_cast<double>(frameShift.count());
      estimate.driftPpm = e->driftPpm;
      estimate.samples = e->samples;
      estimate.valid = e->valid;
      estimate.residualStdNs = e->residualStdNs;
    }
    if (recordedFrames->linkCounters) pendingCounters = toCounters(*recordedFrames->linkCounters);
  }
  std::optional<devices::LinkCounters> pendingCounters;
  Nanos frameShift{0};  // replay time - recorded time of the position's frames

  // The position's frames keep the session's time shift, except where the original spent time the
  // replay does not (an approach leg, the exchanges): then they come earlier, the first exposure
  // starting just after now, so that the runner's frame timeout sees the gaps it saw.
  Nanos framesShift(const db::RecordedFrames& position) const {
    if (position.samples.empty()) return *shift;
    const db::SampleRecord& first = position.samples.front();
    const std::uint64_t halfUs = first.exposureUs / 2;
    const std::uint64_t startUs = first.sensorTimeUs > halfUs ? first.sensorTimeUs - halfUs : 0;
    const auto& e = position.clockEstimate;
    // Without a valid estimate the runner dates an exposure from its arrival, allowing a latency
    // bound (5 ms by default): this allows ten times that.
    const Nanos firstStart =
        e && e->valid
            ? devices::SensorClockEstimate{e->offsetNs, e->driftPpm, e->samples, true, 0.0}.toHost(startUs)
            : Nanos{first.hostTimeNs} - std::chrono::microseconds(first.exposureUs) - kLatencyAllowance;
    return std::min(*shift, clock.now() + kStartMargin - firstStart);
  }

  Result<devices::ReceivedFrame> nextFrame(Nanos timeout) {
    if (!runnerReads && !reading && nextPosition() != nullptr) load(false);
    if (!notRecorded.empty()) return fail(Errc::DeviceRefused, notRecorded);
    if (!reading || delivered >= frames.size()) {
      // A sensor with nothing more to say: silent until the caller's timeout.
      clock.sleepFor(timeout);
      return fail(Errc::Timeout, name + ": no further frame recorded at this position");
    }
    const TimedFrame& f = frames[delivered];
    const Nanos arrival = Nanos{f.recordedArrivalNs} + frameShift;
    if (arrival > clock.now() + timeout) {
      clock.sleepFor(timeout);
      return fail(Errc::Timeout, name + ": no frame within the timeout");
    }
    clock.sleepUntil(arrival);
    devices::ReceivedFrame out{f.frame, arrival};
    if (++delivered == frames.size()) {
      // The position is done: its counters are what the runner stores with it, and the next
      // position starts at its recorded offset (the last frame is held until then).
      if (pendingCounters) counters = *pendingCounters;
      pendingCounters.reset();
      reading.reset();
      ++next;
      if (const db::RecordedPosition* p = nextPosition()) holdUntilStartOf(*p);
    }
    return out;
  }
};

namespace {

class ReplayTurntable final : public devices::Turntable {
 public:
  explicit ReplayTurntable(ReplayBench::State& s) : s_(s) {}
  Status connect() override { return {}; }
  void disconnect() override {}
  Result<std::string> identify() override { return s_.recorded.session.info.turntableIdn; }
  Result<devices::MoveReport> move(std::optional<double> outerDeg, std::optional<double> innerDeg) override {
    return s_.move(outerDeg, innerDeg);
  }
  Result<double> position(Axis axis) override {
    const auto& e = axis == Axis::Outer ? s_.outerEncoderDeg : s_.innerEncoderDeg;
    return e.value_or(axis == Axis::Outer ? s_.outerDeg : s_.innerDeg);
  }
  Result<double> target(Axis axis) override { return axis == Axis::Outer ? s_.outerDeg : s_.innerDeg; }
  Result<devices::AxisStatus> status(Axis) override {
    devices::AxisStatus st;
    st.enabled = true;
    st.inPosition = true;
    return st;
  }
  Result<devices::AxisLimits> limits(Axis axis) override { return s_.bench.turntable.axis(axis).limits; }
  Result<devices::MotionProfile> profile(Axis axis) override {
    return axis == Axis::Outer ? s_.outerProfile : s_.innerProfile;
  }
  Status setProfile(Axis axis, const devices::MotionProfile& profile) override {
    (axis == Axis::Outer ? s_.outerProfile : s_.innerProfile) = profile;
    return {};
  }
  Status stop() override { return {}; }
  Status clearFault(Axis) override { return {}; }
  std::uint64_t reconnects() const override { return 0; }
  std::uint64_t resyncs() const override { return 0; }

 private:
  ReplayBench::State& s_;
};

class ReplayStarSimulator final : public devices::StarSimulator {
 public:
  explicit ReplayStarSimulator(ReplayBench::State& s) : s_(s) {
    for (const auto& p : s_.recorded.positions) {
      if (!recordedMagnitude_ && p.record.starMagnitude) recordedMagnitude_ = *p.record.starMagnitude;
      if (!recordedBand_ && p.record.starBandLoNm && p.record.starBandHiNm) {
        recordedBand_ = devices::SpectralBand{static_cast<int>(*p.record.starBandLoNm),
                                              static_cast<int>(*p.record.starBandHiNm)};
      }
    }
  }
  Status connect() override { return {}; }
  void disconnect() override {}
  Result<std::string> identify() override { return s_.recorded.session.info.starSimulatorIdn; }
  Status reset() override {
    s_.lamp = false;
    return {};
  }
  // The ICD's magnitude has two decimals: what was recorded is what was set, to that precision.
  Status setMagnitude(double magnitude) override {
    if (recordedMagnitude_ && std::abs(magnitude - *recordedMagnitude_) > 0.005) {
      return fail(Errc::DeviceRefused,
                  fmt::format("{}: magnitude {:.2f} was not recorded (the session ran at {:.2f})", s_.name,
                              magnitude, *recordedMagnitude_));
    }
    s_.magnitude = magnitude;
    return {};
  }
  Result<double> magnitude() override { return s_.magnitude.value_or(recordedMagnitude_.value_or(0.0)); }
  Status setBand(devices::SpectralBand band) override {
    if (recordedBand_ && band != *recordedBand_) {
      return fail(Errc::DeviceRefused,
                  fmt::format("{}: band {}..{} nm was not recorded (the session ran at {}..{} nm)", s_.name,
                              band.loNm, band.hiNm, recordedBand_->loNm, recordedBand_->hiNm));
    }
    s_.band = band;
    return {};
  }
  Result<devices::SpectralBand> band() override {
    return s_.band.value_or(recordedBand_.value_or(devices::SpectralBand{}));
  }
  Status setLamp(bool on) override {
    s_.lamp = on;
    return {};
  }
  Result<devices::StarSimulatorStatus> status() override {
    return devices::StarSimulatorStatus{s_.lamp, s_.lamp, false, false};
  }
  // The state recorded at the position the turntable is at; the set values elsewhere.
  Result<devices::StarSimulatorState> state() override {
    devices::StarSimulatorState st;
    st.magnitude = *magnitude();
    st.band = *band();
    st.status = *status();
    if (const db::RecordedPosition* p = s_.nextPosition(); p != nullptr && s_.at(*p)) {
      if (p->record.starMagnitude) st.magnitude = *p->record.starMagnitude;
      if (p->record.starBandLoNm) st.band.loNm = static_cast<int>(*p->record.starBandLoNm);
      if (p->record.starBandHiNm) st.band.hiNm = static_cast<int>(*p->record.starBandHiNm);
      if (p->record.starStatusBits)
        st.status = devices::StarSimulatorStatus::fromBits(static_cast<int>(*p->record.starStatusBits));
    }
    return st;
  }
  // Stable at once: the time the original waited is inside the recorded position's start.
  Result<Nanos> waitStable(Nanos) override { return Nanos{0}; }
  std::uint64_t reconnects() const override { return 0; }
  std::uint64_t resyncs() const override { return 0; }

 private:
  ReplayBench::State& s_;
  std::optional<double> recordedMagnitude_;
  std::optional<devices::SpectralBand> recordedBand_;
};

class ReplaySensorLink final : public devices::StarSensorLink {
 public:
  explicit ReplaySensorLink(ReplayBench::State& s) : s_(s) {}
  Status open() override { return {}; }
  void close() override {}
  Result<devices::ReceivedFrame> next(Nanos timeout) override { return s_.nextFrame(timeout); }
  void discardPending() override { s_.beginReading(); }
  devices::LinkCounters counters() const override { return s_.counters; }
  devices::SensorClockEstimate clockEstimate() const override { return s_.estimate; }

 private:
  ReplayBench::State& s_;
};

}  // namespace

ReplayBench::ReplayBench(std::unique_ptr<State> state) : state_(std::move(state)) {}
ReplayBench::~ReplayBench() = default;

Result<std::unique_ptr<ReplayBench>> ReplayBench::open(const std::string& storePath, db::SessionId session,
                                                       devices::Clock& clock, const BenchConfig& bench) {
  auto store = db::Store::openReadOnly(storePath);
  if (!store) return fail(store.error().code, "replay: store " + store.error().message);
  auto recorded = db::readRecordedSession(*store, session);
  if (!recorded) return fail(recorded.error().code, "replay: " + recorded.error().message);
  if (recorded->positions.empty()) {
    return fail(Errc::InvalidArgument,
                fmt::format("replay: session {} in {} recorded no complete position: nothing to replay",
                            session, storePath));
  }
  auto name = fmt::format("replay of session {} ({})", session, storePath);
  return std::unique_ptr<ReplayBench>(new ReplayBench(
      std::make_unique<State>(std::move(*store), std::move(*recorded), clock, bench, std::move(name))));
}

std::unique_ptr<devices::Turntable> ReplayBench::takeTurntable() {
  return std::make_unique<ReplayTurntable>(*state_);
}
std::unique_ptr<devices::StarSimulator> ReplayBench::takeStarSimulator() {
  return std::make_unique<ReplayStarSimulator>(*state_);
}
std::unique_ptr<devices::StarSensorLink> ReplayBench::takeSensor() {
  return std::make_unique<ReplaySensorLink>(*state_);
}
const db::RecordedSession& ReplayBench::recorded() const {
  return state_->recorded;
}
std::size_t ReplayBench::positionsReplayed() const {
  return state_->next;
}

}  // namespace sb::acq
